# SPDX-License-Identifier: MIT
# cmake -DPROGRAM=<executable> -DMUST=<regex> -DMUST_NOT=<regex> -P check_libraries.cmake
# Lists every shared library PROGRAM loads (ldd: the whole closure, not
# only its own NEEDED entries) and fails when one matches MUST_NOT, or when
# none matches MUST (so that an empty or failed listing cannot pass).
execute_process(COMMAND ldd ${PROGRAM} OUTPUT_VARIABLE listing ERROR_VARIABLE err
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "ldd ${PROGRAM} failed (${rc}): ${err}")
endif()
string(REGEX MATCHALL "[^\n]+" lines "${listing}")
set(found_must FALSE)
set(bad "")
foreach(line IN LISTS lines)
  string(STRIP "${line}" line)
  if(line MATCHES "${MUST_NOT}")
    list(APPEND bad "${line}")
  endif()
  if(line MATCHES "${MUST}")
    set(found_must TRUE)
  endif()
endforeach()
list(LENGTH lines n)
if(bad)
  list(JOIN bad "\n  " bad)
  message(FATAL_ERROR "${PROGRAM} loads libraries matching '${MUST_NOT}':\n  ${bad}")
endif()
if(NOT found_must)
  message(FATAL_ERROR "${PROGRAM}: no library matches '${MUST}' in ldd's ${n} lines:\n${listing}")
endif()
message(STATUS "${PROGRAM}: ${n} libraries, none matching '${MUST_NOT}'")
