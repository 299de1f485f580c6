#include "analysis/loop_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace mao::analysis {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Frequency grid used to bracket the discrete crossovers: fine enough that two
// crossings never share a cell for loops of this order.
constexpr int kMarginGridPoints = 4000;
constexpr int kBisectionSteps = 100;
// Grid used to locate the first unstable sample interval.
constexpr int kStabilityGridPoints = 2000;

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument(what); }

std::string number(double value, int precision = 3) {
  std::ostringstream s;
  s << std::setprecision(precision) << value;
  return s.str();
}

void check_interval(double h) {
  if (!std::isfinite(h) || !(h > 0.0)) {
    fail("sample interval h = " + number(h, 6) + " s: must be finite and > 0");
  }
}

void check_axis(const AxisParameters& axis) {
  const std::string who = "axis " + axis.name + ": ";
  if (!std::isfinite(axis.time_constant_s) || !(axis.time_constant_s > 0.0)) {
    fail(who + "time constant T = " + number(axis.time_constant_s, 6) +
         " s: must be finite and > 0");
  }
  if (!std::isfinite(axis.integral_gain) || !(axis.integral_gain > 0.0)) {
    fail(who + "integral gain k_i = " + number(axis.integral_gain, 6) +
         ": must be finite and > 0");
  }
  if (!std::isfinite(axis.proportional_gain) || axis.proportional_gain < 0.0) {
    fail(who + "proportional gain k_p = " + number(axis.proportional_gain, 6) +
         ": must be finite and >= 0");
  }
  if (!std::isfinite(axis.anti_windup_gain) || axis.anti_windup_gain < 0.0) {
    fail(who + "anti-windup gain k_a = " + number(axis.anti_windup_gain, 6) +
         ": must be finite and >= 0");
  }
  if (std::isnan(axis.saturation_limit) || !(axis.saturation_limit > 0.0)) {
    fail(who + "saturation limit u_bar = " + number(axis.saturation_limit, 6) + ": must be > 0");
  }
}

void check_omega(double omega_rad_s) {
  if (!std::isfinite(omega_rad_s) || !(omega_rad_s > 0.0)) {
    fail("angular frequency w = " + number(omega_rad_s, 6) + " rad/s: must be finite and > 0");
  }
}

void check_discrete_point(const AxisParameters& axis, double h, double omega_rad_s) {
  check_axis(axis);
  check_interval(h);
  check_omega(omega_rad_s);
  if (omega_rad_s > kPi / h * (1.0 + 1e-12)) {
    fail("angular frequency w = " + number(omega_rad_s, 6) +
         " rad/s is above the Nyquist frequency pi/h = " + number(kPi / h, 6) +
         " rad/s of h = " + number(h, 6) + " s");
  }
}

// Roots of A x^2 + B x + C (A != 0, real coefficients). Real roots: larger
// first; complex: positive imaginary part first. The real case avoids the
// cancellation of the textbook formula.
std::array<std::complex<double>, 2> quadratic_roots(double a2, double b1, double c0) {
  const double disc = b1 * b1 - 4.0 * a2 * c0;
  if (disc < 0.0) {
    const double re = -b1 / (2.0 * a2);
    const double im = std::sqrt(-disc) / (2.0 * std::abs(a2));
    return {std::complex<double>(re, im), std::complex<double>(re, -im)};
  }
  const double q = -0.5 * (b1 + std::copysign(std::sqrt(disc), b1));
  double r1 = q / a2;
  double r2 = q != 0.0 ? c0 / q : 0.0;
  if (r1 < r2) std::swap(r1, r2);
  return {std::complex<double>(r1, 0.0), std::complex<double>(r2, 0.0)};
}

double wrap_degrees(double deg) {
  double x = std::fmod(deg + 180.0, 360.0);
  if (x <= 0.0) x += 360.0;
  return x - 180.0;
}

