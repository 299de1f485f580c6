# A second IDL compiler and a second DDS vendor, for the tests only: Debian's
# fastddsgen and Fast DDS 2.9 (deploy/packages.txt lists fastddsgen and
# libfastrtps-dev, so deploy/setup.sh and CI have them). Nothing of mao links
# Fast DDS; without the packages the interoperability test is not built and a
# failing test names what is missing.

find_program(MAO_FASTDDSGEN fastddsgen)
# idl/mao.idl compiles with fastddsgen (no IDL keyword as a name, ...). Added
# whether or not fastddsgen is installed: without it the test fails, naming it.
mao_runs_test(unit runs_unit)  # not under ThreadSanitizer (tests/CMakeLists.txt)
if(runs_unit)
  add_test(NAME IdlPortability.FastddsgenCompilesMaoIdl
           COMMAND ${CMAKE_COMMAND} -DFASTDDSGEN=${MAO_FASTDDSGEN} -DIDL=${PROJECT_SOURCE_DIR}/idl/mao.idl
                   -DOUT=${CMAKE_CURRENT_BINARY_DIR}/fastddsgen-check -P ${CMAKE_CURRENT_SOURCE_DIR}/check_fastddsgen.cmake)
  set_tests_properties(IdlPortability.FastddsgenCompilesMaoIdl PROPERTIES LABELS unit TIMEOUT 120)
endif()

find_package(fastrtps QUIET)
find_package(fastcdr QUIET)
if(NOT MAO_FASTDDSGEN OR NOT fastrtps_FOUND OR NOT fastcdr_FOUND)
  # Not built; a test fails in its place, so that a setup without the packages
  # (which deploy/setup.sh installs) cannot pass as if the second vendor had run.
  message(WARNING "Fast DDS (libfastrtps-dev, fastddsgen) not found: the Fast DDS interoperability test is not built")
  add_test(NAME FastDds.InstalledForTheInteroperabilityTest
           COMMAND ${CMAKE_COMMAND} -E echo "Fast DDS not found: install libfastrtps-dev and fastddsgen (deploy/packages.txt; deploy/setup.sh) and reconfigure")
  set_tests_properties(FastDds.InstalledForTheInteroperabilityTest PROPERTIES LABELS system WILL_FAIL TRUE)
  return()
endif()

set(gen ${CMAKE_CURRENT_BINARY_DIR}/gen)
add_custom_command(
  OUTPUT ${gen}/mao.h ${gen}/mao.cxx ${gen}/maoPubSubTypes.h ${gen}/maoPubSubTypes.cxx
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen}
  COMMAND ${MAO_FASTDDSGEN} -d ${gen} -replace ${PROJECT_SOURCE_DIR}/idl/mao.idl
  DEPENDS ${PROJECT_SOURCE_DIR}/idl/mao.idl
  COMMENT "fastddsgen idl/mao.idl (Fast DDS types for the interoperability tests)"
  VERBATIM)
add_executable(fastdds_peer fastdds_peer.cpp fastddsgen_types.cpp ${gen}/maoPubSubTypes.cxx)
# fastddsgen's code is not held to the project's warnings.
set_source_files_properties(fastddsgen_types.cpp ${gen}/maoPubSubTypes.cxx PROPERTIES COMPILE_OPTIONS -w)
set_source_files_properties(fastddsgen_types.cpp PROPERTIES OBJECT_DEPENDS ${gen}/mao.cxx)
target_include_directories(fastdds_peer PRIVATE ${gen})
target_compile_definitions(fastdds_peer PRIVATE MAO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(fastdds_peer PRIVATE fastrtps fastcdr)
mao_runs_test(system runs_system)
if(NOT runs_system)
  # Only the system test below uses it: not built where that test does not run.
  set_target_properties(fastdds_peer PROPERTIES EXCLUDE_FROM_ALL TRUE)
endif()

# The loop with a Fast DDS reader of every topic and a Fast DDS writer of an
# operator command (domain 141). Label system: a whole loop for ~8 s, and Fast DDS is
# not instrumented, so it runs in the Release tree only (deploy/test.sh --full).
mao_add_test(fastdds_interop_test LABEL system SERIAL
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fastdds_interop_test.cpp
  LIBS mao_dds)
target_include_directories(fastdds_interop_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
add_dependencies(fastdds_interop_test fastdds_peer mao_controller mao_actuator mao_sensor_bridge mao_homology
                 mao_scenario_player mao_record)

# Secured Fast DDS against secured Cyclone services (domain 146): which
# identities authenticate, by GUID order, with EC and RSA keystores. Label
# system: processes and keystores for ~60 s.
mao_add_test(fastdds_security_test LABEL system SERIAL
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fastdds_security_test.cpp
  LIBS mao_dds)
target_include_directories(fastdds_security_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
add_dependencies(fastdds_security_test fastdds_peer mao_homology mao_scenario_player mao_controller)
