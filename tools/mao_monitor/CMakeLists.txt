# mao-monitor: rates, latest values, deadline misses and end-to-end latencies
# of every mao topic. monitor_core is the bookkeeping without DDS (tested as
# pure functions); monitor is the DDS shell and the command line.
add_library(mao_monitor_tool monitor_core.cpp monitor.cpp)
target_include_directories(mao_monitor_tool PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mao_monitor_tool PUBLIC mao_dds mao_idl mao_cli mao_stats mao_roster mao_config)

add_executable(mao_monitor main.cpp)
set_target_properties(mao_monitor PROPERTIES OUTPUT_NAME mao-monitor)
target_link_libraries(mao_monitor PRIVATE mao_monitor_tool)
