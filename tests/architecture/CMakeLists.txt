# The house rules (docs/architecture.md): no include runs up a floor. Reads the source tree only
# (Python 3, in tools/setup); the selftest proves the check fails on an upward, a sideways and an
# unplaceable include.
add_test(NAME include-check COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/include_check.py ${PROJECT_SOURCE_DIR})
add_test(NAME include-check-selftest COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/include_check.py --selftest)
set_tests_properties(include-check include-check-selftest PROPERTIES TIMEOUT 60)

# The house layout (.clang-format, clang-format 14 from Debian): every tracked C/C++ source.
add_test(NAME format-check COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/format_check.py ${PROJECT_SOURCE_DIR})
add_test(NAME format-check-selftest COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/format_check.py --selftest)
set_tests_properties(format-check format-check-selftest PROPERTIES TIMEOUT 600)
