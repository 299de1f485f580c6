# mao-record: every mao topic to CSV, and run.csv joined per EPL sample in
# mao-sim's layout (drawable by its gnuplot script). record_core is the files
# and the join without DDS; recorder is the DDS shell and the command line.
# record_fields.inc, the columns of each topic's CSV, is written from
# idl/mao.idl by record_fields_gen (record_core.hpp states its rules).
add_executable(mao_record_fields_gen record_fields_gen.cpp)
set(mao_record_fields_inc ${CMAKE_CURRENT_BINARY_DIR}/record_fields.inc)
add_custom_command(OUTPUT ${mao_record_fields_inc}
  COMMAND mao_record_fields_gen ${PROJECT_SOURCE_DIR}/idl/mao.idl ${mao_record_fields_inc}
  DEPENDS mao_record_fields_gen ${PROJECT_SOURCE_DIR}/idl/mao.idl
  COMMENT "mao-record's CSV columns from idl/mao.idl")

add_library(mao_record_tool record_core.cpp recorder.cpp ${mao_record_fields_inc})
target_include_directories(mao_record_tool PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(mao_record_tool PUBLIC mao_dds mao_idl mao_report mao_cli)

add_executable(mao_record main.cpp)
set_target_properties(mao_record PROPERTIES OUTPUT_NAME mao-record)
target_link_libraries(mao_record PRIVATE mao_record_tool)