double radians_to_degrees(double rad) { return rad * 180.0 / kPi; }

// 1 - a = 1 - exp(-h/T) without cancellation for small h.
double one_minus_plant_pole(const AxisParameters& axis, double h) {
  return -std::expm1(-h / axis.time_constant_s);
}

// z - 1 on the unit circle, accurate for small w h.
std::complex<double> z_minus_one(double theta) {
  const double half = std::sin(0.5 * theta);
  return {-2.0 * half * half, std::sin(theta)};
}

// Discrete closed-loop polynomial coefficients b, c of z^2 + b z + c.
std::pair<double, double> discrete_polynomial(const AxisParameters& axis, double h) {
  const double one_minus_a = one_minus_plant_pole(axis, h);
  const double a = 1.0 - one_minus_a;
  const double b = one_minus_a * axis.proportional_gain - (1.0 + a);
  const double c = a - one_minus_a * axis.proportional_gain +
                   one_minus_a * axis.integral_gain * h;
  return {b, c};
}

double spectral_radius_at(const AxisParameters& axis, double h) {
  const auto [b, c] = discrete_polynomial(axis, h);
  const auto z = quadratic_roots(1.0, b, c);
  return std::max(std::abs(z[0]), std::abs(z[1]));
}

// Bisection of f over [lo, hi] in log w, where f changes sign.
template <typename F>
double bisect_log(F f, double lo, double hi) {
  double x_lo = std::log(lo);
  double x_hi = std::log(hi);
  const bool lo_negative = f(lo) < 0.0;
  for (int i = 0; i < kBisectionSteps; ++i) {
    const double mid = 0.5 * (x_lo + x_hi);
    if ((f(std::exp(mid)) < 0.0) == lo_negative) {
      x_lo = mid;
    } else {
      x_hi = mid;
    }
  }
  return std::exp(0.5 * (x_lo + x_hi));
}

struct DiscreteMargins {
  int gain_crossover_count = 0;
  double crossover_rad_s = kNaN;
  double phase_margin_deg = kNaN;
  double phase_crossover_rad_s = kNaN;
  double gain_margin = kInf;
};

DiscreteMargins discrete_margins(const AxisParameters& axis, double h) {
  DiscreteMargins out;
  const double w_nyquist = kPi / h;
  // Low enough that |L| ~ k_i / w >> 1 there (the integrator dominates).
  const double w_lo = std::min(1e-6 * w_nyquist, 1e-3 * axis.integral_gain / (1.0 + axis.proportional_gain));
  auto loop = [&](double w) { return discrete_loop_gain(axis, h, std::min(w, w_nyquist)); };
  auto log_gain = [&](double w) { return std::log(std::abs(loop(w))); };
  auto imag_part = [&](double w) { return loop(w).imag(); };

  std::vector<double> grid(kMarginGridPoints);
  const double step = std::log(w_nyquist / w_lo) / (kMarginGridPoints - 1);
  for (int i = 0; i < kMarginGridPoints; ++i) grid[i] = w_lo * std::exp(step * i);
  grid.back() = w_nyquist;

  auto consider_gain_crossover = [&](double w) {
    ++out.gain_crossover_count;
    const double pm = wrap_degrees(radians_to_degrees(std::arg(loop(w))) + 180.0);
    if (std::isnan(out.phase_margin_deg) || pm < out.phase_margin_deg) {
      out.phase_margin_deg = pm;
      out.crossover_rad_s = w;
    }
  };
  auto consider_phase_crossover = [&](double w) {
    const std::complex<double> l = loop(w);
    if (!(l.real() < 0.0)) return;  // L crosses the positive real axis: phase 0, not -180
    const double gm = 1.0 / std::abs(l);
    if (gm < out.gain_margin) {
      out.gain_margin = gm;
      out.phase_crossover_rad_s = w;
    }
  };

  double g_prev = log_gain(grid[0]);
  double i_prev = imag_part(grid[0]);
  for (int k = 1; k < kMarginGridPoints; ++k) {
    const double w0 = grid[k - 1];
    const double w1 = grid[k];
    const double g_next = log_gain(w1);
    if (g_prev == 0.0) {
      consider_gain_crossover(w0);
    } else if ((g_prev < 0.0) != (g_next < 0.0) && g_next != 0.0) {
      consider_gain_crossover(bisect_log(log_gain, w0, w1));
    }
    g_prev = g_next;
    // At z = -1 L is real; its sign there is handled below, so the last cell
    // (where Im L -> 0 by rounding) is not bracketed.
    if (k < kMarginGridPoints - 1) {
      const double i_next = imag_part(w1);
      if ((i_prev < 0.0) != (i_next < 0.0)) {
        consider_phase_crossover(bisect_log(imag_part, w0, w1));
      }
      i_prev = i_next;
    }
  }
  if (g_prev == 0.0) consider_gain_crossover(w_nyquist);
  consider_phase_crossover(w_nyquist);
  return out;
}

