# mao_cli: small command-line helpers shared by the tools (header-only).
add_library(mao_cli INTERFACE)
target_include_directories(mao_cli INTERFACE ${PROJECT_SOURCE_DIR}/common)
target_link_libraries(mao_cli INTERFACE CLI11::CLI11)
