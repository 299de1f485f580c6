# mao_cosmos: the COSMOS text protocol (commands, reply parsers, JST time) and
# the limits checked before sending. Pure: standard library only.
add_library(mao_cosmos
  limits.cpp
  protocol.cpp
)
target_include_directories(mao_cosmos PUBLIC ${PROJECT_SOURCE_DIR}/common)
