# mao-campaign: runs fault campaigns through the real services and judges the
# whole record. mao_campaign_core is the pure part (the record, the checkers,
# the campaign file, the report; no DDS, no processes); the tool adds the
# processes.
add_library(mao_campaign_core campaign_record.cpp checkers.cpp campaign_file.cpp campaign_report.cpp)
target_include_directories(mao_campaign_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mao_campaign_core PUBLIC mao_config PRIVATE tomlplusplus::tomlplusplus)

add_library(mao_campaign_runner supervisor.cpp runner.cpp fault_listener.cpp site_hosts.cpp)
target_link_libraries(mao_campaign_runner PUBLIC mao_campaign_core mao_config mao_report PRIVATE CLI11::CLI11 mao_cli mao_fault_message)

add_executable(mao_campaign main.cpp)
set_target_properties(mao_campaign PROPERTIES OUTPUT_NAME mao-campaign)
target_link_libraries(mao_campaign PRIVATE mao_campaign_runner)
