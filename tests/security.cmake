# DDS Security (README, "DDS Security"): the keystore tool and its policy,
# and the secured services as processes against forged participants.
# Included from tests/CMakeLists.txt (needs mao_add_test).

# A participant trying what DDS Security should refuse (test-only, not installed).
add_executable(mao_test_forger integration/forger.cpp)
set_target_properties(mao_test_forger PROPERTIES OUTPUT_NAME mao-test-forger)
target_link_libraries(mao_test_forger PRIVATE mao_dds mao_idl mao_cli)

mao_add_test(security_test LABEL system SERIAL
  SOURCES integration/security_test.cpp
  LIBS mao_dds mao_service)
add_dependencies(security_test mao_test_forger mao_controller mao_actuator mao_sensor_bridge mao_homology
                 mao_scenario_player maoctl mao_monitor mao_record)
