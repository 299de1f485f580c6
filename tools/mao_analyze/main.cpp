// mao-analyze: loop analysis of a telescope profile.
//
//   mao-analyze [--profile P] [--dt S] [--disturbance w1,...,wm]... [--out DIR]
//               [--fmin HZ] [--fmax HZ] [--points N] [--no-plot]
//
// Prints M, M^+, Pi = M M^+, the per-axis continuous and discrete loops
// (poles, crossover, margins), the anti-windup local loop factors and the
// split of each disturbance; writes DIR/sensitivity.csv, DIR/sensitivity.gp
// and DIR/sensitivity.png. Warnings go to stderr ("warning: ...") and into
// the report; they do not change the exit code.
//
// Exit codes: 0 success (also with warnings), 2 bad arguments or
// configuration, 3 output failed (folder, file or gnuplot).

#include <CLI/CLI.hpp>
#include <Eigen/Dense>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "analysis/loop_analysis.hpp"
#include "cli/number_option.hpp"
#include "config/loader.hpp"
#include "control/telescope_profile.hpp"
#include "report/gnuplot.hpp"

namespace {

namespace analysis = mao::analysis;
namespace control = mao::control;

constexpr int kExitBadInput = 2;
constexpr int kExitOutputFailed = 3;
constexpr double kDefaultFminHz = 1e-3;
constexpr double kDefaultFmaxHz = 100.0;
constexpr int kDefaultPoints = 400;

// Thrown for a bad command-line value; the message names the argument.
struct ArgumentError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Options {
  std::string profile = "nobeyama45m-paper";
  std::optional<double> dt_s;
  std::vector<std::string> disturbances;
  std::string out_dir;
  std::optional<double> fmin_hz;
  std::optional<double> fmax_hz;
  int points = kDefaultPoints;
  bool no_plot = false;
};

// ------------------------------------------------------------ formatting

// snap: print rounding noise (|x| < 5e-13, e.g. -1.2e-17 for a zero entry) as 0.
std::string num(double x, int precision = 6, bool snap = true) {
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  if (std::isnan(x)) return "nan";
  if (snap && std::abs(x) < 5e-13) x = 0.0;
  std::ostringstream s;
  s << std::setprecision(precision) << x;
  return s.str();
}

std::string fixed(double x, int decimals) {
  if (!std::isfinite(x)) return num(x);
  if (std::abs(x) < 0.5 * std::pow(10.0, -decimals)) x = 0.0;  // no "-0.000000"
  std::ostringstream s;
  s << std::fixed << std::setprecision(decimals) << x;
  return s.str();
}

std::string vec(const Eigen::VectorXd& v, int precision = 6) {
  std::string out = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) out += (i ? ", " : "") + num(v(i), precision);
  return out + "]";
}

// A conjugate pair as "re +- im j", real roots as "r1, r2".
std::string roots(const std::array<std::complex<double>, 2>& r, const std::string& unit) {
  const bool pair = r[0].imag() != 0.0 && std::abs(r[0] - std::conj(r[1])) <= 1e-12 * std::abs(r[0]);
  if (pair) {
    return num(r[0].real()) + " +- " + num(std::abs(r[0].imag())) + "j" + unit;
  }
  auto one = [](const std::complex<double>& z) {
    return z.imag() == 0.0 ? num(z.real()) : num(z.real()) + (z.imag() < 0 ? " - " : " + ") +
                                                 num(std::abs(z.imag())) + "j";
  };
  return one(r[0]) + ", " + one(r[1]) + unit;
}

std::string shortest(double x) {
  if (std::isnan(x)) return "nan";
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, x);
  return std::string(buffer, result.ptr);
}

std::string axis_name(const control::TelescopeProfile& p, Eigen::Index i) {
  return static_cast<Eigen::Index>(p.axis_names.size()) == p.axis_count()
             ? p.axis_names[static_cast<std::size_t>(i)]
             : std::to_string(i);
}

std::string radiator_name(const control::TelescopeProfile& p, Eigen::Index i) {
  return static_cast<Eigen::Index>(p.radiator_names.size()) == p.radiator_count()
             ? p.radiator_names[static_cast<std::size_t>(i)]
             : std::to_string(i);
}

