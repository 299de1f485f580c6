# mao_service: the shell every service shares (lifecycle, status, operator
# commands, signals) over mao_dds, spdlog and Boost.Asio, and the process
# set-up around it (process_setup: options, realtime, affinity, logger,
# joining the domain).
add_library(mao_lifecycle lifecycle.cpp)
target_include_directories(mao_lifecycle PUBLIC ${PROJECT_SOURCE_DIR}/common)

# mao_roster (pure): who is on the bus - LOST and one-live-instance rules,
# the shell's status-detail keys, the operator endpoints' USER_DATA tag.
# Shared by the shell, maoctl and mao-monitor; expected.cpp: the components
# a status reader expects (MISSING when silent).
add_library(mao_roster roster.cpp expected.cpp)
target_include_directories(mao_roster PUBLIC ${PROJECT_SOURCE_DIR}/common)

# mao_command_client: the operator-command client (maoctl's send_command,
# read_status), the other half of the shell's command server.
add_library(mao_command_client command_client.cpp)
target_include_directories(mao_command_client PUBLIC ${PROJECT_SOURCE_DIR}/common)
target_link_libraries(mao_command_client PUBLIC mao_dds)

# mao_fault_message: the mao_fault message <-> scenario::Fault, and FaultBook
# (for the services' FaultFeed and the emulators).
add_library(mao_fault_message fault_message.cpp)
target_include_directories(mao_fault_message PUBLIC ${PROJECT_SOURCE_DIR}/common)
target_link_libraries(mao_fault_message PUBLIC mao_dds mao_scenario)

add_library(mao_service process_setup.cpp service_shell.cpp cpu_affinity.cpp input_gate.cpp fault_feed.cpp)
target_link_libraries(mao_service PUBLIC mao_fault_message mao_lifecycle mao_roster mao_dds mao_config mao_safety spdlog::spdlog CLI11::CLI11 mao_cli)
