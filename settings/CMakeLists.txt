# The settings floor (ddmr/settings/): the validating YAML reader and the key tables, start-up
# only. Drivers read their own sections with it; it includes nothing of the project.
add_library(ddmr_settings STATIC src/yaml_reader.cpp src/config_keys.cpp)
target_include_directories(ddmr_settings PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddmr_settings PUBLIC yaml-cpp)