// Matrix with row and column labels, fixed decimals.
void print_matrix(std::ostream& out, const Eigen::MatrixXd& a, const std::vector<std::string>& rows,
                  const std::vector<std::string>& cols, int decimals) {
  std::size_t label = 0;
  for (const auto& r : rows) label = std::max(label, r.size());
  const int width = decimals + 6;
  out << "    " << std::string(label, ' ');
  for (const auto& c : cols) out << std::setw(width) << c;
  out << "\n";
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    out << "    " << std::left << std::setw(static_cast<int>(label)) << rows[static_cast<std::size_t>(i)]
        << std::right;
    for (Eigen::Index j = 0; j < a.cols(); ++j) out << std::setw(width) << fixed(a(i, j), decimals);
    out << "\n";
  }
}

// ------------------------------------------------------------ arguments

double parse_number(const std::string& text, const std::string& argument) {
  const std::size_t begin = text.find_first_not_of(" \t");
  const std::size_t end = text.find_last_not_of(" \t");
  const std::string t = begin == std::string::npos ? "" : text.substr(begin, end - begin + 1);
  double value = 0.0;
  const char* first = t.data();
  const char* last = t.data() + t.size();
  if (!t.empty() && *first == '+') ++first;  // from_chars does not take a leading '+'
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (t.empty() || ec != std::errc() || ptr != last || !std::isfinite(value)) {
    throw ArgumentError(argument + ": '" + t + "' is not a finite number");
  }
  return value;
}

Eigen::VectorXd parse_disturbance(const std::string& text, std::size_t index,
                                  const control::TelescopeProfile& profile) {
  const std::string argument = "--disturbance '" + text + "' (disturbance " +
                               std::to_string(index + 1) + ")";
  std::vector<double> values;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos
                                                                          : comma - start);
    values.push_back(parse_number(item, argument + ", entry " + std::to_string(values.size() + 1)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  const auto m = profile.radiator_count();
  if (static_cast<Eigen::Index>(values.size()) != m) {
    std::string names;
    for (Eigen::Index i = 0; i < m; ++i) {
      if (i > 0) names += ',';
      names += radiator_name(profile, i);
    }
    throw ArgumentError(argument + ": " + std::to_string(values.size()) +
                        " entries, but profile " + profile.name + " has " + std::to_string(m) +
                        " radiators (" + names + "): give one value per radiator");
  }
  Eigen::VectorXd w(m);
  for (Eigen::Index i = 0; i < m; ++i) w(i) = values[static_cast<std::size_t>(i)];
  return w;
}

// ------------------------------------------------------------ output files

void write_csv(const std::filesystem::path& path, const analysis::SensitivityCurve& curve,
               const control::TelescopeProfile& profile) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot create " + path.string());
  f << "f_hz,omega_rad_s";
  for (Eigen::Index j = 0; j < curve.continuous.cols(); ++j) {
    f << ",S_cont_" << axis_name(profile, j) << ",S_disc_" << axis_name(profile, j);
  }
  f << "\n";
  for (Eigen::Index k = 0; k < curve.frequency_hz.size(); ++k) {
    f << shortest(curve.frequency_hz(k)) << ',' << shortest(curve.omega_rad_s(k));
    for (Eigen::Index j = 0; j < curve.continuous.cols(); ++j) {
      f << ',' << shortest(curve.continuous(k, j)) << ',' << shortest(curve.discrete(k, j));
    }
    f << "\n";
  }
  f.close();
  if (!f) throw std::runtime_error("write error on " + path.string());
}

