# mao_correlator: the correlator side of the EPL sensor bridge, pure (standard
# library only: no Asio, no logging): VDIF codec, spectrum assembler, feed
# pattern, EPL estimator, synthesizer and the raw recording format.
add_library(mao_correlator
  epl_estimator.cpp
  feed_pattern.cpp
  record_file.cpp
  spectrum_assembler.cpp
  synthesizer.cpp
  utc_time.cpp
  vdif.cpp
)
target_include_directories(mao_correlator PUBLIC ${PROJECT_SOURCE_DIR}/common)
