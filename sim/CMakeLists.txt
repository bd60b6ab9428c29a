# plant.cpp, sim_robot.cpp and sim_drives.cpp are portable (no exception, no heap, no Linux): the
# board build (boards/mps2-an500/) compiles them for the target; the rest is host only.
add_library(ddmr_sim STATIC
  src/plant.cpp
  src/sim_robot.cpp
  src/sim_drives.cpp
  src/lockstep_clock.cpp
  src/refusal_throw.cpp
  src/sim_node.cpp
)
target_include_directories(ddmr_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddmr_sim PUBLIC ddmr_firmware ddmr_hal ddmr_can_frame Eigen3::Eigen)
