// The discrete controller + plant converge to the continuous-time closed loop
// as the step shrinks. Reference: the continuous equations (paper, eqs.
// plant-01/02, AWPI-00..03) integrated with classical RK4 at 1e-4 s - a
// different method from the exact-ZOH discretisation under test.

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "sim/batch_simulator.hpp"
#include "test_profiles.hpp"

namespace mao::sim {
namespace {

constexpr double kDuration = 12.0;
constexpr double kGrid = 0.04;  // comparison times: multiples of 40 ms

// 20 w1 on [1, 6): saturates u_1 (u_bar = 4), then releases.
scenario::Scenario saturating_step() {
  scenario::DisturbanceComponent c;
  c.kind = scenario::ComponentKind::kConstant;
  c.start_s = 1.0;
  c.end_s = 6.0;
  c.amplitude = 20.0;
  c.direction = testing::paper_w1();
  return scenario::Scenario("step", "", kDuration, 5, {c}, {{0.0, 0.0}}, Eigen::VectorXd::Zero(5), 1);
}

// State x = [p (2), v (2)] on the comparison grid.
std::vector<Eigen::Vector4d> continuous_reference(const control::TelescopeProfile& prof,
                                                  const scenario::Scenario& sc) {
  const Eigen::MatrixXd m = prof.measurement_matrix;
  const Eigen::MatrixXd pinv = (m.transpose() * m).ldlt().solve(m.transpose());
  Eigen::VectorXd w(5);
  auto f = [&](const Eigen::Vector4d& x) {
    const Eigen::Vector2d p = x.head<2>(), v = x.tail<2>();
    const Eigen::Vector2d xi = pinv * (m * p + w);
    Eigen::Vector2d ut, u;
    for (int i = 0; i < 2; ++i) {
      ut(i) = -prof.gains.integral(i) * v(i) - prof.gains.proportional(i) * xi(i);
      u(i) = std::clamp(ut(i), -prof.saturation_limit(i), prof.saturation_limit(i));
    }
    Eigen::Vector4d dx;
    dx.head<2>() = (u - p).cwiseQuotient(prof.time_constant_s);
    dx.tail<2>() = xi + prof.gains.anti_windup.cwiseProduct(ut - u);
    return dx;
  };
  const double h = 1e-4;
  const int per_grid = static_cast<int>(std::lround(kGrid / h));
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  std::vector<Eigen::Vector4d> out{x};
  const int grids = static_cast<int>(std::lround(kDuration / kGrid));
  for (int g = 0; g < grids; ++g) {
    for (int k = 0; k < per_grid; ++k) {
      // w is constant on each RK4 step: its jumps (1 s, 6 s) fall on step edges.
      sc.disturbance((g * per_grid + k + 0.5) * h, w);
      const Eigen::Vector4d k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2),
                            k4 = f(x + h * k3);
      x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    out.push_back(x);
  }
  return out;
}

double max_error(double step, const std::vector<Eigen::Vector4d>& reference) {
  const auto profile = testing::paper_profile();
  BatchSimulator sut(profile, saturating_step(), step);
  const auto stride = static_cast<std::size_t>(std::llround(kGrid / step));
  double worst = 0.0;
  while (!sut.done()) {
    const auto& s = sut.advance();
    if (s.index % stride != 0) continue;
    Eigen::Vector4d x;
    x << s.p, s.control->v;
    worst = std::max(worst, (x - reference[s.index / stride]).cwiseAbs().maxCoeff());
  }
  return worst;
}

TEST(Convergence, DiscreteLoopConvergesAtFirstOrderToTheContinuousOne) {
  const auto profile = testing::paper_profile();
  const auto reference = continuous_reference(profile, saturating_step());
  std::vector<double> errors;
  for (double step : {0.04, 0.02, 0.01, 0.005, 0.0025}) errors.push_back(max_error(step, reference));
  for (std::size_t k = 1; k < errors.size(); ++k) {
    // Halving the step halves the error (first order: sampling with a held
    // measurement delays the loop by h/2). Stated band: ratio 0.4 .. 0.6.
    const double ratio = errors[k] / errors[k - 1];
    EXPECT_GT(ratio, 0.4) << "step " << k << ", errors " << errors[k - 1] << " -> " << errors[k];
    EXPECT_LT(ratio, 0.6) << "step " << k << ", errors " << errors[k - 1] << " -> " << errors[k];
  }
  // At 2.5 ms the worst deviation over the whole run, saturation included, is
  // small against the signal size (~5).
  EXPECT_LT(errors.back(), 0.02);
}

}  // namespace
}  // namespace mao::sim
