# cmake -DNM=<arm-none-eabi-nm> -DELF=<image> [-DALLOW=sym;...] -P no_heap_check.cmake
# Fails when the linked image contains the heap or exception support: the core must need neither.
# ALLOW: symbols an image defines on purpose (boards/mps2-an500: its own _sbrk, the start-up
# heap's guard that refuses after init).
cmake_policy(SET CMP0057 NEW)  # if(IN_LIST)
execute_process(COMMAND ${NM} ${ELF} OUTPUT_VARIABLE syms RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${NM} ${ELF} failed (${rc})")
endif()
set(found "")
foreach(sym malloc _malloc_r free _free_r realloc calloc _sbrk _sbrk_r __cxa_throw __cxa_allocate_exception
            __gxx_personality_v0 _Znwj _Znaj _ZnwjRKSt9nothrow_t)
  if(sym IN_LIST ALLOW)
    continue()
  endif()
  string(REGEX MATCH "(^|\n)[0-9a-fA-F]+ [A-Za-z] ${sym}(\n|$)" hit "${syms}")
  if(hit)
    list(APPEND found ${sym})
  endif()
endforeach()
if(found)
  message(FATAL_ERROR "${ELF}: the core's image links heap / exception symbols: ${found}")
endif()
message(STATUS "${ELF}: no heap, no exception symbols")
