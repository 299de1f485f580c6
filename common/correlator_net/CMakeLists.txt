# mao_correlator_net: UDP transport (Boost.Asio) for the correlator's VDIF
# datagrams: listener, VDIF receiver (listener + assembler) and sender.
add_library(mao_correlator_net udp.cpp)
target_include_directories(mao_correlator_net PUBLIC ${PROJECT_SOURCE_DIR}/common)
target_link_libraries(mao_correlator_net PUBLIC mao_correlator Boost::headers)
