#pragma once
// What the loop tests (services_test, correlator_loop_test) read from a run:
// the scenario clock from the player's samples, the controller's closed-loop
// trajectory on it, and averages over its segments.

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <fstream>

#include "mao.h"

namespace mao::testing {

// build/test-logs/<name>: a test's service logs, kept for a look after a failure.
inline std::filesystem::path log_dir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(MAO_BINARY_DIR) / "test-logs" / name;
  std::filesystem::create_directories(dir);
  return dir;
}

// A scenario file: 10 w1 from 0.5 s on, for `duration_s`.
inline std::filesystem::path constant_w1_scenario(const std::filesystem::path& dir, double duration_s) {
  const std::filesystem::path path = dir / "constant-w1.toml";
  std::ofstream out(path);
  out << "name = \"constant-w1\"\nlength_unit = \"arbitrary\"\nduration_s = " << duration_s
      << "\nradiator_count = 5\n\n[directions]\nw1 = [0.435, 0.302, 0.302, 0.376, 0.698]\n\n"
         "[[disturbance]]\nkind = \"constant\"\nstart_s = 0.5\nend_s = "
      << duration_s << "\ndirection = \"w1\"\namplitude = 10.0\n\n[elevation]\nconstant_deg = 45.0\n";
  return path;
}

inline std::vector<std::string> plus(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// source_time_ns - scenario time, from the player's own samples (median;
// speed 1). Samples at scenario time 0 (the lead-in) are left out.
inline double scenario_offset_ns(const std::vector<mao_msg_Disturbance>& d) {
  std::vector<double> offsets;
  for (const auto& s : d) {
    if (s.scenario_time_s > 0.0) offsets.push_back(static_cast<double>(s.source_time_ns) - s.scenario_time_s * 1e9);
  }
  if (offsets.empty()) return 0.0;
  std::nth_element(offsets.begin(), offsets.begin() + static_cast<long>(offsets.size() / 2), offsets.end());
  return offsets[offsets.size() / 2];
}

struct Point {
  double t;                     // scenario time, s
  Eigen::VectorXd q, xi, v, u;  // telemetry x scale (m, m/s for scale 1)
};

// The closed-loop telemetry on the scenario clock; scale multiplies the SI
// values (1e3 for a profile in mm).
inline std::vector<Point> trajectory(const std::vector<mao_msg_ControllerTelemetry>& telemetry, double offset_ns,
                                     double scale = 1.0) {
  std::vector<Point> out;
  for (const auto& s : telemetry) {
    if (s.mode != mao_msg_MODE_CLOSED_LOOP) continue;
    Point p;
    p.t = (static_cast<double>(s.source_time_ns) - offset_ns) * 1e-9;
    p.q = Eigen::Map<const Eigen::VectorXd>(s.q_hat_m, s.radiator_count) * scale;
    p.xi = Eigen::Map<const Eigen::VectorXd>(s.xi_hat_m, s.axis_count) * scale;
    p.v = Eigen::Map<const Eigen::VectorXd>(s.v_m_times_s, s.axis_count) * scale;
    p.u = Eigen::Map<const Eigen::VectorXd>(s.u_m, s.axis_count) * scale;
    out.push_back(p);
  }
  return out;
}

// Mean of a quantity over the samples with t in [a, b]; at least 5 expected.
// With none, NaNs of the quantity's size (so comparisons fail, not crash).
inline Eigen::VectorXd mean_over(const std::vector<Point>& run, double a, double b, Eigen::VectorXd Point::*field) {
  Eigen::VectorXd sum;
  int n = 0;
  for (const auto& p : run) {
    if (p.t < a || p.t > b) continue;
    sum = n == 0 ? Eigen::VectorXd(p.*field) : Eigen::VectorXd(sum + p.*field);
    ++n;
  }
  EXPECT_GE(n, 5) << "too few closed-loop samples in [" << a << ", " << b << "]";
  if (n > 0) return sum / n;
  return Eigen::VectorXd::Constant(run.empty() ? 0 : (run.front().*field).size(), NAN);
}

inline Eigen::VectorXd v2(double a, double b) {
  Eigen::VectorXd v(2);
  v << a, b;
  return v;
}

}  // namespace mao::testing