std::string axis_label(const control::TelescopeProfile& profile, Eigen::Index i) {
  if (static_cast<Eigen::Index>(profile.axis_names.size()) == profile.axis_count() &&
      !profile.axis_names[static_cast<std::size_t>(i)].empty()) {
    return profile.axis_names[static_cast<std::size_t>(i)];
  }
  return std::to_string(i);
}

std::vector<LoopWarning> warnings_for(const std::vector<AxisAnalysis>& axes, double h,
                                      control::Discretisation discretisation) {
  std::vector<LoopWarning> out;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    const AxisAnalysis& ax = axes[i];
    const AxisParameters& p = ax.parameters;
    const auto index = static_cast<Eigen::Index>(i);
    const std::string who = "axis " + p.name + ": ";
    const std::string at_h = " at h = " + number(h, 4) + " s";

    if (!ax.discrete.stable) {
      std::ostringstream s;
      s << who << "discrete closed loop (unsaturated) has spectral radius rho = "
        << number(ax.discrete.spectral_radius, 4) << " >= 1" << at_h
        << ": unstable even without saturation (k_i = " << number(p.integral_gain, 4)
        << " 1/s, k_p = " << number(p.proportional_gain, 4)
        << ", T = " << number(p.time_constant_s, 4) << " s); stable only for h < "
        << number(ax.discrete.stability_limit_s) << " s";
      out.push_back({WarningKind::kDiscreteLoopUnstable, index, s.str()});
    }

    const AntiWindupLoop& aw = ax.anti_windup;
    if (!(p.anti_windup_gain > 0.0)) {
      out.push_back({WarningKind::kNoAntiWindup, index,
                     who + "anti-windup gain k_a = 0: there is no anti-windup local loop; the "
                           "integrator winds up while the axis saturates"});
      continue;
    }
    const std::string fe_limit =
        "stable only for h < 2 / (k_i k_a) = " + number(aw.forward_euler_limit_s) + " s";
    const std::string fe_factor = "|1 - h k_i k_a| = " + number(aw.forward_euler_factor) +
                                  (aw.forward_euler_factor > 1.0 ? " > 1" : " >= 1");
    if (discretisation == control::Discretisation::kForwardEuler) {
      if (!aw.forward_euler_stable) {
        out.push_back({WarningKind::kAntiWindupUnstable, index,
                       who + "forward-Euler anti-windup loop factor " + fe_factor + at_h +
                           ": the integrator diverges in saturation; " + fe_limit +
                           "; use discretisation exact-zoh"});
      }
    } else {
      if (!aw.exact_zoh_stable) {  // only reachable through rounding for tiny h k_i k_a
        out.push_back({WarningKind::kAntiWindupUnstable, index,
                       who + "exact-zoh anti-windup loop factor exp(-h k_i k_a) = " +
                           number(aw.exact_zoh_factor) + " >= 1" + at_h +
                           ": the integrator is not pulled back in saturation"});
      }
      if (!aw.forward_euler_stable) {
        out.push_back({WarningKind::kForwardEulerAntiWindupUnstable, index,
                       who + "(information) a forward-Euler anti-windup integrator, as in the "
                             "group's current tool, would have loop factor " +
                           fe_factor + at_h + " and diverge in saturation (" + fe_limit +
                           "); this profile uses exact-zoh: exp(-h k_i k_a) = " +
                           number(aw.exact_zoh_factor) + ", stable"});
      }
    }
  }
  return out;
}

}  // namespace

