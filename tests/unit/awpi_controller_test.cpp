// Unit tests of the AWPI controller core: single steps worked by hand, the
// exact integrator against closed-form solutions, hold / reset / gain change,
// bad input, and configuration validation.

#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <limits>
#include <vector>

#include "control/awpi_controller.hpp"
#include "control/first_order_plant.hpp"
#include "test_profiles.hpp"

namespace mao::control {
namespace {

using testing::paper_awpi_config;
using testing::paper_measurement_matrix;

constexpr double kTight = 1e-12;  // rounding only

Eigen::VectorXd vec2(double a, double b) {
  Eigen::VectorXd v(2);
  v << a, b;
  return v;
}

AwpiConfig scalar_config(double ki, double kp, double ka, double u_bar,
                         Discretisation d = Discretisation::kExactZoh) {
  AwpiConfig c;
  c.measurement_matrix = Eigen::MatrixXd::Ones(1, 1);
  c.gains.integral = Eigen::VectorXd::Constant(1, ki);
  c.gains.proportional = Eigen::VectorXd::Constant(1, kp);
  c.gains.anti_windup = Eigen::VectorXd::Constant(1, ka);
  c.saturation_limit = Eigen::VectorXd::Constant(1, u_bar);
  c.discretisation = d;
  return c;
}

TEST(AwpiController, FirstTwoStepsMatchHandComputation) {
  // Arrange: y = M [1, 2], g = 0, so xi_hat = M^+ M [1, 2] = [1, 2].
  AwpiController sut(paper_awpi_config());
  const Eigen::VectorXd y = paper_measurement_matrix() * vec2(1.0, 2.0);
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(5);
  // Act / Assert: step 1 (no interval yet): v = 0, u = -k_p xi = [-0.316, -0.632].
  const auto& r1 = sut.step(y, g, 0.1);
  EXPECT_EQ(r1.status, StepStatus::kOk);
  EXPECT_NEAR(r1.xi_hat(0), 1.0, kTight);
  EXPECT_NEAR(r1.xi_hat(1), 2.0, kTight);
  EXPECT_NEAR(r1.u(0), -0.316, kTight);
  EXPECT_NEAR(r1.u(1), -0.632, kTight);
  EXPECT_DOUBLE_EQ(r1.interval_s, 0.0);
  // Step 2 after 0.1 s: v = 0.1 xi = [0.1, 0.2];
  // u = -1.57 v - 0.316 xi = [-0.473, -0.946].
  const auto& r2 = sut.step(y, g, 0.1);
  EXPECT_NEAR(r2.v(0), 0.1, kTight);
  EXPECT_NEAR(r2.v(1), 0.2, kTight);
  EXPECT_NEAR(r2.u(0), -0.473, kTight);
  EXPECT_NEAR(r2.u(1), -0.946, kTight);
  EXPECT_EQ(r2.saturation(0), 0);
  // q_hat = y - g.
  EXPECT_NEAR((r2.q_hat - y).norm(), 0.0, kTight);
}

TEST(AwpiController, InvalidRadiatorIsLeftOutOfTheEstimate) {
  // Arrange: y = M [1, 2] except radiator 1, corrupted by +100. Without it the
  // other four rows are consistent with xi = [1, 2] exactly, so the
  // restricted estimate must be [1, 2]; the full M^+ is pulled far off.
  AwpiController sut(paper_awpi_config());
  Eigen::VectorXd y = paper_measurement_matrix() * vec2(1.0, 2.0);
  y(1) += 100.0;
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(5);
  const auto full = sut.step(y, g, 0.1).xi_hat;
  EXPECT_GT((full - vec2(1.0, 2.0)).norm(), 10.0);
  Eigen::Matrix<bool, Eigen::Dynamic, 1> used = Eigen::Matrix<bool, Eigen::Dynamic, 1>::Constant(5, true);
  used(1) = false;
  // Act
  ASSERT_TRUE(sut.use_radiators(used));
  sut.reset();
  const auto& r = sut.step(y, g, 0.1);
  // Assert
  EXPECT_NEAR(r.xi_hat(0), 1.0, 1e-12);
  EXPECT_NEAR(r.xi_hat(1), 2.0, 1e-12);
  EXPECT_EQ(sut.radiators_used(), used);
}

TEST(AwpiController, RestrictedEstimateIsTheLeastSquaresFitOfTheUsedRows) {
  // Reference computed another way: Householder QR least squares on the
  // sub-matrix of the used rows (radiators 0, 2, 3).
  AwpiController sut(paper_awpi_config());
  Eigen::VectorXd y(5);
  y << 0.3, -0.7, 0.45, 1.2, -0.2;
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(5);
  Eigen::Matrix<bool, Eigen::Dynamic, 1> used(5);
  used << true, false, true, true, false;
  ASSERT_TRUE(sut.use_radiators(used));
  const auto& r = sut.step(y, g, 0.1);
  Eigen::MatrixXd sub(3, 2);
  Eigen::VectorXd q(3);
  const int rows[] = {0, 2, 3};
  for (int k = 0; k < 3; ++k) {
    sub.row(k) = paper_measurement_matrix().row(rows[k]);
    q(k) = y(rows[k]);
  }
  const Eigen::VectorXd expected = sub.householderQr().solve(q);
  EXPECT_NEAR((r.xi_hat - expected).norm(), 0.0, 1e-12);
  // All radiators again: the full M^+.
  ASSERT_TRUE(sut.use_radiators(Eigen::Matrix<bool, Eigen::Dynamic, 1>::Constant(5, true)));
  const Eigen::VectorXd full = paper_measurement_matrix().householderQr().solve(y);
  EXPECT_NEAR((sut.step(y, g, 0.1).xi_hat - full).norm(), 0.0, 1e-12);
}

TEST(AwpiController, RadiatorSetWithoutFullRankIsRefusedAndTheOldSetKept) {
  // Radiators 2 and 4 both see [1.607, 0]: rank 1 < n = 2.
  AwpiController sut(paper_awpi_config());
  Eigen::Matrix<bool, Eigen::Dynamic, 1> used(5);
  used << false, false, true, false, true;
  EXPECT_FALSE(sut.use_radiators(used));
  EXPECT_TRUE(sut.radiators_used().all());
  Eigen::Matrix<bool, Eigen::Dynamic, 1> wrong_size(4);
  wrong_size.setConstant(true);
  EXPECT_THROW(sut.use_radiators(wrong_size), std::invalid_argument);
}

TEST(AwpiController, HomologyCorrectionIsSubtracted) {
  AwpiController sut(paper_awpi_config());
  const Eigen::VectorXd g = paper_measurement_matrix() * vec2(0.5, -0.25);
  const auto& r = sut.step(g, g, 0.0);  // y = g: nothing left to correct
  EXPECT_NEAR(r.q_hat.norm(), 0.0, kTight);
  EXPECT_NEAR(r.xi_hat.norm(), 0.0, kTight);
}

TEST(AwpiController, SaturationClampsAndFlagsEachAxis) {
  AwpiController sut(paper_awpi_config(1.0));
  // xi = [10, -10] -> u_tilde = -k_p xi = [-3.16, 3.16] -> u = [-1, +1].
  const Eigen::VectorXd y = paper_measurement_matrix() * vec2(10.0, -10.0);
  const auto& r = sut.step(y, Eigen::VectorXd::Zero(5), 0.0);
  EXPECT_NEAR(r.u_tilde(0), -3.16, kTight);
  EXPECT_DOUBLE_EQ(r.u(0), -1.0);
  EXPECT_DOUBLE_EQ(r.u(1), 1.0);
  EXPECT_EQ(r.saturation(0), -1);
  EXPECT_EQ(r.saturation(1), 1);
}

// Exact integrator, k_i = 1, k_p = 0.5, k_a = 2, u_bar = 1 (so c = k_i k_a = 2),
// boundaries v_hi = -(u_bar + k_p xi)/k_i and v_lo = (u_bar - k_p xi)/k_i.
TEST(AwpiIntegrator, StaysSaturatedAlongTheClosedFormExponential) {
  // xi = 3, v0 = 0 > v_lo = -0.5: u = -1. dv/dt = xi + k_a(u_tilde - u)
  // = 3 + 2(-v - 1.5 + 1) = 2 - 2 v  ->  v(t) = 1 - exp(-2 t).
  const double v1 = advance_integrator_exact(0.0, 3.0, 1.0, 1.0, 0.5, 2.0, 1.0);
  EXPECT_NEAR(v1, 1.0 - std::exp(-2.0), kTight);
}

TEST(AwpiIntegrator, CrossesBothBoundariesWithinOneInterval) {
  // xi = 3, v0 = -3 < v_hi = -2.5 (u = +1). Worked by hand:
  //  high region: d = v - v_hi, d' = 3 - 2 d, d(0) = -0.5 -> d = 1.5 - 2 e^{-2t},
  //    leaves at t1 = ln(4/3)/2;
  //  linear: v' = 3 from -2.5 to v_lo = -0.5, taking 2/3 s -> t2 = t1 + 2/3;
  //  low region: d = v - v_lo = 1.5 (1 - e^{-2 (t - t2)}).
  const double t1 = std::log(4.0 / 3.0) / 2.0;
  const double t2 = t1 + 2.0 / 3.0;
  const double expected = -0.5 + 1.5 * (1.0 - std::exp(-2.0 * (1.0 - t2)));
  EXPECT_NEAR(advance_integrator_exact(-3.0, 3.0, 1.0, 1.0, 0.5, 2.0, 1.0), expected, kTight);
  // Mirror image: xi = -3, v0 = +3 gives -expected.
  EXPECT_NEAR(advance_integrator_exact(3.0, -3.0, 1.0, 1.0, 0.5, 2.0, 1.0), -expected, kTight);
}

TEST(AwpiIntegrator, AgreesWithRungeKuttaOfTheSaturatedOde) {
  // Independent reference: RK4 of dv/dt = xi + k_a (u_tilde - sat(u_tilde))
  // with 1e5 steps; the kink makes RK4 locally first order, so 1e-8 is the
  // stated tolerance.
  const double ki = 1.3, kp = 0.4, ka = 1.7, u_bar = 0.8, h = 2.0;
  for (double v0 : {-4.0, -1.0, 0.0, 0.5, 3.0}) {
    for (double xi : {-2.0, -0.3, 0.0, 0.7, 2.5}) {
      auto f = [&](double v) {
        const double ut = -ki * v - kp * xi;
        const double u = std::clamp(ut, -u_bar, u_bar);
        return xi + ka * (ut - u);
      };
      double v = v0;
      const int steps = 100000;
      const double dt = h / steps;
      for (int k = 0; k < steps; ++k) {
        const double k1 = f(v), k2 = f(v + 0.5 * dt * k1), k3 = f(v + 0.5 * dt * k2),
                     k4 = f(v + dt * k3);
        v += dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
      }
      EXPECT_NEAR(advance_integrator_exact(v0, xi, h, ki, kp, ka, u_bar), v, 1e-8)
          << "v0 = " << v0 << ", xi = " << xi;
    }
  }
}

TEST(AwpiIntegrator, WithoutAntiWindupTheIntegratorRampsInSaturation) {
  // k_a = 0: dv/dt = xi whatever the saturation: v(1) = 0 + 3 * 1.
  EXPECT_NEAR(advance_integrator_exact(0.0, 3.0, 1.0, 1.0, 0.5, 0.0, 1.0), 3.0, kTight);
  // ... and from the high region across into the low one alike.
  EXPECT_NEAR(advance_integrator_exact(-3.0, 3.0, 2.0, 1.0, 0.5, 0.0, 1.0), 3.0, kTight);
}

TEST(AwpiIntegrator, NoLimitMeansPlainIntegration) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_NEAR(advance_integrator_exact(1.0, -2.0, 0.25, 1.0, 0.5, 2.0, inf), 0.5, kTight);
}

TEST(AwpiController, ForwardEulerUsesThePreviousStepsAntiWindupTerm) {
  // k_i = 1, k_p = 0.5, k_a = 2, u_bar = 1, y = 3 -> xi = 3.
  AwpiController sut(scalar_config(1.0, 0.5, 2.0, 1.0, Discretisation::kForwardEuler));
  const Eigen::VectorXd y = Eigen::VectorXd::Constant(1, 3.0);
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(1);
  sut.step(y, g, 0.0);  // v = 0, u_tilde = -1.5, u = -1
  // v = 0 + 0.1 (3 + 2 (-1.5 + 1)) = 0.2.
  const auto& r = sut.step(y, g, 0.1);
  EXPECT_NEAR(r.v(0), 0.2, kTight);
  // next: u_tilde = -0.2 - 1.5 = -1.7, u = -1: v = 0.2 + 0.1 (3 + 2 (-0.7)) = 0.36.
  EXPECT_NEAR(sut.step(y, g, 0.1).v(0), 0.36, kTight);
}

TEST(AwpiController, ForwardEulerAntiWindupIsUnstableBeyondTwoOverKiKa) {
  // The group's 0.5 s period with the paper's gains: in saturation forward
  // Euler multiplies the deviation of v from its fixed point u_bar / k_i by
  // 1 - h k_i k_a = 1 - 0.5 * 1.57 / 0.316 = -1.484177 each step; the exact
  // scheme by exp(-h k_i k_a) = 0.083. y = M [20, 0] holds axis Z in
  // saturation (u_tilde = -k_p 20 = -6.32 < -4) with no plant in the loop.
  AwpiConfig fe = paper_awpi_config(4.0);
  fe.discretisation = Discretisation::kForwardEuler;
  AwpiController euler(fe);
  AwpiController exact(paper_awpi_config(4.0));
  const Eigen::VectorXd y = paper_measurement_matrix() * vec2(20.0, 0.0);
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(5);
  const double v_star = 4.0 / 1.57;
  const double factor = 1.0 - 0.5 * 1.57 / 0.316;
  std::vector<double> v_euler, v_exact;
  for (int k = 0; k < 40; ++k) {
    v_euler.push_back(euler.step(y, g, 0.5).v(0));
    v_exact.push_back(exact.step(y, g, 0.5).v(0));
  }
  // While it stays in the low saturated region (steps 0 -> 1 -> 2): the
  // deviation grows by exactly the factor.
  EXPECT_NEAR((v_euler[1] - v_star) / (v_euler[0] - v_star), factor, 1e-12);
  EXPECT_NEAR((v_euler[2] - v_star) / (v_euler[1] - v_star), factor, 1e-12);
  EXPECT_NEAR((v_exact[1] - v_star) / (v_exact[0] - v_star), std::exp(-0.5 * 1.57 / 0.316), 1e-12);
  // Afterwards forward Euler keeps bouncing between the saturation regions;
  // the exact scheme has settled at u_bar / k_i.
  const auto [lo, hi] = std::minmax_element(v_euler.begin() + 30, v_euler.end());
  EXPECT_GT(*hi - *lo, 1.0);
  EXPECT_NEAR(v_exact.back(), v_star, 1e-12);
}

TEST(AwpiController, HoldFreezesIntegratorAndKeepsOutput) {
  AwpiController sut(paper_awpi_config());
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(5);
  const Eigen::VectorXd y1 = paper_measurement_matrix() * vec2(1.0, 1.0);
  sut.step(y1, g, 0.0);
  const Eigen::VectorXd v_before = sut.step(y1, g, 0.1).v;
  const Eigen::VectorXd u_before = sut.last_result().u;
  sut.hold();
  const Eigen::VectorXd y2 = paper_measurement_matrix() * vec2(-3.0, 2.0);
  const auto& held = sut.step(y2, g, 0.1);
  EXPECT_EQ(held.status, StepStatus::kHeld);
  EXPECT_EQ(held.v, v_before);
  EXPECT_EQ(held.u, u_before);
  EXPECT_NEAR(held.xi_hat(0), -3.0, kTight);  // telemetry still computed
  sut.step(y2, g, 5.0);
  EXPECT_EQ(sut.last_result().v, v_before);
  // Release: the first step after hold integrates nothing (the gap is not
  // integrated), the next one integrates the new xi.
  sut.release();
  const auto& first = sut.step(y2, g, 7.0);
  EXPECT_EQ(first.status, StepStatus::kOk);
  EXPECT_EQ(first.v, v_before);
  EXPECT_NEAR(first.u(0), -1.57 * v_before(0) - 0.316 * -3.0, kTight);
  const auto& second = sut.step(y2, g, 0.1);
  EXPECT_NEAR(second.v(0), v_before(0) + 0.1 * -3.0, kTight);
}

TEST(AwpiController, ResetReturnsToZero) {
  AwpiController sut(paper_awpi_config());
  const Eigen::VectorXd y = paper_measurement_matrix() * vec2(1.0, 1.0);
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(5);
  for (int k = 0; k < 5; ++k) sut.step(y, g, 0.1);
  sut.hold();
  sut.reset();
  EXPECT_FALSE(sut.holding());
  EXPECT_EQ(sut.last_result().v.norm(), 0.0);
  const auto& r = sut.step(y, g, 0.1);  // first step after reset: no integration
  EXPECT_EQ(r.v.norm(), 0.0);
  EXPECT_NEAR(r.u(0), -0.316, kTight);
}

TEST(AwpiController, GainChangeIsBumpless) {
  AwpiController sut(paper_awpi_config());
  const Eigen::VectorXd y = paper_measurement_matrix() * vec2(0.7, -0.4);
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(5);
  for (int k = 0; k < 10; ++k) sut.step(y, g, 0.05);
  const Eigen::VectorXd u_before = sut.last_result().u;
  AwpiGains next;
  next.integral = vec2(3.0, 0.8);
  next.proportional = vec2(0.1, 0.9);
  sut.set_gains(next);
  EXPECT_NEAR(sut.gains().anti_windup(0), 10.0, kTight);  // default 1/k_p
  // The next step with the same y and no elapsed time must give the same u.
  const auto& r = sut.step(y, g, 0.0);
  EXPECT_NEAR((r.u - u_before).norm(), 0.0, 1e-12);
}

TEST(AwpiController, RejectedGainChangeKeepsOldGains) {
  AwpiController sut(paper_awpi_config());
  AwpiGains bad;
  bad.integral = vec2(1.0, -1.0);
  bad.proportional = vec2(0.3, 0.3);
  EXPECT_THROW(sut.set_gains(bad), std::invalid_argument);
  EXPECT_DOUBLE_EQ(sut.gains().integral(1), 1.57);
}

TEST(AwpiController, BadInputIsRefusedAndChangesNothing) {
  AwpiController sut(paper_awpi_config());
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(5);
  const Eigen::VectorXd y = paper_measurement_matrix() * vec2(1.0, 1.0);
  sut.step(y, g, 0.0);
  sut.step(y, g, 0.1);
  const Eigen::VectorXd v = sut.last_result().v;
  const Eigen::VectorXd u = sut.last_result().u;
  Eigen::VectorXd nan_y = y;
  nan_y(2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(sut.step(nan_y, g, 0.1).status, StepStatus::kRejectedInput);
  EXPECT_EQ(sut.step(Eigen::VectorXd::Zero(4), Eigen::VectorXd::Zero(4), 0.1).status,
            StepStatus::kRejectedInput);
  EXPECT_EQ(sut.step(y, g, -0.1).status, StepStatus::kRejectedInterval);
  EXPECT_EQ(sut.step(y, g, std::numeric_limits<double>::infinity()).status,
            StepStatus::kRejectedInterval);
  EXPECT_EQ(sut.last_result().v, v);
  EXPECT_EQ(sut.last_result().u, u);
  // The next good step integrates as if the bad ones never came.
  EXPECT_NEAR(sut.step(y, g, 0.1).v(0), v(0) + 0.1 * 1.0, kTight);
}

TEST(AwpiController, VaryingIntervalsIntegrateEachIntervalExactly) {
  AwpiController sut(paper_awpi_config(100.0));
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(5);
  const Eigen::VectorXd y = paper_measurement_matrix() * vec2(2.0, -1.0);
  sut.step(y, g, 0.0);
  double t = 0.0;
  for (double h : {0.01, 0.5, 0.003, 0.2, 0.0}) {
    sut.step(y, g, h);
    t += h;
  }
  EXPECT_NEAR(sut.last_result().v(0), 2.0 * t, kTight);
  EXPECT_NEAR(sut.last_result().v(1), -1.0 * t, kTight);
}

TEST(AwpiController, ZeroAntiWindupGainIsAllowed) {
  AwpiConfig c = paper_awpi_config();
  c.gains.anti_windup = Eigen::VectorXd::Zero(2);
  EXPECT_NO_THROW(AwpiController{c});
}

TEST(AwpiController, RankDeficientMeasurementMatrixIsRejectedWithItsRank) {
  AwpiConfig c = paper_awpi_config();
  c.measurement_matrix.col(1) = 2.0 * c.measurement_matrix.col(0);
  try {
    AwpiController sut(c);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("5x2"), std::string::npos) << what;
    EXPECT_NE(what.find("rank 1 < 2"), std::string::npos) << what;
  }
}

TEST(AwpiController, InvalidGainsAndLimitsAreRejectedNamingTheValue) {
  auto message = [](const AwpiConfig& c) {
    try {
      AwpiController sut(c);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  AwpiConfig c = paper_awpi_config();
  c.gains.integral(1) = -1.57;
  EXPECT_NE(message(c).find("integral gain k_i[1] = -1.57"), std::string::npos) << message(c);
  c = paper_awpi_config();
  c.gains.proportional(0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message(c).find("k_p[0] = nan"), std::string::npos) << message(c);
  c = paper_awpi_config();
  c.gains.proportional(0) = 0.0;  // K_a default 1/k_p impossible
  EXPECT_NE(message(c).find("defaults to 1/k_p"), std::string::npos) << message(c);
  c = paper_awpi_config();
  c.saturation_limit(1) = 0.0;
  EXPECT_NE(message(c).find("u_bar[1] = 0"), std::string::npos) << message(c);
  c = paper_awpi_config();
  c.gains.integral = Eigen::VectorXd::Constant(3, 1.0);
  EXPECT_NE(message(c).find("3 entries, expected one per axis (2)"), std::string::npos)
      << message(c);
}

TEST(PseudoInverse, MatchesNormalEquationsAndProjects) {
  // Independent formula: (M^T M)^-1 M^T, fine for this well-conditioned M.
  const Eigen::MatrixXd m = paper_measurement_matrix();
  const PseudoInverse sut = require_full_column_rank(m);
  const Eigen::MatrixXd normal = (m.transpose() * m).inverse() * m.transpose();
  EXPECT_LT((sut.pinv - normal).norm(), 1e-12);
  EXPECT_LT((sut.pinv * m - Eigen::MatrixXd::Identity(2, 2)).norm(), 1e-12);
  EXPECT_LT((sut.projection * sut.projection - sut.projection).norm(), 1e-12);
  EXPECT_EQ(sut.rank, 2);
}


// ---- Degraded mode and bumpless start (issue 9) ----------------------------

namespace degraded {

using Mask = Eigen::Matrix<bool, Eigen::Dynamic, 1>;

struct Loop {
  AwpiController controller{paper_awpi_config()};
  FirstOrderPlant plant{Eigen::VectorXd::Constant(2, 0.2)};
  // One 1 ms step of the closed loop with y = M p + w; returns the command.
  Eigen::VectorXd step(const Eigen::VectorXd& w) {
    const Eigen::VectorXd y = paper_measurement_matrix() * plant.position() + w;
    const auto& r = controller.step(y, Eigen::VectorXd::Zero(5), 1e-3);
    plant.step(r.u, 1e-3);
    return r.u;
  }
};

// The least-squares fit of q on the rows in `used` (Householder QR on the
// sub-matrix): the subset estimate as it was before the residual was kept.
Eigen::VectorXd naive_subset_estimate(const Eigen::VectorXd& q, const Mask& used) {
  const Eigen::MatrixXd m = paper_measurement_matrix();
  Eigen::MatrixXd sub(used.count(), 2);
  Eigen::VectorXd qs(used.count());
  for (Eigen::Index j = 0, k = 0; j < 5; ++j) {
    if (!used(j)) continue;
    sub.row(k) = m.row(j);
    qs(k++) = q(j);
  }
  return sub.householderQr().solve(qs);
}

}  // namespace degraded

TEST(AwpiController, DroppingAnyOneOrTwoFeedsAtConstantDisturbanceMovesNothing) {
  // The paper's 10 w1, which has an insuppressible part (I - Pi) 10 w1 of norm
  // 3.27. Converge with every feed (30 s), then, for each set of one or two
  // feeds dropped that still determines both axes, run 1 s more: xi_hat and u
  // must not move (bound 1e-6). Without the remembered residual they moved by
  // M_S^+ (I - Pi) w and k_p of it (the naive estimate below), up to 4.9 in u.
  degraded::Loop converged;
  const Eigen::VectorXd w = 10.0 * testing::paper_w1();
  for (int k = 0; k < 30'000; ++k) converged.step(w);
  const Eigen::VectorXd u0 = converged.controller.last_result().u;
  const Eigen::VectorXd xi0 = converged.controller.last_result().xi_hat;
  ASSERT_LT(xi0.norm(), 1e-6);  // converged: xi_hat -> 0 (the paper's claim)
  const Eigen::VectorXd q0 = converged.controller.last_result().q_hat;
  int subsets = 0;
  double largest_naive_shift = 0.0;
  for (int a = 0; a < 5; ++a) {
    for (int b = a; b < 5; ++b) {
      degraded::Mask used = degraded::Mask::Constant(5, true);
      used(a) = false;
      used(b) = false;
      degraded::Loop sut = converged;
      if (!sut.controller.use_radiators(used)) continue;  // (a set without rank 2 would be refused)
      ++subsets;
      largest_naive_shift = std::max(largest_naive_shift, degraded::naive_subset_estimate(q0, used).norm());
      double du = 0.0, dxi = 0.0;
      for (int k = 0; k < 1000; ++k) {
        du = std::max(du, (sut.step(w) - u0).cwiseAbs().maxCoeff());
        dxi = std::max(dxi, (sut.controller.last_result().xi_hat - xi0).cwiseAbs().maxCoeff());
      }
      EXPECT_LT(du, 1e-6) << "feeds " << a << "," << b << " dropped";
      EXPECT_LT(dxi, 1e-6) << "feeds " << a << "," << b << " dropped";
    }
  }
  EXPECT_EQ(subsets, 15);  // all 5 single drops and 10 pairs: every pair of rows here has rank 2
  EXPECT_GT(largest_naive_shift, 1.0);  // what the test would have caught
}

TEST(AwpiController, AnUnusedFeedsValueHasNoInfluence) {
  // After the set changes, radiator 1 may read anything: xi_hat is the same.
  AwpiController sut(paper_awpi_config());
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(5);
  Eigen::VectorXd y = paper_measurement_matrix() * vec2(0.5, -0.25) + testing::paper_w1();
  sut.step(y, g, 0.0);
  degraded::Mask used = degraded::Mask::Constant(5, true);
  used(1) = false;
  ASSERT_TRUE(sut.use_radiators(used));
  const Eigen::VectorXd xi = sut.step(y, g, 0.01).xi_hat;
  y(1) = 1e6;
  EXPECT_NEAR((sut.step(y, g, 0.01).xi_hat - xi).norm(), 0.0, kTight);
}

TEST(AwpiController, TrackStartsTheCommandFromTheDrivesPosition) {
  // A controller that starts while the drive is at u_now = [-2.5264, -0.6]:
  // the first command equals u_now; v = -(u_now + k_p xi_hat) / k_i (hand).
  AwpiController sut(paper_awpi_config());
  const Eigen::VectorXd u_now = vec2(-2.5264, -0.6);
  const Eigen::VectorXd y = paper_measurement_matrix() * vec2(0.1, 0.2);  // xi_hat = [0.1, 0.2] exactly
  sut.track(u_now);
  EXPECT_TRUE(sut.tracking());
  const auto& r = sut.step(y, Eigen::VectorXd::Zero(5), 0.01);
  EXPECT_NEAR(r.xi_hat(0), 0.1, kTight);
  EXPECT_NEAR(r.u(0), -2.5264, kTight);
  EXPECT_NEAR(r.u(1), -0.6, kTight);
  EXPECT_NEAR(r.v(0), -(-2.5264 + 0.316 * 0.1) / 1.57, kTight);  // 1.58903
  EXPECT_NEAR(r.v(1), -(-0.6 + 0.316 * 0.2) / 1.57, kTight);     // 0.34191
  EXPECT_EQ(r.interval_s, 0.0);  // nothing integrated on the tracking step
  EXPECT_FALSE(sut.tracking());
  // The next step integrates from there: v' = v + h xi (unsaturated).
  const double v0 = r.v(0);
  const auto& r2 = sut.step(y, Eigen::VectorXd::Zero(5), 0.01);
  EXPECT_NEAR(r2.v(0), v0 + 0.01 * 0.1, kTight);
  EXPECT_NEAR(r2.u(0), -1.57 * (v0 + 0.001) - 0.316 * 0.1, kTight);
}

TEST(AwpiController, TrackWaitsForAStepThatIsNotHeld) {
  AwpiController sut(paper_awpi_config());
  sut.hold();
  sut.track(vec2(1.0, -1.0));
  const Eigen::VectorXd y = Eigen::VectorXd::Zero(5);
  sut.step(y, y, 0.01);
  EXPECT_TRUE(sut.tracking());
  sut.release();
  const auto& r = sut.step(y, y, 0.01);
  EXPECT_NEAR(r.u(0), 1.0, kTight);
  EXPECT_NEAR(r.u(1), -1.0, kTight);
  EXPECT_THROW(sut.track(vec2(std::nan(""), 0.0)), std::invalid_argument);
  EXPECT_THROW(sut.track(Eigen::VectorXd::Zero(3)), std::invalid_argument);
}

}  // namespace
}  // namespace mao::control