// gnuplot single-quoted string: only ' needs escaping (as '').
std::string gp_string(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

void write_gnuplot_script(const std::filesystem::path& path, const analysis::SensitivityCurve& curve,
                          const control::TelescopeProfile& profile) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot create " + path.string());
  const double h = curve.sample_interval_s;
  const double f_nyquist = curve.nyquist_hz;
  const double f_lo = curve.frequency_hz(0);
  const double f_hi = curve.frequency_hz(curve.frequency_hz.size() - 1);
  f << "# |S| of the decoupled per-axis AWPI loop, written by mao-analyze.\n"
    << "# Continuous S(jw) = s (T s + 1) / (T s^2 + (1 + k_p) s + k_i); discrete\n"
    << "# S(z) = 1 / (1 + C(z) G(z)) at z = exp(j w h), drawn up to the Nyquist frequency.\n"
    << "set terminal pngcairo size 900,600 noenhanced font 'sans,10'\n"
    << "set output 'sensitivity.png'\n"
    << "set datafile separator ','\n"
    << "set datafile missing 'nan'\n"
    << "set logscale xy\n"
    << "set xrange [" << shortest(f_lo) << ":" << shortest(f_hi) << "]\n"
    << "set format x '%g'\n"
    << "set format y '%g'\n"
    << "set xlabel 'frequency f (Hz)'\n"
    << "set ylabel '|S| (magnitude)'\n"
    << "set title " << gp_string("Sensitivity |S| per axis - profile " + profile.name + ", h = " +
                                 num(h) + " s (" + control::to_string(profile.discretisation) + ")")
    << "\n"
    << "set grid xtics ytics mxtics mytics lc rgb '#e0e0e0'\n"
    << "set key left top box opaque\n";
  if (f_nyquist >= f_lo && f_nyquist <= f_hi) {
    f << "set arrow from " << shortest(f_nyquist) << ", graph 0 to " << shortest(f_nyquist)
      << ", graph 1 nohead dashtype 3 lw 1.5 lc rgb '#606060'\n"
      << "set label " << gp_string("Nyquist 1/(2h) = " + num(f_nyquist) + " Hz") << " at "
      << shortest(f_nyquist) << ", graph 0.04 right offset -0.5,0 textcolor rgb '#404040'\n";
  }
  f << "plot 1 with lines dashtype 2 lc rgb '#a0a0a0' title '|S| = 1'";
  const Eigen::Index n = curve.continuous.cols();
  for (Eigen::Index j = 0; j < n; ++j) {
    const auto column = static_cast<int>(3 + 2 * j);
    const int colour = static_cast<int>(j) + 1;
    // Thinner lines for later axes, so axes with equal parameters (identical
    // curves) still show each colour.
    const std::string width = num(std::max(1.0, 3.0 - 1.2 * static_cast<double>(j)));
    const std::string name = axis_name(profile, j);
    f << ", \\\n     'sensitivity.csv' skip 1 using 1:" << column << " with lines lw " << width
      << " lc " << colour << " title " << gp_string(name + " continuous |S(jw)|") << ", \\\n"
      << "     'sensitivity.csv' skip 1 using 1:" << column + 1 << " with lines lw " << width
      << " dashtype 2 lc " << colour << " title " << gp_string(name + " discrete |S(exp(jwh))|, h = " + num(h) + " s");
  }
  f << "\n";
  f.close();
  if (!f) throw std::runtime_error("write error on " + path.string());
}

// ------------------------------------------------------------ report

