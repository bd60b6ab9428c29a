add_library(ddmr_hal INTERFACE)
target_include_directories(ddmr_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
