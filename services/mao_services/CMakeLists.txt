# mao-services: the composition host. Each service's main.cpp is compiled
# here a second time with MAO_COMPOSITION_HOST (its run_<name> without a
# main), so the services' binaries and the host share one program text.
add_executable(mao_services main.cpp
  ${PROJECT_SOURCE_DIR}/services/mao_actuator/main.cpp
  ${PROJECT_SOURCE_DIR}/services/mao_controller/main.cpp
  ${PROJECT_SOURCE_DIR}/services/mao_homology/main.cpp
  ${PROJECT_SOURCE_DIR}/services/mao_scenario_player/main.cpp
  ${PROJECT_SOURCE_DIR}/services/mao_sensor_bridge/main.cpp)
set_target_properties(mao_services PROPERTIES OUTPUT_NAME mao-services)
target_compile_definitions(mao_services PRIVATE MAO_COMPOSITION_HOST)
target_link_libraries(mao_services PRIVATE mao_actuator_service mao_controller_service mao_homology_service
                      mao_scenario_player_service mao_sensor_bridge_service)