// ---------------------------------------------------------------- disturbance

DisturbanceSplit split_disturbance(const control::PseudoInverse& pinv,
                                   const Eigen::VectorXd& saturation_limit,
                                   const Eigen::VectorXd& w) {
  const Eigen::Index m = pinv.projection.rows();
  const Eigen::Index n = pinv.pinv.rows();
  if (pinv.projection.cols() != m || pinv.pinv.cols() != m || n < 1) {
    fail("pseudo-inverse is inconsistent: M^+ is " + std::to_string(pinv.pinv.rows()) + "x" +
         std::to_string(pinv.pinv.cols()) + ", Pi is " + std::to_string(pinv.projection.rows()) +
         "x" + std::to_string(pinv.projection.cols()));
  }
  if (w.size() != m) {
    fail("disturbance w has " + std::to_string(w.size()) +
         " entries, expected one per radiator (" + std::to_string(m) + ")");
  }
  for (Eigen::Index i = 0; i < m; ++i) {
    if (!std::isfinite(w(i))) {
      fail("disturbance w[" + std::to_string(i) + "] = " + number(w(i)) + ": must be finite");
    }
  }
  if (saturation_limit.size() != n) {
    fail("saturation limit u_bar has " + std::to_string(saturation_limit.size()) +
         " entries, expected one per axis (" + std::to_string(n) + ")");
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    if (std::isnan(saturation_limit(i)) || !(saturation_limit(i) > 0.0)) {
      fail("saturation limit u_bar[" + std::to_string(i) + "] = " +
           number(saturation_limit(i), 6) + ": must be > 0");
    }
  }

  DisturbanceSplit out;
  out.disturbance = w;
  out.suppressible = pinv.projection * w;
  // w - Pi w rather than (I - Pi) w: the same in exact arithmetic, one product fewer.
  out.insuppressible = w - out.suppressible;
  out.disturbance_norm = w.norm();
  out.suppressible_norm = out.suppressible.norm();
  out.insuppressible_norm = out.insuppressible.norm();
  out.cosine = out.disturbance_norm > 0.0 ? out.suppressible_norm / out.disturbance_norm : kNaN;
  out.steady_state_command = -(pinv.pinv * w);
  out.saturates.resize(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    out.saturates[static_cast<std::size_t>(i)] =
        std::abs(out.steady_state_command(i)) > saturation_limit(i);
  }
  return out;
}

DisturbanceSplit split_disturbance(const control::TelescopeProfile& profile,
                                   const Eigen::VectorXd& w) {
  const control::PseudoInverse pinv = control::require_full_column_rank(
      profile.measurement_matrix, "measurement matrix M of profile '" + profile.name + "'");
  return split_disturbance(pinv, profile.saturation_limit, w);
}

// ---------------------------------------------------------------- one axis

