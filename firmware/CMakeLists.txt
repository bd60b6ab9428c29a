add_library(ddmr_firmware STATIC
  src/model.cpp
  src/trajectory.cpp
  src/kinematic.cpp
  src/dynamic.cpp
  src/estimator.cpp
  src/cycle.cpp
  src/supervisor.cpp
  src/time_scaling.cpp
  src/live.cpp
)
target_include_directories(ddmr_firmware PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddmr_firmware PUBLIC ddmr_hal Eigen3::Eigen)
