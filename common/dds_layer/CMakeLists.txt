# mao_dds: a thin C++ layer over the Cyclone DDS C API - RAII entities, the
# QoS profiles (one place), listeners posted into a Boost.Asio io_context, and
# the embedded loopback domain configuration.
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/embedded_dds_config.cpp
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/embedded_dds_config.cpp
          -DINPUT=${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  DEPENDS ${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  VERBATIM)
add_library(mao_dds
  builtin_topics.cpp
  clock.cpp
  dds_error.cpp
  domain.cpp
  events.cpp
  names.cpp
  qos.cpp
  qos_match.cpp
  received_command.cpp
  status_partition.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_dds_config.cpp
)
target_include_directories(mao_dds PUBLIC ${PROJECT_SOURCE_DIR}/common)
target_link_libraries(mao_dds PUBLIC CycloneDDS::ddsc mao_idl Boost::headers)
