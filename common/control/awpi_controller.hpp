#pragma once
// Anti-windup PI (AWPI) controller for millimetre-wave adaptive optics.
//
// Continuous-time law (Jikuya et al., SPIE 2026, eqs. AWPI-00..03):
//
//   q_hat   = y - g(gamma)                         estimated residual        (m)
//   xi_hat  = M^+ q_hat                            estimated actuation coeff. (n)
//   dv/dt   = xi_hat + K_a (u_tilde - u)           integrator variable        (n)
//   u_tilde = -K_i v - K_p xi_hat                  unsaturated input          (n)
//   u       = sat(u_tilde),  |u_i| <= u_bar_i      position command           (n)
//
// for m radiators and n drive axes, M (m x n) of full column rank, K_i, K_p,
// K_a diagonal with K_i > 0, K_p >= 0, K_a >= 0 (K_a defaults to K_p^-1, the
// classical tracking time constant 1/(k_i k_a) = k_p/k_i).
//
// Discretisation. Measurements arrive at times t_k with intervals h_k that may
// vary. On sample k the controller first advances v over [t_{k-1}, t_k] with
// the previous xi_hat held (zero-order hold of the measurement), then forms
// xi_hat, u_tilde and u from the new sample. Two integrators are offered:
//
//  * kExactZoh (default): the integrator ODE is solved exactly for the held
//    xi_hat, including the switches between the unsaturated region
//    (dv/dt = xi_hat) and the saturated ones (dv/dt = xi_hat - k_i k_a
//    (v - v_boundary)), located in closed form. The anti-windup local loop
//    then contracts by exp(-h k_i k_a) per step: stable at every h. Without
//    saturation this is v_k = v_{k-1} + h xi_{k-1}. The discrete solution
//    converges to the continuous one at first order in h.
//  * kForwardEuler: v_k = v_{k-1} + h (xi_{k-1} + K_a (u_tilde_{k-1} - u_{k-1})),
//    the scheme of the group's current tool (with the paper's sign). Its
//    anti-windup loop multiplies by (1 - h k_i k_a) and diverges for
//    h > 2/(k_i k_a); kept to demonstrate that and for comparison.
//
// Real-time contract: step() does not allocate, throw or log. Bad input
// (wrong size, non-finite values, negative or non-finite interval) is refused
// with a status in the result and leaves every state untouched.

#include <Eigen/Dense>
#include <cstdint>
#include <string>

#include "control/pseudo_inverse.hpp"

namespace mao::control {

enum class Discretisation : std::uint8_t { kExactZoh, kForwardEuler };

const char* to_string(Discretisation d) noexcept;

// Diagonal gains, one entry per axis.
struct AwpiGains {
  Eigen::VectorXd integral;      // k_i per axis, 1/s, > 0
  Eigen::VectorXd proportional;  // k_p per axis, dimensionless, >= 0
  Eigen::VectorXd anti_windup;   // k_a per axis, dimensionless, >= 0; empty: 1/k_p
};

struct AwpiConfig {
  Eigen::MatrixXd measurement_matrix;  // M, m x n, full column rank
  AwpiGains gains;
  Eigen::VectorXd saturation_limit;    // u_bar per axis, > 0 (infinity: no limit)
  Discretisation discretisation = Discretisation::kExactZoh;
};

enum class StepStatus : std::uint8_t {
  kOk,                // integrated and produced a new command
  kHeld,              // hold mode: integrator frozen, last command kept
  kRejectedInput,     // y or g of the wrong size or not finite: nothing changed
  kRejectedInterval,  // h negative or not finite: nothing changed
};

const char* to_string(StepStatus s) noexcept;

// Diagnostics of one step. Sized once at construction; step() only writes it.
struct AwpiStepResult {
  Eigen::VectorXd q_hat;       // m
  Eigen::VectorXd xi_hat;      // n
  Eigen::VectorXd v;           // n, integrator after the step
  Eigen::VectorXd u_tilde;     // n
  Eigen::VectorXd u;           // n, the command to apply
  Eigen::VectorXi saturation;  // n: -1 at -u_bar, +1 at +u_bar, 0 inside
  StepStatus status = StepStatus::kOk;
  double interval_s = 0.0;     // h used for this step (0 on the first step)
};

class AwpiController {
 public:
  // Validates the configuration (throws std::invalid_argument naming the bad
  // value) and computes M^+ once.
  explicit AwpiController(const AwpiConfig& config);

  // One controller step for measurement y (m) with homology correction g (m),
  // taken interval_s after the previous sample (ignored on the first step and
  // on the first step after hold or reset). Returns the controller's own
  // result buffer, valid until the next call.
  const AwpiStepResult& step(const Eigen::Ref<const Eigen::VectorXd>& y,
                             const Eigen::Ref<const Eigen::VectorXd>& g,
                             double interval_s) noexcept;

  // Back to v = 0, u = 0, no previous sample, hold released, no remembered
  // residual r, no pending track().
  void reset() noexcept;

  // Hold: later steps compute q_hat and xi_hat but freeze v and repeat the
  // last command. release() resumes; the interval spent in hold is not
  // integrated.
  void hold() noexcept;
  void release() noexcept;
  bool holding() const noexcept { return holding_; }

