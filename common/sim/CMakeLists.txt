# mao_sim: the batch simulator's engine (pure: Eigen + std). The tool
# mao-sim and, later, the services run this same code.
add_library(mao_sim
  batch_simulator.cpp
  segment_summary.cpp
)
target_include_directories(mao_sim PUBLIC ${PROJECT_SOURCE_DIR}/common)
target_link_libraries(mao_sim PUBLIC mao_control mao_scenario mao_safety)
