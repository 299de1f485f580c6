# mao_analysis: loop analysis of the AWPI loop (pure: Eigen + standard library).
add_library(mao_analysis loop_analysis.cpp)
target_include_directories(mao_analysis PUBLIC ${PROJECT_SOURCE_DIR}/common)
target_link_libraries(mao_analysis PUBLIC mao_control)
