# maoctl: operator commands to mao's services (each acknowledged) and the
# components' status table. The logic is a library so tests drive it in-process.
add_library(maoctl_tool maoctl.cpp named_values.cpp)
target_include_directories(maoctl_tool PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(maoctl_tool PUBLIC mao_command_client mao_dds mao_idl mao_cli mao_roster mao_config)

add_executable(maoctl main.cpp)
target_link_libraries(maoctl PRIVATE maoctl_tool)
