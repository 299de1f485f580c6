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
//
// Faults (the scenario's [[fault]] entries applied to the EPL samples, the
// elevation and the drive; fault_injector.hpp) follow the services' rules
// exactly, so the batch run predicts the distributed one:
//   - y_k passes the EplFaultInjector at t_k (values, valid flags, dropped,
//     delayed, time offsets, a new writer incarnation);
//   - a sample published reaches the controller delay_s later (at the first
//     step at or after it) and passes the same safety::SampleGate as in
//     mao-controller (max future --max-clock-skew, max age EPL deadline +
//     skew, writer silence the EPL deadline; the receiver's clock is t_k);
//   - the controller then does what ControllerService::handle does: a new
//     writer has no interval, the valid finite feeds are used
//     (AwpiController::use_radiators), fewer than min_radiators or an
//     undetermined axis hold; a step that is not held sends a command;
//   - no sample accepted for longer than the EPL deadline: hold (the
//     controller's watchdog), so a dropped sample is a held step and the next
//     one resumes without integrating the gap;
//   - a command reaches the drive unless commands-lost takes it (it counts as
//     arrived: the actuator received it); the drive steps with the
//     DriveFaultInjector;
//   - no command for longer than the actuator's command deadline: the
//     actuator holds, its target becomes the drive's position (as
//     mao-actuator's hold with the simulated drive), until the next command.
// Without faults none of this runs: the loop is the plain one above.
// The services' logic, node::ControllerNode (common/node), is not run here:
// it starts every closed loop bumplessly from the actuator's reported target
// (AwpiController::track) and holds on homology age and a stale actuator
// state, inputs this loop does not have. Run from v = 0 as here, its first
// command would differ (0 against -K_p xi_hat(0)) whenever xi_hat(0) != 0 -
// noise, a disturbance at t = 0 - and the integrator would carry that;
// and advance() does not allocate, while the node's holds build their reason
// text. What both run is the same: safety::SampleGate and AwpiController
// (use_radiators, hold, step).

#include <Eigen/Dense>
#include <cstddef>
#include <memory>

#include "control/awpi_controller.hpp"
#include "control/first_order_plant.hpp"
#include "control/measurement_model.hpp"
#include "control/telescope_profile.hpp"
#include "safety/sample_gate.hpp"
#include "scenario/fault_injector.hpp"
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
  // With faults: whether the controller stepped on a sample at t (false: no
  // sample accepted, the command of the last step is kept), whether it is
  // holding, and how many faults acted on this step's EPL sample.
  bool controller_stepped = true;
  bool holding = false;
  int faults_acting = 0;
};

// The controller service's settings the faulty loop follows (defaults as in
// mao-controller and the service shell).
struct FaultLoopSettings {
  double epl_deadline_s = 0.0;    // 0: 1.5 x the profile's sample_interval_s (--epl-deadline)
  double max_clock_skew_s = 0.05; // --max-clock-skew
  int min_radiators = 0;          // 0: control::default_min_radiators(m, n) (--min-radiators)
  double command_deadline_s = 0.0;  // 0: 2 x the profile's sample_interval_s (mao-actuator --command-deadline)
};

class BatchSimulator {
 public:
  // Throws std::invalid_argument when the scenario does not fit the profile or
  // the step is not finite and > 0. The simulator keeps references to neither.
  BatchSimulator(const control::TelescopeProfile& profile, const scenario::Scenario& scenario,
                 double step_s, FaultLoopSettings fault_settings = {});

  bool done() const noexcept { return next_index_ > step_count_; }
  // Number of intervals N; there are N + 1 samples (t = 0 .. duration).
  std::size_t step_count() const noexcept { return step_count_; }
  double step_s() const noexcept { return step_s_; }

  // Computes the next sample. Must not be called when done().
  const SimulationSample& advance() noexcept;

  control::AwpiController& controller() noexcept { return controller_; }
  const control::FirstOrderPlant& plant() const noexcept { return plant_; }
  // Whether the scenario has faults this simulator applies.
  bool faulty() const noexcept { return faulty_; }

 private:
  // One EPL sample between the injector and the controller (delayed ones wait).
  struct PendingSample {
    bool used = false;
    double deliver_at_s = 0.0;
    std::uint64_t incarnation = 0, sequence = 0;
    std::int64_t source_time_ns = 0;
    Eigen::VectorXd y;
    Eigen::Matrix<bool, Eigen::Dynamic, 1> valid;
  };
  void advance_with_faults(std::size_t k, double t) noexcept;
  void deliver(const PendingSample& s, std::int64_t now_ns) noexcept;

  scenario::Scenario scenario_;
  control::AwpiController controller_;
  control::FirstOrderPlant plant_;
  control::MeasurementModel measurement_;
  double step_s_;
  std::size_t step_count_;
  std::size_t next_index_ = 0;
  Eigen::VectorXd g_true_;
  SimulationSample sample_;
  // The faulty loop (faulty_ only).
  bool faulty_ = false;
  std::vector<scenario::Fault> faults_;
  scenario::EplFaultInjector epl_faults_;
  scenario::DriveFaultInjector drive_faults_;
  safety::SampleGate gate_;
  double epl_deadline_s_ = 0.0;
  Eigen::Index min_radiators_ = 0;
  std::vector<PendingSample> pending_;  // fixed pool, sized for the longest delay
  std::uint64_t incarnation_ = 1, sequence_ = 0;
  std::int64_t previous_source_ns_ = 0;  // of the last accepted sample (0: none, or a new writer)
  std::int64_t last_accept_ns_ = 0;
  double command_deadline_s_ = 0.0;
  double last_command_s_ = 0.0;
  bool commanded_ = false, actuator_holding_ = false;
  bool accepted_any_ = false, stepped_ = false;
  Eigen::VectorXd y_used_, target_, p_work_;
  Eigen::Matrix<bool, Eigen::Dynamic, 1> valid_, used_;
};

}  // namespace mao::sim
