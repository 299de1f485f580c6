# mao-vdif: record, replay and emulate the correlator's VDIF stream. The
# tool's logic is a library so tests can drive its parsers in-process.
add_library(mao_vdif_tool vdif_tool.cpp)
target_include_directories(mao_vdif_tool PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mao_vdif_tool PUBLIC mao_correlator_net mao_cli)

add_executable(mao_vdif main.cpp)
set_target_properties(mao_vdif PROPERTIES OUTPUT_NAME mao-vdif)
target_link_libraries(mao_vdif PRIVATE mao_vdif_tool)
