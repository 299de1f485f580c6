# mao_stats: percentiles of latency samples (pure, standard library).
add_library(mao_stats latency.cpp)
target_include_directories(mao_stats PUBLIC ${PROJECT_SOURCE_DIR}/common)
