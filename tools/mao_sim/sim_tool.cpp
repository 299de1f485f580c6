#include "sim_tool.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <chrono>
#include <filesystem>
#include <iomanip>
#include <optional>
#include <ostream>
#include <sstream>

#include "cli/number_option.hpp"
#include "config/loader.hpp"
#include "report/csv_writer.hpp"
#include "report/gnuplot.hpp"
#include "report/run_figure.hpp"
#include "sim/batch_simulator.hpp"
#include "sim/segment_summary.hpp"

namespace mao::tools {

namespace {

// The most steps mao-sim simulates (duration / dt + 1): a 600 s scenario at
// 0.12 ms; run.csv then takes about 2 GB (5 radiators, 2 axes).
constexpr long kMaxSteps = 5'000'000;
// run.csv's bytes per value, for the estimate of its size: a double written
// shortest round-trip (up to 24 characters, about 20 for noisy values) and
// its comma.
constexpr double kCsvBytesPerValue = 21.0;

std::string vec(const Eigen::VectorXd& v) {
  std::ostringstream s;
  s << std::setprecision(6) << '[';
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const double x = std::abs(v(i)) < 5e-13 ? 0.0 : v(i);
    s << (i ? ", " : "") << x;
  }
  return s.str() + "]";
}

std::string active_labels(const scenario::Scenario& scenario, double start, double end) {
  const double mid = 0.5 * (start + end);
  std::string out;
  for (const auto& c : scenario.components()) {
    if (c.start_s <= mid && (mid < c.end_s ||
                             (c.kind == scenario::ComponentKind::kRamp && c.hold_after_end))) {
      out += (out.empty() ? "" : " + ") + c.label;
    }
  }
  return out.empty() ? "no disturbance" : out;
}

std::string saturated_axes(const Eigen::VectorXi& saturation, const std::vector<std::string>& names,
                           const Eigen::VectorXd& limit) {
  std::ostringstream s;
  for (Eigen::Index i = 0; i < saturation.size(); ++i) {
    if (saturation(i) == 0) continue;
    s << (s.tellp() > 0 ? ", " : "") << "u_" << names[static_cast<std::size_t>(i)] << " at "
      << (saturation(i) > 0 ? "+" : "-") << limit(i);
  }
  return s.tellp() > 0 ? s.str() : "none";
}

double largest_disturbance(const scenario::Scenario& scenario, double step_s) {
  Eigen::VectorXd w(scenario.radiator_count());
  double largest = 0.0;
  const auto samples = static_cast<long>(std::llround(scenario.duration_s() / step_s));
  const long stride = std::max<long>(1, samples / 20000);
  for (long k = 0; k <= samples; k += stride) {
    scenario.disturbance(static_cast<double>(k) * step_s, w);
    largest = std::max(largest, w.cwiseAbs().maxCoeff());
  }
  return largest;
}

}  // namespace

