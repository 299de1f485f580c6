#pragma once
// Batch simulation of the closed MAO loop, in-process and faster than real
// time: scenario -> measurement model -> AWPI controller -> first-order drive.
//
// Step k at t_k = k h (k = 0 .. N, N = round(duration / h)):
//   w_k = w(t_k), gamma_k = gamma(t_k)
//   y_k = M p_k + g_true(gamma_k) + w_k + n_k          (MeasurementModel)
//   controller step with y_k, g_model(gamma_k), h      (AwpiController)
//   p_{k+1} = exact ZOH of T dp/dt + p = u_k over h     (FirstOrderPlant)
// The sample reports p_k, the position the measurement saw.
// advance() does not allocate, throw or log.

#include <Eigen/Dense>
#include <cstddef>
#include <memory>

#include "control/awpi_controller.hpp"
#include "control/first_order_plant.hpp"
#include "control/measurement_model.hpp"
#include "control/telescope_profile.hpp"
#include "scenario/scenario.hpp"

namespace mao::sim {

struct SimulationSample {
  std::size_t index = 0;
  double t_s = 0.0;
  double elevation_rad = 0.0;
  Eigen::VectorXd w;  // disturbance, m
  Eigen::VectorXd y;  // measured EPL, m
  Eigen::VectorXd g;  // homology correction the controller used, m
  Eigen::VectorXd p;  // drive position at t, n
  const control::AwpiStepResult* control = nullptr;  // q_hat, xi_hat, v, u_tilde, u
};

class BatchSimulator {
 public:
  // Throws std::invalid_argument when the scenario does not fit the profile or
  // the step is not finite and > 0. The simulator keeps references to neither.
  BatchSimulator(const control::TelescopeProfile& profile, const scenario::Scenario& scenario,
                 double step_s);

  bool done() const noexcept { return next_index_ > step_count_; }
  // Number of intervals N; there are N + 1 samples (t = 0 .. duration).
  std::size_t step_count() const noexcept { return step_count_; }
  double step_s() const noexcept { return step_s_; }

  // Computes the next sample. Must not be called when done().
  const SimulationSample& advance() noexcept;

  control::AwpiController& controller() noexcept { return controller_; }
  const control::FirstOrderPlant& plant() const noexcept { return plant_; }

 private:
  scenario::Scenario scenario_;
  control::AwpiController controller_;
  control::FirstOrderPlant plant_;
  control::MeasurementModel measurement_;
  double step_s_;
  std::size_t step_count_;
  std::size_t next_index_ = 0;
  Eigen::VectorXd g_true_;
  SimulationSample sample_;
};

}  // namespace mao::sim