std::vector<AxisParameters> axis_parameters(const control::TelescopeProfile& profile) {
  const Eigen::Index n = profile.axis_count();
  if (n < 1) fail("profile '" + profile.name + "': the measurement matrix M has no columns (axes)");
  if (profile.time_constant_s.size() != n) {
    fail("profile '" + profile.name + "': time constant T_s has " +
         std::to_string(profile.time_constant_s.size()) + " entries, expected one per axis (" +
         std::to_string(n) + ")");
  }
  if (profile.saturation_limit.size() != n) {
    fail("profile '" + profile.name + "': saturation limit u_bar has " +
         std::to_string(profile.saturation_limit.size()) + " entries, expected one per axis (" +
         std::to_string(n) + ")");
  }
  const control::AwpiGains gains = control::AwpiController::validated_gains(profile.gains, n);
  std::vector<AxisParameters> out;
  out.reserve(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    AxisParameters axis;
    axis.name = axis_label(profile, i);
    axis.time_constant_s = profile.time_constant_s(i);
    axis.integral_gain = gains.integral(i);
    axis.proportional_gain = gains.proportional(i);
    axis.anti_windup_gain = gains.anti_windup(i);
    axis.saturation_limit = profile.saturation_limit(i);
    check_axis(axis);
    out.push_back(std::move(axis));
  }
  return out;
}

std::complex<double> continuous_loop_gain(const AxisParameters& axis, double omega_rad_s) {
  check_axis(axis);
  check_omega(omega_rad_s);
  const std::complex<double> s(0.0, omega_rad_s);
  return (axis.proportional_gain + axis.integral_gain / s) / (axis.time_constant_s * s + 1.0);
}

std::complex<double> continuous_sensitivity(const AxisParameters& axis, double omega_rad_s) {
  check_axis(axis);
  check_omega(omega_rad_s);
  // The rational form keeps the zero at s = 0 exact instead of 1/(1 + huge).
  const std::complex<double> s(0.0, omega_rad_s);
  const double t = axis.time_constant_s;
  return s * (t * s + 1.0) /
         (t * s * s + (1.0 + axis.proportional_gain) * s + axis.integral_gain);
}

std::complex<double> discrete_loop_gain(const AxisParameters& axis, double h,
                                        double omega_rad_s) {
  check_discrete_point(axis, h, omega_rad_s);
  const double one_minus_a = one_minus_plant_pole(axis, h);
  const std::complex<double> zm1 = z_minus_one(omega_rad_s * h);
  const std::complex<double> controller = axis.proportional_gain + axis.integral_gain * h / zm1;
  const std::complex<double> plant = one_minus_a / (zm1 + one_minus_a);  // z - a = (z - 1) + (1 - a)
  return controller * plant;
}

std::complex<double> discrete_sensitivity(const AxisParameters& axis, double h,
                                          double omega_rad_s) {
  check_discrete_point(axis, h, omega_rad_s);
  // The rational form keeps the zero at z = 1 exact instead of 1/(1 + huge).
  const double one_minus_a = one_minus_plant_pole(axis, h);
  const std::complex<double> zm1 = z_minus_one(omega_rad_s * h);
  const std::complex<double> zma = zm1 + one_minus_a;
  const std::complex<double> open = zma * zm1;
  return open / (open + one_minus_a * (axis.proportional_gain * zm1 + axis.integral_gain * h));
}

ContinuousLoop analyze_continuous(const AxisParameters& axis) {
  check_axis(axis);
  const double t = axis.time_constant_s;
  const double ki = axis.integral_gain;
  const double kp = axis.proportional_gain;
  ContinuousLoop out;
  out.poles = quadratic_roots(t, 1.0 + kp, ki);
  out.stable = out.poles[0].real() < 0.0 && out.poles[1].real() < 0.0;
  // T^2 x^2 + q x - k_i^2 = 0, q = 1 - k_p^2: one positive root; pick the form
  // without cancellation for the sign of q.
  const double q = 1.0 - kp * kp;
  const double root = std::sqrt(q * q + 4.0 * t * t * ki * ki);
  const double x = q >= 0.0 ? 2.0 * ki * ki / (q + root) : (root - q) / (2.0 * t * t);
  out.crossover_rad_s = std::sqrt(x);
  out.crossover_hz = out.crossover_rad_s / (2.0 * kPi);
  out.phase_margin_deg = wrap_degrees(
      radians_to_degrees(std::arg(continuous_loop_gain(axis, out.crossover_rad_s))) + 180.0);
  out.gain_margin = kInf;
  out.gain_margin_db = kInf;
  return out;
}

