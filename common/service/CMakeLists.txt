# mao_service: the shell every service shares (lifecycle, status, operator
# commands, signals) over mao_dds, spdlog and Boost.Asio.
add_library(mao_lifecycle lifecycle.cpp)
target_include_directories(mao_lifecycle PUBLIC ${PROJECT_SOURCE_DIR}/common)

add_library(mao_service service_shell.cpp cpu_affinity.cpp input_gate.cpp)
target_link_libraries(mao_service PUBLIC mao_lifecycle mao_dds mao_config mao_safety spdlog::spdlog CLI11::CLI11 mao_cli)
