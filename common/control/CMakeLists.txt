# mao_control: the pure control core (Eigen + standard library only).
add_library(mao_control
  awpi_controller.cpp
  first_order_plant.cpp
  homology.cpp
  length_unit.cpp
  measurement_model.cpp
  offset_schedule.cpp
  pseudo_inverse.cpp
  telescope_profile.cpp
)
target_include_directories(mao_control PUBLIC ${PROJECT_SOURCE_DIR}/common)
target_link_libraries(mao_control PUBLIC Eigen3::Eigen)