DiscreteLoop analyze_discrete(const AxisParameters& axis, double h) {
  check_axis(axis);
  check_interval(h);
  DiscreteLoop out;
  out.sample_interval_s = h;
  out.plant_pole = std::exp(-h / axis.time_constant_s);
  const auto [b, c] = discrete_polynomial(axis, h);
  out.poly_b = b;
  out.poly_c = c;
  out.z_poles = quadratic_roots(1.0, b, c);
  if (std::abs(out.z_poles[0]) < std::abs(out.z_poles[1])) std::swap(out.z_poles[0], out.z_poles[1]);
  for (std::size_t j = 0; j < 2; ++j) out.s_poles[j] = std::log(out.z_poles[j]) / h;
  out.spectral_radius = std::abs(out.z_poles[0]);
  out.stable = out.spectral_radius < 1.0;
  out.stability_limit_s = discrete_stability_limit_s(axis);
  const DiscreteMargins margins = discrete_margins(axis, h);
  out.gain_crossover_count = margins.gain_crossover_count;
  out.crossover_rad_s = margins.crossover_rad_s;
  out.crossover_hz = margins.crossover_rad_s / (2.0 * kPi);
  out.phase_margin_deg = margins.phase_margin_deg;
  out.phase_crossover_rad_s = margins.phase_crossover_rad_s;
  out.gain_margin = margins.gain_margin;
  out.gain_margin_db = 20.0 * std::log10(margins.gain_margin);
  return out;
}