int run_mao_sim(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CLI::App app{"mao-sim: batch simulation of the MAO loop (AWPI controller, first-order drive)"};
  std::string profile_name = "nobeyama45m-paper";
  std::string scenario_name = "paper";
  std::string out_dir;
  std::optional<double> step_s;
  bool no_plot = false;
  app.add_option("--profile", profile_name,
                 "telescope profile: an embedded name or a path to a .toml file")
      ->capture_default_str();
  app.add_option("--scenario", scenario_name, "scenario: an embedded name or a path to a .toml file")
      ->capture_default_str();
  app.add_option("--out", out_dir, "output folder (default: out/<profile>-<scenario>)");
  cli::number_option(app, "--dt", step_s,
                     "controller step (default: the profile's sample interval); the scenario's duration / dt is at "
                     "most " + std::to_string(kMaxSteps) + " steps, and run.csv must fit the output folder's free space",
                     {.min = 1e-6, .max = 3600, .unit = "s"});
  app.add_flag("--no-plot", no_plot, "write the CSV and the gnuplot script but do not run gnuplot");
  app.add_flag_callback(
      "--list",
      [&out] {
        out << "profiles:";
        for (const auto& n : config::embedded_profile_names()) out << ' ' << n;
        out << "\nscenarios:";
        for (const auto& n : config::embedded_scenario_names()) out << ' ' << n;
        out << '\n';
        throw CLI::Success();
      },
      "list the embedded profiles and scenarios");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {
      if (dynamic_cast<const CLI::CallForHelp*>(&e) != nullptr) out << app.help();
      return 0;
    }
    err << "mao-sim: " << e.what() << "\n";
    return 2;
  }

  control::TelescopeProfile profile;
  scenario::Scenario scenario;
  try {
    profile = config::load_profile(profile_name);
    scenario = config::load_scenario(scenario_name, profile);
  } catch (const config::ConfigError& e) {
    err << "mao-sim: configuration error: " << e.what() << "\n";
    return 2;
  }
  const double h = step_s.value_or(profile.sample_interval_s);
  // Bounded before anything is simulated or written: the step count, then
  // run.csv's size against the output folder's free space.
  const double steps = std::floor(scenario.duration_s() / h) + 1.0;
  if (!(steps <= static_cast<double>(kMaxSteps))) {
    err << "mao-sim: --dt " << h << " s: " << static_cast<long long>(steps) << " steps over the scenario's " << scenario.duration_s()
        << " s, more than the " << kMaxSteps << " allowed (a larger --dt, or a shorter scenario)\n";
    return 2;
  }
  std::optional<sim::BatchSimulator> simulator;
  try {
    simulator.emplace(profile, scenario, h);
  } catch (const std::invalid_argument& e) {
    err << "mao-sim: " << e.what() << " (--dt " << h << ")\n";
    return 2;
  }
  const std::filesystem::path dir =
      out_dir.empty() ? std::filesystem::path("out") / (profile.name + "-" + scenario.name())
                      : std::filesystem::path(out_dir);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    err << "mao-sim: cannot create output folder " << dir << ": " << ec.message() << "\n";
    return 3;
  }
  {
    const std::string header = report::run_csv_header(profile.radiator_count(), profile.axis_count());
    const auto columns = static_cast<double>(std::count(header.begin(), header.end(), ',') + 1);
    const double bytes = steps * columns * kCsvBytesPerValue;
    const auto space = std::filesystem::space(dir, ec);
    if (!ec && bytes > static_cast<double>(space.available)) {
      err << "mao-sim: run.csv would take about " << std::setprecision(3) << bytes << " bytes ("
          << static_cast<long long>(steps) << " steps x " << static_cast<long long>(columns) << " columns x "
          << kCsvBytesPerValue << " bytes), but " << dir.string() << " has " << static_cast<double>(space.available)
          << " bytes free (a larger --dt, or another --out)\n";
      return 2;
    }
  }

  const auto m = profile.radiator_count();
  const auto n = profile.axis_count();
  const double tolerance = sim::settle_tolerance(simulator->controller().pseudo_inverse().pinv,
                                                 scenario.noise_sigma(),
                                                 largest_disturbance(scenario, h));
  sim::SegmentSummarizer summarizer(scenario.segment_boundaries(), tolerance);
  const auto started = std::chrono::steady_clock::now();
  std::size_t fault_steps = 0, unstepped = 0, held = 0;  // with faults (README, "Faults in scenario files")
  try {
    report::RunCsvWriter csv(dir / "run.csv", m, n);
    while (!simulator->done()) {
      const auto& sample = simulator->advance();
      csv.write(sample);
      summarizer.observe(sample);
      fault_steps += sample.faults_acting > 0 ? 1 : 0;
      unstepped += sample.controller_stepped ? 0 : 1;
      held += sample.holding ? 1 : 0;
    }
    csv.close();
  } catch (const std::runtime_error& e) {
    err << "mao-sim: " << e.what() << "\n";
    return 3;
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();

  out << "mao-sim: profile " << profile.name << " (" << profile.source << "), scenario "
      << scenario.name() << " (" << scenario_name << ")\n"
      << "  " << m << " radiators x " << n << " axes, step " << h << " s, "
      << simulator->step_count() + 1 << " steps over " << scenario.duration_s() << " s, "
      << control::to_string(profile.discretisation) << ", length unit " << profile.length_unit
      << "\n  simulated and written in " << std::setprecision(3) << wall_s << " s ("
      << std::setprecision(0) << std::fixed << scenario.duration_s() / std::max(wall_s, 1e-9)
      << "x real time)\n"
      << std::defaultfloat << std::setprecision(6);
  out << "  settle tolerance for xi_hat: " << tolerance << "\n";
  if (!scenario.faults().empty()) {
    out << "  faults (" << scenario.faults().size() << "):\n";
    for (const auto& f : scenario.faults()) {
      out << "    " << f.summary() << (f.applied_by() == scenario::FaultApplier::kEplSource ||
                                               f.applied_by() == scenario::FaultApplier::kDrive ||
                                               f.applied_by() == scenario::FaultApplier::kScenarioPlayer
                                           ? ""
                                           : std::string("  (not simulated here: ") + scenario::to_string(f.applied_by()) + ")")
          << "\n";
    }
    out << "  EPL samples a fault acted on: " << fault_steps << "; steps without a sample accepted: " << unstepped
        << "; steps held: " << held << "\n";
  }
  for (const auto& s : summarizer.finish()) {
    out << "segment [" << s.start_s << ", " << s.end_s << ") s: "
        << active_labels(scenario, s.start_s, s.end_s) << "\n"
        << "  at t = " << s.last_t_s << " s:\n"
        << "    q_hat  = " << vec(s.q_hat) << "\n"
        << "    xi_hat = " << vec(s.xi_hat) << "\n"
        << "    v      = " << vec(s.v) << "\n"
        << "    u      = " << vec(s.u) << "   saturated: "
        << saturated_axes(s.saturation, profile.axis_names, profile.saturation_limit) << "\n"
        << "    p      = " << vec(s.p) << "\n"
        << "  xi_hat: "
        << (s.xi_at_zero ? "converged to 0"
                         : s.xi_settled ? "settled at a non-zero constant" : "NOT settled")
        << " (spread over the last fifth " << s.xi_spread << ", |xi_hat| "
        << s.xi_hat.cwiseAbs().maxCoeff() << ", tolerance " << s.tolerance << ")\n";
  }

  report::RunFigure figure{profile.name + " / " + scenario.name(), profile.length_unit,
                           profile.radiator_names, profile.axis_names, profile.saturation_limit};
  try {
    report::write_run_figure_script(dir / "run.gp", "run.csv", "run.png", figure);
    out << "wrote " << (dir / "run.csv").string() << "\n";
    if (!no_plot) {
      report::run_gnuplot(dir / "run.gp");
      out << "wrote " << (dir / "run.png").string() << "\n";
    } else {
      out << "wrote " << (dir / "run.gp").string() << " (run gnuplot on it to draw run.png)\n";
    }
  } catch (const std::runtime_error& e) {
    err << "mao-sim: " << e.what() << "\n";
    return 3;
  }
  return 0;
}

}  // namespace mao::tools
