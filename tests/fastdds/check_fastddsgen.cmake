# Runs fastddsgen on idl/mao.idl into a fresh directory; fails when it
# exits non-zero, prints an ERROR, or leaves out a file.
#   cmake -DFASTDDSGEN=... -DIDL=... -DOUT=... -P check_fastddsgen.cmake
if(NOT FASTDDSGEN)
  message(FATAL_ERROR "fastddsgen is not installed (deploy/packages.txt lists it; run deploy/setup.sh)")
endif()
file(REMOVE_RECURSE "${OUT}")
file(MAKE_DIRECTORY "${OUT}")
execute_process(COMMAND "${FASTDDSGEN}" -d "${OUT}" -replace "${IDL}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc EQUAL 0 OR "${out}${err}" MATCHES "ERROR")
  message(FATAL_ERROR "fastddsgen refused ${IDL} (exit ${rc})")
endif()
foreach(f mao.h mao.cxx maoPubSubTypes.h maoPubSubTypes.cxx)
  if(NOT EXISTS "${OUT}/${f}")
    message(FATAL_ERROR "fastddsgen did not write ${f}")
  endif()
endforeach()
