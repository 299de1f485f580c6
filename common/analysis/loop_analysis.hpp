#pragma once
// Loop analysis of the AWPI control loop (Jikuya et al., SPIE 2026): what a
// profile's measurement matrix can suppress, and whether the per-axis loop is
// stable and well damped in continuous time and as the controller actually
// runs it, sampled every h seconds.
//
// Disturbance split (paper, section 2). With the orthogonal projection
// Pi = M M^+ onto Image(M),
//
//   w = Pi w + (I - Pi) w          suppressible + insuppressible part,
//   cos angle(w, Image M) = |Pi w| / |w|,
//
// and the unsaturated loop settles at xi_hat = 0, i.e. p = u = -M^+ w; an axis
// i with |(M^+ w)_i| > u_bar_i cannot reach that and saturates.
//
// Per-axis loop. In modal coordinates xi = M^+ q the loop decouples into one
// scalar loop per axis (paper, eq. for Pi q_hat(s)). Without saturation:
//
//   plant       P(s) = 1 / (T s + 1)                         T = T_s,i   (s)
//   controller  C(s) = k_p + k_i / s                         k_i (1/s), k_p
//   loop        L(s) = C(s) P(s)
//   sensitivity S(s) = 1 / (1 + L(s)) = s (T s + 1) / (T s^2 + (1 + k_p) s + k_i)
//
// Closed-loop poles: the roots of T s^2 + (1 + k_p) s + k_i (always in the left
// half plane for T, k_i > 0, k_p >= 0). Gain crossover |L(j w_c)| = 1 in closed
// form: with x = w_c^2, T^2 x^2 + (1 - k_p^2) x - k_i^2 = 0, whose one positive
// root is taken. Phase margin PM = 180 deg + arg L(j w_c). The phase of L(j w)
// = atan2(-k_i/w, k_p) - atan(T w) lies in (-180, -90] deg for every w > 0, so
// the phase never crosses -180 deg and the gain margin is infinite.
//
// Discrete loop, sample interval h, as control::AwpiController runs it: on
// sample k it integrates the previous xi over h, then forms u_k from xi_k; the
// drive holds u_k until the next sample (zero-order hold). With a = exp(-h/T):
//
//   plant       p_{k+1} = a p_k + (1 - a) u_k       G(z) = (1 - a) / (z - a)
//   controller  u_k = -k_p xi_k - k_i v_k,  v_{k+1} = v_k + h xi_k
//                                                   C(z) = k_p + k_i h / (z - 1)
//   char. poly  z^2 + b z + c,  b = (1 - a) k_p - (1 + a),
//                               c = a - (1 - a) k_p + (1 - a) k_i h
//   state       [p; v]_{k+1} = [[a - (1-a) k_p, -(1-a) k_i], [h, 1]] [p; v]_k + ...
//
// (both integrators agree when unsaturated). The loop is stable iff the
// spectral radius rho = max |z_j| < 1. The equivalent continuous poles are
// s_j = ln(z_j) / h. Discrete margins are found numerically on the unit circle
// z = exp(j w h), 0 < w <= pi/h: gain crossover where |L| = 1, phase margin
// PM = 180 deg + arg L there (wrapped into (-180, 180]), gain margin 1/|L| where
// L is real and negative (phase crossover), +inf if there is none.
//
// Anti-windup local loop. On a saturated axis u is constant and the integrator
// obeys dv/dt = xi_hat - k_i k_a (v - v_boundary): the deviation of v from its
// settling value is multiplied each step by
//
//   exact-zoh       exp(-h k_i k_a)      in (0, 1]: stable at every h (k_a > 0)
//   forward-euler   1 - h k_i k_a        |.| < 1 only for h < 2 / (k_i k_a)
//
// With the paper's gains (k_i = 1.57, k_p = 0.316, k_a = 1/k_p, T = 0.2 s) at
// the group's control period h = 0.5 s: rho = 0.716 (stable), but
// |1 - h k_i k_a| = 1.48 (forward Euler diverges; limit 2 k_p / k_i = 0.403 s).
//
// Everything here is pure (Eigen and the standard library). Functions validate
// their inputs and throw std::invalid_argument naming the bad value; they
// return plain result structs.

#include <Eigen/Dense>
#include <array>
#include <complex>
#include <cstdint>
#include <string>
#include <vector>

