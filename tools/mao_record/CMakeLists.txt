# mao-record: every mao topic to CSV, and run.csv joined per EPL sample in
# mao-sim's layout (drawable by its gnuplot script). record_core is the files
# and the join without DDS; recorder is the DDS shell and the command line.
add_library(mao_record_tool record_core.cpp recorder.cpp)
target_include_directories(mao_record_tool PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mao_record_tool PUBLIC mao_dds mao_idl mao_report mao_cli)

add_executable(mao_record main.cpp)
set_target_properties(mao_record PROPERTIES OUTPUT_NAME mao-record)
target_link_libraries(mao_record PRIVATE mao_record_tool)
