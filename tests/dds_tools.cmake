# The operator and monitoring tools (maoctl, mao-monitor, mao-record) against
# a fake component and synthetic samples, over loopback-only DDS.
# Included from tests/CMakeLists.txt (needs mao_add_test and the tools'
# folders tools/maoctl, tools/mao_monitor, tools/mao_record).
mao_add_test(tools_dds_test LABEL integration
  SOURCES unit/tools_dds_test.cpp
  LIBS maoctl_tool mao_monitor_tool mao_record_tool)

# The roster's rules (pure): LOST, seniority of two live instances, detail keys.
mao_add_test(roster_test LABEL unit SOURCES unit/roster_test.cpp LIBS mao_roster)

# Operator safety through the real services as processes (issue 9 items 4, 6,
# 7, 10): one live instance per role, commands that arrive (200 tries with
# the full system and the recorder), LOST after kill -9, FAULT exit code,
# an explicit --sample-interval 0 refused.
mao_add_test(operator_safety_test LABEL integration SERIAL
  SOURCES integration/operator_safety_test.cpp
  LIBS maoctl_tool mao_dds)
add_dependencies(operator_safety_test mao_controller mao_actuator mao_sensor_bridge mao_homology
                 mao_scenario_player maoctl mao_monitor mao_record)
