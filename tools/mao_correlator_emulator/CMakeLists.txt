# mao-correlator-emulator: follows mao_state / mao_disturbance / mao_elevation
# and sends the correlator's VDIF stream for y = M p + g_true + w over UDP.
add_library(mao_correlator_emulator_tool emulator.cpp)
target_include_directories(mao_correlator_emulator_tool PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mao_correlator_emulator_tool PUBLIC mao_correlator_net mao_dds mao_idl mao_control mao_config mao_cli mao_fault_message)

add_executable(mao_correlator_emulator main.cpp)
set_target_properties(mao_correlator_emulator PROPERTIES OUTPUT_NAME mao-correlator-emulator)
target_link_libraries(mao_correlator_emulator PRIVATE mao_correlator_emulator_tool)
