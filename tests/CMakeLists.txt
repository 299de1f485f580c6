# Tests (GoogleTest, labels unit / integration) and benchmarks (Google Benchmark).
if(MAO_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)

  # mao_add_test(<name> LABEL <label> [SERIAL] SOURCES <files...> LIBS <libs...>)
  # SERIAL: timing-sensitive, never run beside other tests.
  # Labels (one per test): unit, integration, system (whole-system runs,
  # Release tree only in deploy/test.sh --full), rate (integration tests whose premise is a data rate a test
  # instrument must sustain in real time, e.g. the correlator emulator's 200
  # spectra/s of VDIF: not run under ThreadSanitizer, whose 5-15x slowdown
  # makes the emulator skip spectra, which the loop then rightly reports).
  #
  # A sanitizer tree builds and registers only what deploy/test.sh --full runs
  # in it (mao_runs_test below): system tests run in the Release tree only,
  # and under ThreadSanitizer neither unit tests (single-threaded pure code:
  # nothing for TSan to find; they run under ASan + UBSan and in Release) nor
  # rate tests run. Such a test's target is still defined, for its
  # dependencies, but left out of the default build and of ctest.
  # -DMAO_ALL_TESTS=ON builds and registers every test in any tree.
  option(MAO_ALL_TESTS "Build and register every test, also those a sanitizer tree does not run" OFF)
  function(mao_runs_test label out)
    set(runs TRUE)
    if(NOT MAO_ALL_TESTS AND MAO_SANITIZE AND label STREQUAL "system")
      set(runs FALSE)
    endif()
    if(NOT MAO_ALL_TESTS AND MAO_SANITIZE MATCHES "thread" AND label MATCHES "^(unit|rate)$")
      set(runs FALSE)
    endif()
    set(${out} ${runs} PARENT_SCOPE)
  endfunction()

  function(mao_add_test name)
    cmake_parse_arguments(T "SERIAL" "LABEL" "SOURCES;LIBS" ${ARGN})
    set(serial FALSE)
    if(T_SERIAL)
      set(serial TRUE)
    endif()
    # A test program made of nothing would pass with no test in it.
    foreach(src IN LISTS T_SOURCES)
      get_filename_component(path ${src} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
      if(NOT EXISTS ${path} OR IS_DIRECTORY ${path})
        message(FATAL_ERROR "mao_add_test(${name}): source '${src}' is not a file")
      endif()
    endforeach()
    add_executable(${name} ${T_SOURCES})
    target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
    target_compile_definitions(${name} PRIVATE
      MAO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      MAO_BINARY_DIR="${PROJECT_BINARY_DIR}")
    mao_runs_test(${T_LABEL} runs)
    if(NOT runs)
      set_target_properties(${name} PROPERTIES EXCLUDE_FROM_ALL TRUE)
      return()
    endif()
    # Every test's DDS participants, and the processes it starts, use the
    # loopback-only configuration, whether or not the test sets it itself.
    gtest_discover_tests(${name} PROPERTIES LABELS ${T_LABEL} TIMEOUT 300 RUN_SERIAL ${serial}
                         ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml"
                         DISCOVERY_TIMEOUT 60)
  endfunction()

  mao_add_test(control_test LABEL unit
    SOURCES unit/awpi_controller_test.cpp unit/plant_homology_measurement_test.cpp
    LIBS mao_control)
  # The controller and plant compiled again with Eigen's allocation check armed:
  # proves step() does not allocate.
  mao_add_test(control_no_malloc_test LABEL unit
    SOURCES unit/no_malloc_test.cpp
            ${PROJECT_SOURCE_DIR}/common/control/awpi_controller.cpp
            ${PROJECT_SOURCE_DIR}/common/control/first_order_plant.cpp
            ${PROJECT_SOURCE_DIR}/common/control/pseudo_inverse.cpp
    LIBS Eigen3::Eigen)
  target_include_directories(control_no_malloc_test PRIVATE ${PROJECT_SOURCE_DIR}/common)
  target_compile_definitions(control_no_malloc_test PRIVATE EIGEN_RUNTIME_NO_MALLOC)
  target_compile_options(control_no_malloc_test PRIVATE -UNDEBUG)

  mao_add_test(sample_gate_test LABEL unit SOURCES unit/sample_gate_test.cpp LIBS mao_safety)
  mao_add_test(scenario_test LABEL unit SOURCES unit/scenario_test.cpp LIBS mao_scenario)
  mao_add_test(stats_test LABEL unit SOURCES unit/latency_recorder_test.cpp LIBS mao_stats)
  mao_add_test(config_test LABEL unit SOURCES unit/config_test.cpp LIBS mao_config)
  # The site description and mao-site (deploy/sites/).
  mao_add_test(site_test LABEL unit SOURCES unit/site_test.cpp LIBS mao_config)
  add_dependencies(site_test mao_site)
  # [[fault]] entries: parsing and errors, the fault semantics and the batch simulator under faults.
  mao_add_test(fault_test LABEL unit SOURCES unit/fault_parse_test.cpp unit/fault_injector_test.cpp LIBS mao_config mao_sim)
  mao_add_test(simulation_test LABEL unit
    SOURCES unit/paper_scenario_test.cpp unit/convergence_test.cpp unit/general_configuration_test.cpp
    LIBS mao_sim mao_config)
  mao_add_test(loop_analysis_test LABEL unit SOURCES unit/loop_analysis_test.cpp LIBS mao_analysis mao_control)
  mao_add_test(tools_test LABEL integration SOURCES unit/tools_test.cpp LIBS mao_sim_tool mao_report)
  add_dependencies(tools_test mao_sim_cli mao_analyze mao_controller mao_actuator mao_sensor_bridge mao_scenario_player)
  # The one mechanism that bounds every number on a command line (cli::number_option), in-process...
  mao_add_test(number_option_test LABEL unit SOURCES unit/number_option_test.cpp LIBS mao_cli)
  # ... and through every program: each numeric option in --help has a range and refuses what is outside it.
  mao_add_test(command_line_numbers_test LABEL integration SOURCES unit/command_line_numbers_test.cpp)
  add_dependencies(command_line_numbers_test mao_controller mao_actuator mao_sensor_bridge mao_scenario_player
    mao_homology mao_services maoctl mao_record mao_monitor mao_spy mao_vdif mao_correlator_emulator
    mao_cosmos_emulator mao_sim_cli mao_analyze mao_campaign mao_site)

  # The services' logic as pure nodes (ControllerNode, ActuatorNode): late,
  # invalid, offset, limit, restart and refused-input cases with a scripted clock, no DDS.
  mao_add_test(node_test LABEL unit
    SOURCES unit/controller_node_test.cpp unit/actuator_node_test.cpp LIBS mao_node)

  mao_add_test(cosmos_protocol_test LABEL unit SOURCES unit/cosmos_protocol_test.cpp LIBS mao_cosmos)
  # The actuator's slew limit (CommandLimiter), the profile key and the COSMOS state file, no DDS.
  mao_add_test(actuator_limits_test LABEL unit
    SOURCES unit/actuator_limits_test.cpp LIBS mao_cosmos_backend mao_config)
  # CosmosClient and CosmosDrive against the mao-cosmos-emulator process (127.0.0.1 only).
  mao_add_test(cosmos_test LABEL integration SERIAL
    SOURCES integration/cosmos_test.cpp
    LIBS mao_cosmos_backend mao_config)
  add_dependencies(cosmos_test mao_cosmos_emulator)

  mao_add_test(dds_layer_test LABEL integration SOURCES integration/dds_layer_test.cpp LIBS mao_dds)
  # Locks never nest: two dispatchers writing to each other's readers in one process (domain 220).
  mao_add_test(dispatcher_test LABEL integration SOURCES integration/dispatcher_test.cpp LIBS mao_dds)
  # Every mao type rebuilt from its discovered type information (what generic DDS tools need; domain 142).
  mao_add_test(dynamic_types_test LABEL integration SOURCES integration/dynamic_types_test.cpp LIBS mao_dds)
  mao_add_test(cpu_affinity_test LABEL unit SOURCES unit/cpu_affinity_test.cpp LIBS mao_service)
  # The command client against a real ServiceShell in-process (domains 180-183).
  mao_add_test(command_client_test LABEL integration
    SOURCES integration/command_client_test.cpp LIBS mao_command_client mao_service)

  # The distributed system: services as processes on the loopback DDS configuration.
  mao_add_test(services_test LABEL integration SERIAL
    SOURCES integration/services_test.cpp
    LIBS mao_dds mao_sim mao_config)
  add_dependencies(services_test mao_controller mao_actuator mao_sensor_bridge mao_homology mao_scenario_player)
  # The loop's four services composed in one process (mao-services), domains 221-222 (223: deploy/bench-composed.sh).
  mao_add_test(composition_test LABEL system SERIAL
    SOURCES integration/composition_test.cpp
    LIBS mao_dds mao_sim mao_config mao_service)
  add_dependencies(composition_test mao_services mao_controller mao_scenario_player mao_site)
  # Several hosts: network namespaces made from deploy/sites/netns-test.toml and netns-instruments.toml (root and ip(8), else skipped).
  mao_add_test(hosts_test LABEL system SERIAL
    SOURCES integration/hosts_test.cpp
    LIBS mao_dds mao_sim mao_config)
  add_dependencies(hosts_test mao_site mao_controller mao_actuator mao_sensor_bridge mao_homology mao_scenario_player
                   maoctl mao_monitor mao_record mao_correlator_emulator mao_cosmos_emulator)
  # deploy/run-hosts.sh reused: its arguments checked, two runs with other prefixes, domains and outputs side
  # by side (root and ip(8) for those, else skipped after the argument checks).
  mao_runs_test(system runs)
  if(runs)
    add_test(NAME RunHosts.TwoRunsWithOtherPrefixesDomainsAndOutputsDoNotCollide
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy/run_hosts_test.sh ${PROJECT_SOURCE_DIR})
    set_tests_properties(RunHosts.TwoRunsWithOtherPrefixesDomainsAndOutputsDoNotCollide PROPERTIES
                         LABELS system TIMEOUT 240 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)
  endif()
  # The .deb: CPack, dpkg -x into a fresh root, the loop from the unpacked binaries and /etc/mao.
  mao_add_test(install_test LABEL system SERIAL
    SOURCES integration/install_test.cpp
    LIBS mao_dds mao_sim mao_config)
  add_dependencies(install_test mao_default_etc ${MAO_INSTALLED_PROGRAMS})
  # Safety under faults: future samples, second writers, a restarted controller (processes, loopback DDS).
  mao_add_test(safety_test LABEL integration SERIAL
    SOURCES integration/safety_test.cpp
    LIBS mao_dds mao_service)
  add_dependencies(safety_test mao_controller mao_actuator mao_sensor_bridge mao_homology mao_scenario_player)
  # Stop-and-go of the actuator: the controller holds at the drive's target and resumes bumplessly (domains 225-228).
  mao_add_test(stop_and_go_test LABEL integration SERIAL
    SOURCES integration/stop_and_go_test.cpp
    LIBS mao_dds mao_service mao_config)
  add_dependencies(stop_and_go_test mao_controller mao_actuator mao_sensor_bridge mao_homology mao_scenario_player
    mao_cosmos_emulator)
  # One writer per stream: a stalled real writer keeps its stream against a second one (domains 76-78).
  mao_add_test(takeover_test LABEL integration SERIAL
    SOURCES integration/takeover_test.cpp
    LIBS mao_dds mao_service maoctl_tool)
  add_dependencies(takeover_test mao_controller mao_actuator mao_sensor_bridge mao_homology)
  # Faults from a scenario file through the services and emulators, against the batch simulator (domains 101-103).
  mao_add_test(fault_services_test LABEL integration SERIAL
    SOURCES integration/fault_services_test.cpp
    LIBS mao_dds mao_service mao_sim mao_config)
  add_dependencies(fault_services_test mao_controller mao_actuator mao_sensor_bridge mao_homology mao_scenario_player
                   mao_cosmos_emulator mao_correlator_emulator)
  # mao-actuator --backend cosmos against the emulator process, on loopback DDS (domain 41).
  mao_add_test(actuator_cosmos_test LABEL integration SERIAL
    SOURCES integration/actuator_cosmos_test.cpp
    LIBS mao_dds mao_service)
  add_dependencies(actuator_cosmos_test mao_actuator mao_cosmos_emulator mao_scenario_player mao_monitor mao_record maoctl)
  include(${CMAKE_CURRENT_SOURCE_DIR}/dds_tools.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/security.cmake)

  # mao-campaign's checkers and record reader on synthetic records (no DDS).
  mao_add_test(campaign_checkers_test LABEL unit
    SOURCES unit/campaign_checkers_test.cpp unit/campaign_file_test.cpp LIBS mao_campaign_core)
  # The supervisor's children inherit descriptors 0-2 only (fork/exec of /bin/ls).
  mao_add_test(campaign_supervisor_test LABEL unit
    SOURCES unit/campaign_supervisor_test.cpp LIBS mao_campaign_runner)

  # mao-campaign through the real services (domains 110-119): the short
  # campaign (under 5 minutes), a failing expectation, an interrupted run.
  mao_add_test(campaign_test LABEL system SERIAL
    SOURCES integration/campaign_test.cpp LIBS mao_campaign_core)
  add_dependencies(campaign_test mao_campaign mao_controller mao_actuator mao_sensor_bridge mao_homology
                   mao_scenario_player mao_record mao_sim_cli mao_correlator_emulator mao_cosmos_emulator)

  mao_add_test(correlator_test LABEL unit SOURCES unit/correlator_test.cpp LIBS mao_correlator)
  mao_add_test(correlator_udp_test LABEL integration SERIAL
    SOURCES integration/correlator_udp_test.cpp LIBS mao_correlator_net)
  add_dependencies(correlator_udp_test mao_vdif)
  # The sensor bridge's correlator source in-process (UDP on 127.0.0.1, no DDS).
  mao_add_test(correlator_source_test LABEL integration
    SOURCES integration/correlator_source_test.cpp LIBS mao_correlator_source mao_config)
  # The correlator source's time rules through the real bridge and mao-vdif (DDS domain 93).
  mao_add_test(correlator_safety_test LABEL integration SERIAL
    SOURCES integration/correlator_safety_test.cpp LIBS mao_dds mao_config)
  add_dependencies(correlator_safety_test mao_sensor_bridge mao_vdif)
  # The loop closed through the correlator path: emulator -> VDIF -> bridge -> controller.
  mao_add_test(correlator_loop_test LABEL rate SERIAL
    SOURCES integration/correlator_loop_test.cpp
    LIBS mao_dds mao_sim mao_config)
  add_dependencies(correlator_loop_test mao_controller mao_actuator mao_sensor_bridge mao_homology
                   mao_scenario_player mao_correlator_emulator mao_cosmos_emulator)
  # The correlator-fed bridge after a 1 s SIGSTOP drops its stale VDIF backlog
  # and resumes on fresh spectra (domain 210): a `rate` test, like the loop.
  mao_add_test(correlator_backlog_test LABEL rate SERIAL
    SOURCES integration/correlator_backlog_test.cpp LIBS mao_dds mao_config)
  add_dependencies(correlator_backlog_test mao_sensor_bridge mao_vdif)
  # The correlator emulator applies the scenario's correlator-path faults to
  # its VDIF (domain 103): a `rate` test, like the loop above.
  mao_add_test(correlator_fault_test LABEL rate SERIAL
    SOURCES integration/correlator_fault_test.cpp
    LIBS mao_dds mao_config mao_correlator)
  add_dependencies(correlator_fault_test mao_actuator mao_scenario_player mao_correlator_emulator)
  # fastddsgen and Fast DDS: IDL portability and a second vendor (tests/fastdds).
  add_subdirectory(fastdds)
  # tshark decodes a capture of mao's traffic on lo as RTPS with the shipped
  # profile deploy/wireshark/profiles/mao (domain 143; skipped, saying why,
  # without tshark or capture rights).
  mao_runs_test(system runs)
  if(runs)
    add_test(NAME Wireshark.TsharkDecodesMaoTrafficAsRtpsWithTopicNames
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/wireshark/rtps_capture_test.sh ${CMAKE_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR})
    set_tests_properties(Wireshark.TsharkDecodesMaoTrafficAsRtpsWithTopicNames PROPERTIES
                         LABELS system TIMEOUT 60 SKIP_RETURN_CODE 77
                         ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml")
  endif()
endif()

if(MAO_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(mao_bench bench/control_bench.cpp)
  target_link_libraries(mao_bench PRIVATE mao_sim mao_config mao_report benchmark::benchmark)
  add_executable(mao_correlator_bench bench/correlator_bench.cpp)
  target_link_libraries(mao_correlator_bench PRIVATE mao_correlator benchmark::benchmark)
  # The two threading models, as a two-process round trip (README, "Threading").
  add_executable(mao_dispatch_bench bench/dispatch_bench.cpp)
  target_link_libraries(mao_dispatch_bench PRIVATE mao_dds CLI11::CLI11)
endif()
