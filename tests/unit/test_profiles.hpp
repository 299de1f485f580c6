#pragma once
// Profiles built in code from the paper's numbers, for tests that must not
// depend on the configuration layer.

#include <Eigen/Dense>
#include <limits>
#include <memory>

#include "control/awpi_controller.hpp"
#include "control/homology.hpp"
#include "control/telescope_profile.hpp"

namespace mao::testing {

inline Eigen::MatrixXd paper_measurement_matrix() {
  Eigen::MatrixXd m(5, 2);
  m << 1.960, -0.259, 1.607, -0.731, 1.607, 0.0, 1.607, 0.731, 1.607, 0.0;
  return m;
}

inline Eigen::VectorXd paper_w1() {
  Eigen::VectorXd w(5);
  w << 0.435, 0.302, 0.302, 0.376, 0.698;
  return w;
}

inline Eigen::VectorXd paper_w2() {
  Eigen::VectorXd w(5);
  w << 0.434, 0.224, 0.224, 0.597, 0.597;
  return w;
}

inline control::AwpiConfig paper_awpi_config(double u_bar = 4.0) {
  control::AwpiConfig c;
  c.measurement_matrix = paper_measurement_matrix();
  c.gains.integral = Eigen::VectorXd::Constant(2, 1.57);
  c.gains.proportional = Eigen::VectorXd::Constant(2, 0.316);
  c.saturation_limit = Eigen::VectorXd::Constant(2, u_bar);
  return c;
}

inline control::TelescopeProfile paper_profile(double u_bar = 4.0) {
  control::TelescopeProfile p;
  p.name = "paper-in-code";
  p.length_unit = mao::control::LengthUnit::kArbitrary;
  p.axis_names = {"Z", "X"};
  p.radiator_names = {"r1", "r2", "r3", "r4", "r5"};
  p.measurement_matrix = paper_measurement_matrix();
  p.time_constant_s = Eigen::VectorXd::Constant(2, 0.2);
  p.gains.integral = Eigen::VectorXd::Constant(2, 1.57);
  p.gains.proportional = Eigen::VectorXd::Constant(2, 0.316);
  p.gains.anti_windup = Eigen::VectorXd::Constant(2, 1.0 / 0.316);
  p.saturation_limit = Eigen::VectorXd::Constant(2, u_bar);
  p.travel_limit = Eigen::VectorXd::Constant(2, std::numeric_limits<double>::infinity());
  p.step_min = Eigen::VectorXd::Zero(2);
  p.step_max = Eigen::VectorXd::Constant(2, std::numeric_limits<double>::infinity());
  p.homology = std::make_shared<control::ZeroHomology>(5);
  p.homology_id = "zero";
  p.sample_interval_s = 0.001;
  return p;
}

}  // namespace mao::testing
