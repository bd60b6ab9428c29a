add_library(ddmr_sim STATIC
  src/plant.cpp
  src/sim_drives.cpp
  src/sim_node.cpp
)
target_include_directories(ddmr_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddmr_sim PUBLIC ddmr_firmware ddmr_hal ddmr_can_frame Eigen3::Eigen)
