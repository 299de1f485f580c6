#pragma once
// A telescope profile: every number that describes one MAO installation -
// measurement matrix M, drive time constants T_s, AWPI gains, saturation
// limits u_bar, the actuator's travel, step and slew limits and the homology model -
// with the names of its axes and radiators. Plain data: the configuration
// layer fills it from a file, the controller, simulator and analysis read it.

#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

#include "control/awpi_controller.hpp"
#include "control/homology.hpp"
#include "control/length_unit.hpp"

namespace mao::control {

struct TelescopeProfile {
  std::string name;
  std::string description;
  std::string source;       // where it was read from (file path or "embedded:<name>")
  LengthUnit length_unit = LengthUnit::kArbitrary;  // unit of every length (control/length_unit.hpp)

  std::vector<std::string> axis_names;      // n, in the column order of M
  std::vector<std::string> radiator_names;  // m, in the row order of M

  Eigen::MatrixXd measurement_matrix;  // M, m x n (EPL per unit axis displacement)
  Eigen::VectorXd time_constant_s;     // T_s diagonal, s
  AwpiGains gains;                     // anti_windup filled in (default 1/k_p)
  Eigen::VectorXd saturation_limit;    // u_bar, length unit
  Eigen::VectorXd travel_limit;        // hard |p| limit of the actuator (inf: none)
  Eigen::VectorXd step_min;            // smallest per-cycle step the actuator applies (0: any)
  Eigen::VectorXd step_max;            // largest per-cycle step accepted (inf: any)
  // Largest commanded slew, length unit per second (inf: none): the actuator
  // moves its target at most this fast however many commands arrive. The
  // loader's default is step_max / sample_interval_s (the per-command limit at
  // the nominal period; inf when step_max is).
  Eigen::VectorXd slew_limit_per_s;

  std::shared_ptr<const HomologyModel> homology;
  std::string homology_id;

  double sample_interval_s = 0.0;  // the controller's nominal period
  Discretisation discretisation = Discretisation::kExactZoh;

  Eigen::Index radiator_count() const noexcept { return measurement_matrix.rows(); }
  Eigen::Index axis_count() const noexcept { return measurement_matrix.cols(); }
  AwpiConfig awpi_config() const;
};

}  // namespace mao::control
