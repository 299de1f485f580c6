add_executable(mao_sim_cli main.cpp)
set_target_properties(mao_sim_cli PROPERTIES OUTPUT_NAME mao-sim)
target_link_libraries(mao_sim_cli PRIVATE mao_sim_tool)

# The tool's logic as a library, so tests drive it in-process too.
add_library(mao_sim_tool sim_tool.cpp)
target_include_directories(mao_sim_tool PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mao_sim_tool PUBLIC mao_sim mao_config mao_report CLI11::CLI11 mao_cli)
