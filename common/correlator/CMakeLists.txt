# mao_correlator: the correlator side of the EPL sensor bridge, pure (standard
# library only: no Asio, no logging): VDIF codec, spectrum assembler, feed
# pattern, EPL estimator, synthesizer and the raw recording format.
add_library(mao_correlator
  backlog_gate.cpp
  epl_estimator.cpp
  feed_pattern.cpp
  record_file.cpp
  spectrum_assembler.cpp
  stream_time_gate.cpp
  synthesizer.cpp
  utc_time.cpp
  vdif.cpp
)
target_include_directories(mao_correlator PUBLIC ${PROJECT_SOURCE_DIR}/common)
# The synthesizer feeds mao-correlator-emulator in real time: 16384 channels
# (a sine, a cosine and two normal deviates each) per 5 ms integration. Unoptimised
# (Debug, with the sanitizers) it takes ~7 ms per spectrum and the emulator
# falls behind, so it is optimised in Debug builds too (the sanitizers stay).
set_source_files_properties(synthesizer.cpp PROPERTIES COMPILE_OPTIONS "$<$<CONFIG:Debug>:-O2>")