void print_axis(std::ostream& out, const analysis::AxisAnalysis& a, double h,
                control::Discretisation discretisation) {
  const auto& p = a.parameters;
  const auto& c = a.continuous;
  const auto& d = a.discrete;
  const auto& aw = a.anti_windup;
  out << "\nAxis " << p.name << ": T = " << num(p.time_constant_s) << " s, k_i = "
      << num(p.integral_gain) << " 1/s, k_p = " << num(p.proportional_gain)
      << ", k_a = " << num(p.anti_windup_gain) << ", u_bar = " << num(p.saturation_limit) << "\n";
  out << "  continuous loop, L(s) = (k_p + k_i/s) / (T s + 1)\n"
      << "    closed-loop poles    " << roots(c.poles, " rad/s") << "  ("
      << (c.stable ? "stable" : "UNSTABLE") << ")\n"
      << "    gain crossover       " << num(c.crossover_rad_s) << " rad/s = " << num(c.crossover_hz)
      << " Hz\n"
      << "    phase margin         " << fixed(c.phase_margin_deg, 2) << " deg\n"
      << "    gain margin          inf (arg L(jw) stays in (-180, -90] deg and never reaches"
         " -180 deg)\n";
  out << "  discrete loop at h = " << num(h) << " s: drive a = exp(-h/T) = " << num(d.plant_pole)
      << ", C(z) = k_p + k_i h/(z - 1)\n"
      << "    characteristic poly  z^2 + (" << num(d.poly_b) << ") z + (" << num(d.poly_c) << ")\n"
      << "    z-poles              " << roots(d.z_poles, "") << "\n"
      << "    spectral radius      " << num(d.spectral_radius)
      << (d.stable ? " < 1: stable" : " >= 1: UNSTABLE") << " (stable for h < "
      << num(d.stability_limit_s) << " s)\n"
      << "    equivalent s-poles   " << roots(d.s_poles, " rad/s") << "  (ln(z)/h)\n";
  if (d.gain_crossover_count > 0) {
    out << "    gain crossover       " << num(d.crossover_rad_s) << " rad/s = "
        << num(d.crossover_hz) << " Hz";
    if (d.gain_crossover_count > 1) out << " (of " << d.gain_crossover_count << " crossings)";
    out << "\n    phase margin         " << fixed(d.phase_margin_deg, 2) << " deg\n";
  } else {
    out << "    gain crossover       none below the Nyquist frequency\n";
  }
  if (std::isfinite(d.gain_margin)) {
    out << "    gain margin          " << num(d.gain_margin, 4) << " (" << fixed(d.gain_margin_db, 2)
        << " dB) at " << num(d.phase_crossover_rad_s) << " rad/s = "
        << num(d.phase_crossover_rad_s / (2.0 * std::numbers::pi)) << " Hz\n";
  } else {
    out << "    gain margin          inf (L never crosses the negative real axis)\n";
  }
  const bool zoh = discretisation == control::Discretisation::kExactZoh;
  out << "  anti-windup local loop in saturation, factor per step (stable if < 1):\n"
      << "    exact-zoh      exp(-h k_i k_a) = " << std::left << std::setw(9)
      << num(aw.exact_zoh_factor, 3, false) << std::right
      << (aw.exact_zoh_stable ? " stable at every h" : " UNSTABLE (k_a = 0: no anti-windup)")
      << (zoh ? "   <- profile" : "") << "\n"
      << "    forward-euler  |1 - h k_i k_a| = " << std::left << std::setw(9)
      << num(aw.forward_euler_factor, 3) << std::right
      << (aw.forward_euler_stable ? " stable (for h < " : " UNSTABLE (stable only for h < ")
      << num(aw.forward_euler_limit_s, 3) << " s)" << (zoh ? "" : "   <- profile") << "\n";
}

void print_disturbance(std::ostream& out, std::size_t index, const analysis::DisturbanceSplit& s,
                       const control::TelescopeProfile& profile) {
  out << "\nDisturbance " << index + 1 << ": w = " << vec(s.disturbance) << " ("
      << profile.length_unit << "), |w| = " << num(s.disturbance_norm) << "\n"
      << "  suppressible   Pi w     = " << vec(s.suppressible) << ", norm "
      << num(s.suppressible_norm) << "\n"
      << "  insuppressible (I-Pi) w = " << vec(s.insuppressible) << ", norm "
      << num(s.insuppressible_norm) << "\n";
  if (std::isnan(s.cosine)) {
    out << "  cosine to Image(M)      undefined (w = 0)\n";
  } else {
    out << "  cosine to Image(M)      " << num(s.cosine) << " (angle "
        << fixed(std::acos(std::min(1.0, s.cosine)) * 180.0 / std::numbers::pi, 2) << " deg)"
        << (s.insuppressible_norm <= 1e-12 * std::max(1.0, s.disturbance_norm)
                ? ": w is in Image(M), fully suppressible"
                : "")
        << "\n";
  }
  out << "  steady state u = -M^+ w:";
  for (Eigen::Index i = 0; i < s.steady_state_command.size(); ++i) {
    out << (i ? "," : "") << " " << axis_name(profile, i) << " " << num(s.steady_state_command(i))
        << (s.saturates[static_cast<std::size_t>(i)]
                ? " (SATURATES: |u| > u_bar = " + num(profile.saturation_limit(i)) + ")"
                : "");
  }
  const bool any = std::find(s.saturates.begin(), s.saturates.end(), true) != s.saturates.end();
  out << (any ? "" : "  (inside u_bar on every axis)") << "\n";
}

