# Validating YAML reader (start-up only).
add_library(ddmr_yaml STATIC src/yaml_reader.cpp src/config_keys.cpp)
target_include_directories(ddmr_yaml PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddmr_yaml PUBLIC yaml-cpp)

add_subdirectory(dds)  # the ROS 2 interface over Cyclone DDS (option DDMR_DDS; docs/ros2.md)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/app.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/app.cmake)
endif()
