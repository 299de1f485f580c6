# mao-spy: a generic inspector of a DDS domain from the builtin topics and the
# discovered type information. No application type (no mao_idl) is used:
# type_tree reads TypeObjects, sample_json walks a sample by its descriptor's
# ops, spy is the command line.
find_package(nlohmann_json 3 REQUIRED)
add_library(mao_spy_tool spy.cpp type_tree.cpp sample_json.cpp)
target_include_directories(mao_spy_tool PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mao_spy_tool PUBLIC mao_dds mao_cli nlohmann_json::nlohmann_json)

add_executable(mao_spy main.cpp)
set_target_properties(mao_spy PROPERTIES OUTPUT_NAME mao-spy)
target_link_libraries(mao_spy PRIVATE mao_spy_tool)
