# mao_safety: the rules every input passes (pure, standard library only):
# freshness against the receiver's clock, order within one writer
# incarnation, one writer per stream.
add_library(mao_safety
  sample_gate.cpp
  reported_gate.cpp
)
target_include_directories(mao_safety PUBLIC ${PROJECT_SOURCE_DIR}/common)
