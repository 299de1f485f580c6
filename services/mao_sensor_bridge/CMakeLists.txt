# The correlator source is its own library so tests can drive it in-process
# (no DDS): VDIF over UDP -> EplReading.
add_library(mao_correlator_source correlator_epl_source.cpp vdif_condition.cpp)
target_include_directories(mao_correlator_source PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mao_correlator_source PUBLIC mao_correlator_net mao_control mao_config mao_dds)
add_library(mao_sensor_bridge_service sensor_bridge_service.cpp)
target_include_directories(mao_sensor_bridge_service PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mao_sensor_bridge_service PUBLIC mao_service mao_control mao_config mao_correlator_source)
add_executable(mao_sensor_bridge main.cpp)
set_target_properties(mao_sensor_bridge PROPERTIES OUTPUT_NAME mao-sensor-bridge)
target_link_libraries(mao_sensor_bridge PRIVATE mao_sensor_bridge_service)