double discrete_stability_limit_s(const AxisParameters& axis) {
  check_axis(axis);
  // c < 1 is necessary and c = 1 at h = (1 + k_p) / k_i whatever a is.
  const double h_max = (1.0 + axis.proportional_gain) / axis.integral_gain;
  const double h_min = 1e-6 * h_max;
  const double step = std::log(h_max / h_min) / (kStabilityGridPoints - 1);
  double stable_h = 0.0;
  for (int i = 0; i < kStabilityGridPoints; ++i) {
    const double h = i == kStabilityGridPoints - 1 ? h_max : h_min * std::exp(step * i);
    if (spectral_radius_at(axis, h) < 1.0) {
      stable_h = h;
      continue;
    }
    double lo = stable_h;
    double hi = h;
    for (int k = 0; k < kBisectionSteps; ++k) {
      const double mid = 0.5 * (lo + hi);
      if (spectral_radius_at(axis, mid) < 1.0) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    return 0.5 * (lo + hi);
  }
  return h_max;
}

AntiWindupLoop analyze_anti_windup(const AxisParameters& axis, double h) {
  check_axis(axis);
  check_interval(h);
  const double g = h * axis.integral_gain * axis.anti_windup_gain;
  AntiWindupLoop out;
  out.exact_zoh_factor = std::exp(-g);
  out.forward_euler_factor = std::abs(1.0 - g);
  out.forward_euler_limit_s = axis.anti_windup_gain > 0.0
                                  ? 2.0 / (axis.integral_gain * axis.anti_windup_gain)
                                  : kInf;
  out.exact_zoh_stable = out.exact_zoh_factor < 1.0;
  out.forward_euler_stable = out.forward_euler_factor < 1.0;
  return out;
}

// ---------------------------------------------------------------- whole loop

const char* to_string(WarningKind kind) noexcept {
  switch (kind) {
    case WarningKind::kDiscreteLoopUnstable: return "discrete-loop-unstable";
    case WarningKind::kAntiWindupUnstable: return "anti-windup-unstable";
    case WarningKind::kNoAntiWindup: return "no-anti-windup";
    case WarningKind::kForwardEulerAntiWindupUnstable: return "forward-euler-anti-windup-unstable";
  }
  return "unknown";
}

LoopAnalysis analyze_loop(const control::TelescopeProfile& profile, double h) {
  check_interval(h);
  LoopAnalysis out;
  out.sample_interval_s = h;
  out.discretisation = profile.discretisation;
  out.pseudo_inverse = control::require_full_column_rank(
      profile.measurement_matrix, "measurement matrix M of profile '" + profile.name + "'");
  for (const AxisParameters& axis : axis_parameters(profile)) {
    AxisAnalysis a;
    a.parameters = axis;
    a.continuous = analyze_continuous(axis);
    a.discrete = analyze_discrete(axis, h);
    a.anti_windup = analyze_anti_windup(axis, h);
    out.axes.push_back(std::move(a));
  }
  out.warnings = warnings_for(out.axes, h, profile.discretisation);
  return out;
}

std::vector<LoopWarning> loop_warnings(const control::TelescopeProfile& profile, double h) {
  return analyze_loop(profile, h).warnings;
}

// ---------------------------------------------------------------- |S| over frequency

Eigen::VectorXd log_frequency_grid(double f_min_hz, double f_max_hz, Eigen::Index points) {
  if (!std::isfinite(f_min_hz) || !(f_min_hz > 0.0)) {
    fail("lowest frequency f_min = " + number(f_min_hz, 6) + " Hz: must be finite and > 0");
  }
  if (!std::isfinite(f_max_hz) || !(f_max_hz > f_min_hz)) {
    fail("highest frequency f_max = " + number(f_max_hz, 6) +
         " Hz: must be finite and > f_min = " + number(f_min_hz, 6) + " Hz");
  }
  if (points < 2) fail("frequency grid of " + std::to_string(points) + " points: needs at least 2");
  Eigen::VectorXd f(points);
  const double ratio = std::log(f_max_hz / f_min_hz);
  for (Eigen::Index i = 0; i < points; ++i) {
    f(i) = f_min_hz * std::exp(ratio * static_cast<double>(i) / static_cast<double>(points - 1));
  }
  f(points - 1) = f_max_hz;  // exactly, not exp(log(.)) rounded
  return f;
}

SensitivityCurve sensitivity_curve(const control::TelescopeProfile& profile, double h,
                                   const Eigen::VectorXd& frequency_hz) {
  check_interval(h);
  const std::vector<AxisParameters> axes = axis_parameters(profile);
  for (Eigen::Index k = 0; k < frequency_hz.size(); ++k) {
    if (!std::isfinite(frequency_hz(k)) || !(frequency_hz(k) > 0.0)) {
      fail("frequency f[" + std::to_string(k) + "] = " + number(frequency_hz(k), 6) +
           " Hz: must be finite and > 0");
    }
  }
  const Eigen::Index points = frequency_hz.size();
  const auto n = static_cast<Eigen::Index>(axes.size());
  SensitivityCurve out;
  out.sample_interval_s = h;
  out.nyquist_hz = 0.5 / h;
  out.frequency_hz = frequency_hz;
  out.omega_rad_s = 2.0 * kPi * frequency_hz;
  out.continuous.resize(points, n);
  out.discrete.resize(points, n);
  const double w_nyquist = kPi / h;
  for (Eigen::Index j = 0; j < n; ++j) {
    const AxisParameters& axis = axes[static_cast<std::size_t>(j)];
    for (Eigen::Index k = 0; k < points; ++k) {
      const double w = out.omega_rad_s(k);
      out.continuous(k, j) = std::abs(continuous_sensitivity(axis, w));
      // Above the Nyquist frequency a sampled loop only shows aliases.
      out.discrete(k, j) = w <= w_nyquist * (1.0 + 1e-12)
                               ? std::abs(discrete_sensitivity(axis, h, std::min(w, w_nyquist)))
                               : kNaN;
    }
  }
  return out;
}

}  // namespace mao::analysis