#include "control/awpi_controller.hpp"
#include "control/pseudo_inverse.hpp"
#include "control/telescope_profile.hpp"

namespace mao::analysis {

// ---------------------------------------------------------------- disturbance

struct DisturbanceSplit {
  Eigen::VectorXd disturbance;         // w, m
  Eigen::VectorXd suppressible;        // Pi w, m
  Eigen::VectorXd insuppressible;      // (I - Pi) w, m
  double disturbance_norm = 0.0;       // |w|
  double suppressible_norm = 0.0;      // |Pi w|
  double insuppressible_norm = 0.0;    // |(I - Pi) w|
  double cosine = 0.0;                 // |Pi w| / |w| (NaN for w = 0)
  Eigen::VectorXd steady_state_command;  // u = -M^+ w, n (unsaturated steady state)
  std::vector<bool> saturates;         // per axis: |(M^+ w)_i| > u_bar_i
};

// pinv from control::compute_pseudo_inverse of M (m x n); saturation_limit
// u_bar (n, > 0, may be infinite); w (m, finite).
DisturbanceSplit split_disturbance(const control::PseudoInverse& pinv,
                                   const Eigen::VectorXd& saturation_limit,
                                   const Eigen::VectorXd& w);
// Same with M^+ and u_bar of the profile (M must be of full column rank).
DisturbanceSplit split_disturbance(const control::TelescopeProfile& profile,
                                   const Eigen::VectorXd& w);

// ---------------------------------------------------------------- one axis

// The scalar loop of one axis.
struct AxisParameters {
  std::string name;                // axis name for messages ("Z", "X", or its index)
  double time_constant_s = 0.0;    // T, > 0
  double integral_gain = 0.0;      // k_i, 1/s, > 0
  double proportional_gain = 0.0;  // k_p, >= 0
  double anti_windup_gain = 0.0;   // k_a, >= 0
  double saturation_limit = 0.0;   // u_bar, > 0 (infinite: no limit)
};

// One entry per axis of the profile (k_a defaulted to 1/k_p as the controller
// does). Throws on sizes that do not match M's n columns or invalid values.
std::vector<AxisParameters> axis_parameters(const control::TelescopeProfile& profile);

// L(j w) and S(j w) of the continuous loop at w > 0 (rad/s).
std::complex<double> continuous_loop_gain(const AxisParameters& axis, double omega_rad_s);
std::complex<double> continuous_sensitivity(const AxisParameters& axis, double omega_rad_s);

// L(z) and S(z) = 1 / (1 + L(z)) of the discrete loop at z = exp(j w h),
// 0 < w <= pi / h.
std::complex<double> discrete_loop_gain(const AxisParameters& axis, double h,
                                        double omega_rad_s);
std::complex<double> discrete_sensitivity(const AxisParameters& axis, double h,
                                          double omega_rad_s);

struct ContinuousLoop {
  std::array<std::complex<double>, 2> poles;  // rad/s; real ones slowest first,
                                              // complex ones positive imaginary first
  bool stable = false;              // both poles with negative real part
  double crossover_rad_s = 0.0;     // w_c, |L(j w_c)| = 1
  double crossover_hz = 0.0;        // w_c / 2 pi
  double phase_margin_deg = 0.0;    // 180 + arg L(j w_c)
  double gain_margin = 0.0;         // +inf: the phase never reaches -180 deg
  double gain_margin_db = 0.0;      // +inf
};

ContinuousLoop analyze_continuous(const AxisParameters& axis);

struct DiscreteLoop {
  double sample_interval_s = 0.0;       // h
  double plant_pole = 0.0;              // a = exp(-h / T)
  double poly_b = 0.0;                  // b of z^2 + b z + c
  double poly_c = 0.0;                  // c (= det of the state matrix = z_1 z_2)
  std::array<std::complex<double>, 2> z_poles;  // larger modulus first
  std::array<std::complex<double>, 2> s_poles;  // ln(z_j) / h, rad/s
  double spectral_radius = 0.0;         // rho = max |z_j|
  bool stable = false;                  // rho < 1
  double stability_limit_s = 0.0;       // sup h0: stable for every 0 < h < h0
  int gain_crossover_count = 0;         // number of |L| = 1 crossings on (0, pi/h]
  double crossover_rad_s = 0.0;         // crossover that sets the phase margin (NaN: none)
  double crossover_hz = 0.0;
  double phase_margin_deg = 0.0;        // smallest over the crossovers (NaN: none)
  double phase_crossover_rad_s = 0.0;   // where L is real < 0 and sets the gain margin (NaN: none)
  double gain_margin = 0.0;             // smallest 1/|L| over the phase crossovers (+inf: none)
  double gain_margin_db = 0.0;          // 20 log10(gain_margin)
};

// h finite and > 0.
DiscreteLoop analyze_discrete(const AxisParameters& axis, double h);

// The largest h0 such that the unsaturated discrete loop is stable for every
// 0 < h < h0 (found by scanning and bisection; at most (1 + k_p) / k_i, where
// c reaches 1).
double discrete_stability_limit_s(const AxisParameters& axis);

struct AntiWindupLoop {
  double exact_zoh_factor = 0.0;       // exp(-h k_i k_a)
  double forward_euler_factor = 0.0;   // |1 - h k_i k_a|
  double forward_euler_limit_s = 0.0;  // 2 / (k_i k_a) (+inf for k_a = 0)
  bool exact_zoh_stable = false;       // factor < 1
  bool forward_euler_stable = false;   // factor < 1
};

// h finite and > 0.
AntiWindupLoop analyze_anti_windup(const AxisParameters& axis, double h);

// ---------------------------------------------------------------- whole loop

enum class WarningKind : std::uint8_t {
  kDiscreteLoopUnstable,             // rho >= 1 at h (unsaturated loop)
  kAntiWindupUnstable,               // the profile's own anti-windup loop factor >= 1 at h
  kNoAntiWindup,                     // k_a = 0: the integrator winds up in saturation
  kForwardEulerAntiWindupUnstable,   // informational: the profile uses exact-zoh, but a
                                     // forward-Euler integrator (the group's current
                                     // tool) would diverge in saturation at this h
};

const char* to_string(WarningKind kind) noexcept;

struct LoopWarning {
  WarningKind kind = WarningKind::kDiscreteLoopUnstable;
  Eigen::Index axis = 0;   // column of M
  std::string message;     // names the axis, the value and the limit
};

struct AxisAnalysis {
  AxisParameters parameters;
  ContinuousLoop continuous;
  DiscreteLoop discrete;
  AntiWindupLoop anti_windup;
};

struct LoopAnalysis {
  double sample_interval_s = 0.0;          // h analysed
  control::Discretisation discretisation = control::Discretisation::kExactZoh;  // the profile's
  control::PseudoInverse pseudo_inverse;   // M^+, Pi, singular values, condition number
  std::vector<AxisAnalysis> axes;          // n
  std::vector<LoopWarning> warnings;       // as loop_warnings()
};

// Everything above for every axis of the profile at sample interval h.
LoopAnalysis analyze_loop(const control::TelescopeProfile& profile, double h);

// The warnings for a profile at h: unstable discrete loops, unstable (or
// absent) anti-windup loops for the profile's discretisation, and the
// informational forward-Euler warning. Empty when all is well.
std::vector<LoopWarning> loop_warnings(const control::TelescopeProfile& profile, double h);

// ---------------------------------------------------------------- |S| over frequency

struct SensitivityCurve {
  double sample_interval_s = 0.0;      // h
  double nyquist_hz = 0.0;             // 1 / (2 h)
  Eigen::VectorXd frequency_hz;        // f, N points
  Eigen::VectorXd omega_rad_s;         // w = 2 pi f
  Eigen::MatrixXd continuous;          // |S(j w)|, N x n
  Eigen::MatrixXd discrete;            // |S(exp(j w h))|, N x n; NaN above the Nyquist frequency
};

// N >= 2 log-spaced frequencies from f_min to f_max (0 < f_min < f_max, finite).
Eigen::VectorXd log_frequency_grid(double f_min_hz, double f_max_hz, Eigen::Index points);

// |S| of every axis of the profile on the given frequencies (> 0, finite).
SensitivityCurve sensitivity_curve(const control::TelescopeProfile& profile, double h,
                                   const Eigen::VectorXd& frequency_hz);

}  // namespace mao::analysis
