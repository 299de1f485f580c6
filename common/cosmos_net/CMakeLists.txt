# mao_cosmos_net: the TCP client of COSMOS (Boost.Asio, spdlog) over the pure
# protocol library mao_cosmos.
add_library(mao_cosmos_net cosmos_client.cpp)
target_include_directories(mao_cosmos_net PUBLIC ${PROJECT_SOURCE_DIR}/common)
target_link_libraries(mao_cosmos_net PUBLIC mao_cosmos Boost::headers spdlog::spdlog)
