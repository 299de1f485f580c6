# mao-analyze: loop analysis of a telescope profile (projection, poles,
# margins, |S| over frequency, discrete and anti-windup stability at h).
add_executable(mao_analyze main.cpp)
set_target_properties(mao_analyze PROPERTIES OUTPUT_NAME mao-analyze)
target_link_libraries(mao_analyze PRIVATE mao_analysis mao_config mao_report CLI11::CLI11 mao_cli)
