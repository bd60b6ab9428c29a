include(GoogleTest)

# ddmr_alloc_counter is defined at the top level (the executable links it too).

# Per-area test folders; each has its own CMakeLists.txt.
foreach(sub architecture core sim tools socketcan supervision odrive cia402 canbackend protocols hil simcan simcan_odrive exec board dds install)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