  // Replaces the gains (validated as in the constructor; throws and keeps the
  // old gains on error). Bumpless: v is rescaled so that u_tilde computed from
  // the last xi_hat is unchanged, v' = K_i'^-1 (K_i v + (K_p - K_p') xi_hat).
  void set_gains(const AwpiGains& gains);

  // Estimates xi_hat from the radiators marked true only, bumplessly:
  //   xi_hat = M_S^+ (q_hat - r),   r = (I - Pi) q_hat of the last step that
  // used every radiator (0 before one), with M_S = M with the other rows
  // zeroed (their y and g are ignored; pass finite values). Subtracting r
  // keeps the insuppressible part of the disturbance out of the subset's
  // estimate: for the same w, xi_hat does not move when the set changes
  // (without it, by M_S^+ (I - Pi) w: millimetres in u for the paper's w1).
  // The price: a radiator that was wrong while still used leaves its mark in
  // r until every radiator is used again or reset() clears r; the current
  // value of an unused radiator never enters. Returns false and keeps the current set when M_S is not of
  // full column rank n (too few radiators, or the wrong ones). Computes the
  // pseudo-inverse (allocating) only when the set changes; all true restores
  // the full M^+. Throws std::invalid_argument if used.size() != m.
  bool use_radiators(const Eigen::Matrix<bool, Eigen::Dynamic, 1>& used);
  const Eigen::Matrix<bool, Eigen::Dynamic, 1>& radiators_used() const noexcept { return used_; }

  // Bumpless start: the next step that is not held sets the integrator so
  // that its u_tilde equals u_now (n, the drive's position or target now),
  //   v = -K_i^-1 (u_now + K_p xi_hat),
  // instead of integrating; later steps integrate from there (the same rule
  // as set_gains: u_tilde continuous). For a controller that starts, is
  // enabled or takes over while the subreflector is away from zero. Throws
  // std::invalid_argument for a wrong size or a non-finite value.
  void track(const Eigen::Ref<const Eigen::VectorXd>& u_now);
  bool tracking() const noexcept { return track_pending_; }
  // The insuppressible residual r remembered for degraded mode (m).
  const Eigen::VectorXd& insuppressible_residual() const noexcept { return residual_; }

  // Sets the integrator state directly (e.g. to restore a saved state).
  void set_integrator(const Eigen::Ref<const Eigen::VectorXd>& v);

  Eigen::Index radiator_count() const noexcept { return m_; }
  Eigen::Index axis_count() const noexcept { return n_; }
  const Eigen::MatrixXd& measurement_matrix() const noexcept { return measurement_matrix_; }
  const PseudoInverse& pseudo_inverse() const noexcept { return pinv_; }  // of the full M
  const AwpiGains& gains() const noexcept { return gains_; }
  const Eigen::VectorXd& saturation_limit() const noexcept { return saturation_limit_; }
  Discretisation discretisation() const noexcept { return discretisation_; }
  const AwpiStepResult& last_result() const noexcept { return result_; }

  // Validates gains for n axes; returns them with K_a filled in. Throws
  // std::invalid_argument naming the axis and value.
  static AwpiGains validated_gains(const AwpiGains& gains, Eigen::Index n);

 private:
  Eigen::Index m_;
  Eigen::Index n_;
  Eigen::MatrixXd measurement_matrix_;
  PseudoInverse pinv_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> pinv_row_major_;  // M_S^+
  Eigen::Matrix<bool, Eigen::Dynamic, 1> used_;
  AwpiGains gains_;
  Eigen::VectorXd saturation_limit_;
  Discretisation discretisation_;

  AwpiStepResult result_;
  Eigen::VectorXd v_;        // integrator state
  Eigen::VectorXd phi_;      // phi(h) per axis for phi_interval_s_
  double phi_interval_s_ = -1.0;
  Eigen::VectorXd xi_prev_;  // xi_hat held over the interval being integrated
  Eigen::VectorXd u_tilde_prev_;
  Eigen::VectorXd u_prev_;
  bool have_previous_ = false;  // a sample was integrated-from (not after hold/reset)
  bool holding_ = false;
  bool used_all_ = true;           // used_.all(), kept for the hot path
  Eigen::VectorXd residual_;       // r = (I - Pi) q_hat of the last full-set step (m)
  Eigen::VectorXd q_corrected_;    // q_hat - r, subset steps (m)
  Eigen::VectorXd track_u_;        // track(): the drive's position to start from (n)
  bool track_pending_ = false;
};

// Advances one axis' integrator exactly over h for held xi (kExactZoh).
// Exposed for tests. ki > 0, kp >= 0, ka >= 0, u_bar > 0 (may be infinite).
double advance_integrator_exact(double v, double xi, double h, double ki, double kp, double ka,
                                double u_bar) noexcept;
// The same with phi(h) = (1 - exp(-k_i k_a h)) / (k_i k_a) given (h when
// k_i k_a = 0), so that a step that stays in one region needs no exp.
double advance_integrator_exact(double v, double xi, double h, double ki, double kp, double ka,
                                double u_bar, double phi_h) noexcept;

// The fewest valid radiators the loop runs on by default (mao-controller's
// --min-radiators, the batch simulator's faulty loop): n + 1 when m > n (one
// radiator to spare, so one bad feed is not the estimate), else n.
inline Eigen::Index default_min_radiators(Eigen::Index m, Eigen::Index n) noexcept { return m > n ? n + 1 : n; }

}  // namespace mao::control
