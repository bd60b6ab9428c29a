include(GoogleTest)

add_library(ddmr_alloc_counter STATIC support/alloc_counter.cpp)
target_include_directories(ddmr_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)

# Per-area test folders; each has its own CMakeLists.txt.
foreach(sub core sim tools socketcan odrive cia402 canbackend hil)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
