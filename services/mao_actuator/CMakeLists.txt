# mao_cosmos_backend: CosmosDrive, the COSMOS DriveBackend of the actuator.
add_library(mao_cosmos_backend cosmos_backend.cpp cosmos_offsets_file.cpp)
target_include_directories(mao_cosmos_backend PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mao_cosmos_backend PUBLIC mao_cosmos_net mao_control mao_scenario mao_node mao_dds)

add_library(mao_actuator_service actuator_service.cpp)
target_include_directories(mao_actuator_service PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mao_actuator_service PUBLIC mao_service mao_node mao_control mao_config mao_cosmos_backend mao_stats)
add_executable(mao_actuator main.cpp)
set_target_properties(mao_actuator PROPERTIES OUTPUT_NAME mao-actuator)
target_link_libraries(mao_actuator PRIVATE mao_actuator_service)
