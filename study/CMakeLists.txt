# The controllers' study (`ddmr compare`, docs/results.md): the cases, their runs on the simulated
# robot, the metrics and the report; plot_compare.py draws its figures (shipped in share/ddmr).
add_library(ddmr_study STATIC src/compare.cpp)
target_include_directories(ddmr_study PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddmr_study PUBLIC ddmr_host)