int run(int argc, char** argv) {
  Options opt;
  CLI::App app{"mao-analyze: loop analysis of the MAO AWPI loop for a telescope profile"};
  app.add_option("--profile", opt.profile, "telescope profile: an embedded name or a .toml path")
      ->capture_default_str();
  mao::cli::number_option(app, "--dt", opt.dt_s, "sample interval h (default: the profile's)", {.min = 1e-6, .max = 3600, .unit = "s"});
  app.add_option("--disturbance", opt.disturbances,
                 "a constant disturbance w1,...,wm (one value per radiator, profile length unit); "
                 "may be given several times");
  app.add_option("--out", opt.out_dir, "output folder (default: analysis/<profile name>)");
  const mao::cli::Range frequency{.min = 1e-9, .max = 1e9, .unit = "Hz"};
  mao::cli::number_option(app, "--fmin", opt.fmin_hz, "lowest frequency of |S| (default 1e-3)", frequency);
  mao::cli::number_option(app, "--fmax", opt.fmax_hz,
                          "highest frequency of |S| (default: the larger of 100 Hz and the Nyquist frequency 1/(2h))",
                          frequency);
  mao::cli::number_option(app, "--points", opt.points, "number of log-spaced frequencies", {.min = 2, .max = 1e6})
      ->capture_default_str();
  app.add_flag("--no-plot", opt.no_plot, "write the CSV and the gnuplot script, do not run gnuplot");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {
      std::cout << app.help();
      return 0;
    }
    std::cerr << "mao-analyze: " << e.what() << "\n";
    return kExitBadInput;
  }

  control::TelescopeProfile profile;
  try {
    profile = mao::config::load_profile(opt.profile);
  } catch (const mao::config::ConfigError& e) {
    std::cerr << "mao-analyze: configuration error: " << e.what() << "\n";
    return kExitBadInput;
  }

  // Validate every argument before any output is written.
  double h = 0.0;
  Eigen::VectorXd f_grid;
  std::vector<Eigen::VectorXd> disturbances;
  analysis::LoopAnalysis loop;
  try {
    h = opt.dt_s.value_or(profile.sample_interval_s);
    if (!std::isfinite(h) || !(h > 0.0)) {
      throw ArgumentError(opt.dt_s ? "--dt " + num(h) + ": the sample interval must be finite and > 0 s"
                                   : "profile " + profile.name + " has no valid sample interval (" +
                                         num(h) + " s): give --dt");
    }
    const double fmin = opt.fmin_hz.value_or(kDefaultFminHz);
    const double fmax = opt.fmax_hz.value_or(std::max(kDefaultFmaxHz, 0.5 / h));
    if (!std::isfinite(fmin) || !(fmin > 0.0)) {
      throw ArgumentError("--fmin " + num(fmin) + ": must be finite and > 0 Hz");
    }
    if (!std::isfinite(fmax) || !(fmax > fmin)) {
      throw ArgumentError("--fmax " + num(fmax) + ": must be finite and > --fmin " + num(fmin) +
                          " Hz");
    }
    if (opt.points < 2) {
      throw ArgumentError("--points " + std::to_string(opt.points) + ": needs at least 2");
    }
    f_grid = analysis::log_frequency_grid(fmin, fmax, opt.points);
    for (std::size_t i = 0; i < opt.disturbances.size(); ++i) {
      disturbances.push_back(parse_disturbance(opt.disturbances[i], i, profile));
    }
    loop = analysis::analyze_loop(profile, h);
  } catch (const ArgumentError& e) {
    std::cerr << "mao-analyze: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "mao-analyze: profile " << profile.name << ": " << e.what() << "\n";
    return kExitBadInput;
  }

  const auto m = profile.radiator_count();
  const auto n = profile.axis_count();
  std::vector<std::string> radiators;
  std::vector<std::string> axes;
  for (Eigen::Index i = 0; i < m; ++i) radiators.push_back(radiator_name(profile, i));
  for (Eigen::Index j = 0; j < n; ++j) axes.push_back(axis_name(profile, j));

  std::vector<std::string> warnings;
  for (const auto& w : loop.warnings) warnings.push_back(w.message);
  std::vector<analysis::DisturbanceSplit> splits;
  for (std::size_t i = 0; i < disturbances.size(); ++i) {
    splits.push_back(analysis::split_disturbance(loop.pseudo_inverse, profile.saturation_limit,
                                                 disturbances[i]));
    for (Eigen::Index j = 0; j < n; ++j) {
      if (!splits.back().saturates[static_cast<std::size_t>(j)]) continue;
      warnings.push_back("disturbance " + std::to_string(i + 1) + ": the steady-state command on axis " +
                         axes[static_cast<std::size_t>(j)] + ", u = " +
                         num(splits.back().steady_state_command(j), 4) + ", exceeds u_bar = " +
                         num(profile.saturation_limit(j)) +
                         ": the axis saturates and xi_hat does not reach 0");
    }
  }

  std::ostream& out = std::cout;
  const auto& pinv = loop.pseudo_inverse;
  out << "mao-analyze: loop analysis of the AWPI loop\n"
      << "profile          " << profile.name << " (" << profile.source << ")\n";
  if (!profile.description.empty()) out << "                 " << profile.description << "\n";
  out << "radiators        m = " << m << ":";
  for (const auto& r : radiators) out << " " << r;
  out << "\naxes             n = " << n << ":";
  for (const auto& a : axes) out << " " << a;
  out << "\nlength unit      " << profile.length_unit << "\n"
      << "sample interval  h = " << num(h) << " s"
      << (opt.dt_s ? " (--dt; the profile's is " + num(profile.sample_interval_s) + " s)"
                   : " (the profile's)")
      << ", Nyquist frequency 1/(2h) = " << num(0.5 / h) << " Hz\n"
      << "anti-windup      " << control::to_string(profile.discretisation)
      << " integrator (the profile's)\n";

  out << "\nMeasurement matrix M (" << m << " x " << n << ")\n";
  print_matrix(out, profile.measurement_matrix, radiators, axes, 6);
  out << "Pseudo-inverse M^+ = (M^T M)^-1 M^T (" << n << " x " << m << ")\n";
  print_matrix(out, pinv.pinv, axes, radiators, 6);
  out << "Projection Pi = M M^+ onto Image(M) (" << m << " x " << m << ")\n";
  print_matrix(out, pinv.projection, radiators, radiators, 6);
  out << "Singular values of M: " << vec(pinv.singular_values) << ", condition number "
      << num(pinv.condition_number) << "\n";

  for (const auto& a : loop.axes) print_axis(out, a, h, profile.discretisation);
  for (std::size_t i = 0; i < splits.size(); ++i) print_disturbance(out, i, splits[i], profile);

  out << "\nWarnings: " << (warnings.empty() ? "none" : std::to_string(warnings.size())) << "\n";
  for (const auto& w : warnings) {
    out << "  - " << w << "\n";
    std::cerr << "warning: " << w << "\n";
  }

  // Output files.
  const std::filesystem::path dir = opt.out_dir.empty()
                                        ? std::filesystem::path("analysis") / profile.name
                                        : std::filesystem::path(opt.out_dir);
  try {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw std::runtime_error("cannot create output folder " + dir.string() + ": " + ec.message());
    const analysis::SensitivityCurve curve = analysis::sensitivity_curve(profile, h, f_grid);
    write_csv(dir / "sensitivity.csv", curve, profile);
    write_gnuplot_script(dir / "sensitivity.gp", curve, profile);
    out << "\nwrote " << (dir / "sensitivity.csv").string() << " (" << f_grid.size()
        << " frequencies " << num(f_grid(0)) << " .. " << num(f_grid(f_grid.size() - 1))
        << " Hz; |S| magnitudes; discrete columns nan above the Nyquist frequency)\n";
    if (opt.no_plot) {
      out << "wrote " << (dir / "sensitivity.gp").string() << " (run gnuplot on it to draw sensitivity.png)\n";
    } else {
      mao::report::run_gnuplot(dir / "sensitivity.gp");
      out << "wrote " << (dir / "sensitivity.gp").string() << "\n"
          << "wrote " << (dir / "sensitivity.png").string() << "\n";
    }
  } catch (const std::runtime_error& e) {
    std::cerr << "mao-analyze: " << e.what() << "\n";
    return kExitOutputFailed;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return run(argc, argv); }
