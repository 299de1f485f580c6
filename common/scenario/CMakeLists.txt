# mao_scenario: disturbance, elevation and noise scenarios (pure: Eigen + std).
add_library(mao_scenario
  scenario.cpp
  fault.cpp
  fault_injector.cpp
  von_karman.cpp
)
target_include_directories(mao_scenario PUBLIC ${PROJECT_SOURCE_DIR}/common)
target_link_libraries(mao_scenario PUBLIC Eigen3::Eigen)
