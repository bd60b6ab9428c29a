# The Linux clock (clock/), the CAN transport and the wheel-drive protocol drivers (the CAN
# contract they are handed is the top-level can/). Each protocol is a folder with its own
# CMakeLists.txt (it appends its descriptor library to DDMR_PROTOCOL_LIBRARIES); the folders
# present are built, the backend (the protocol table and the factory) last.
file(GLOB _driver_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT _driver_dirs)
foreach(sub ${_driver_dirs})
  if(NOT sub STREQUAL "backend" AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
add_subdirectory(backend)
