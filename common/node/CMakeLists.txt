# mao_node: the services' per-sample logic as plain classes (pure: Eigen +
# std, no DDS, logging or Asio): ControllerNode (mao-controller) and
# ActuatorNode (mao-actuator). The services adapt topics to them; unit tests
# drive them with their own clock.
add_library(mao_node
  controller_node.cpp
  actuator_node.cpp
)
target_include_directories(mao_node PUBLIC ${PROJECT_SOURCE_DIR}/common)
target_link_libraries(mao_node PUBLIC mao_control mao_safety mao_scenario)
