# mao-cosmos-emulator: COSMOS look-alike for tests and bench runs. The server is
# a library so it could also run in-process.
add_library(mao_cosmos_emulator_lib emulator.cpp)
target_include_directories(mao_cosmos_emulator_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mao_cosmos_emulator_lib PUBLIC mao_cosmos mao_scenario Boost::headers)

add_executable(mao_cosmos_emulator main.cpp)
set_target_properties(mao_cosmos_emulator PROPERTIES OUTPUT_NAME mao-cosmos-emulator)
target_link_libraries(mao_cosmos_emulator PRIVATE mao_cosmos_emulator_lib mao_cli mao_fault_message)
