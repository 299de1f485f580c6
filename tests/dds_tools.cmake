# The operator and monitoring tools (maoctl, mao-monitor, mao-record) against
# a fake component and synthetic samples, over loopback-only DDS.
# Included from tests/CMakeLists.txt (needs mao_add_test and the tools'
# folders tools/maoctl, tools/mao_monitor, tools/mao_record).
mao_add_test(tools_dds_test LABEL integration
  SOURCES unit/tools_dds_test.cpp
  LIBS maoctl_tool mao_monitor_tool mao_record_tool)

# mao-record's columns against idl/mao.idl (the drift guard) and its files
# byte for byte against main's before the one CSV writer (no DDS traffic).
# Its mao_fault.csv read back by mao-campaign's record reader (mao_campaign_core).
mao_add_test(record_fields_test LABEL unit SOURCES unit/record_fields_test.cpp LIBS mao_record_tool mao_campaign_core)

# The roster's rules (pure): LOST, seniority of two live instances, detail keys.
mao_add_test(roster_test LABEL unit SOURCES unit/roster_test.cpp LIBS mao_roster)

# Operator safety through the real services as processes (issue 9 items 4, 6,
# 7, 10): one live instance per role, commands that arrive (200 tries with
# the full system and the recorder), LOST after kill -9, FAULT exit code,
# an explicit --sample-interval 0 refused.
mao_add_test(operator_safety_test LABEL integration SERIAL
  SOURCES integration/operator_safety_test.cpp
  LIBS maoctl_tool mao_dds mao_campaign_core)
add_dependencies(operator_safety_test mao_controller mao_actuator mao_sensor_bridge mao_homology
                 mao_scenario_player maoctl mao_monitor mao_record)

# mao-spy (tools/mao_spy) as a process against types it has never seen: the
# test's own IDL (compiled into this test only, never into mao-spy), ddsperf's
# and, through the list, QoS matches checked against Cyclone's own statuses.
# Domains 150-154.
find_package(nlohmann_json 3 REQUIRED)
idlc_generate(TARGET spy_test_types FILES ${CMAKE_CURRENT_SOURCE_DIR}/integration/spy/spy_test_types.idl)
mao_add_test(spy_test LABEL integration
  SOURCES integration/spy_test.cpp
  LIBS mao_spy_tool spy_test_types nlohmann_json::nlohmann_json)
target_include_directories(spy_test PRIVATE ${CMAKE_CURRENT_BINARY_DIR} ${PROJECT_SOURCE_DIR}/common)
add_dependencies(spy_test mao_spy)

# The RxO and partition rules mao-spy reports with (pure, no DDS traffic).
mao_add_test(qos_match_test LABEL unit SOURCES unit/qos_match_test.cpp LIBS mao_dds)

# mao-spy against mao: mao-homology as a process, the test writing mao_elevation
# (mao's types are compiled into this test, never into mao-spy). Domain 155.
mao_add_test(spy_mao_test LABEL integration
  SOURCES integration/spy_mao_test.cpp
  LIBS mao_dds mao_idl nlohmann_json::nlohmann_json)
target_include_directories(spy_mao_test PRIVATE ${PROJECT_SOURCE_DIR}/common)
add_dependencies(spy_mao_test mao_spy mao_homology)
