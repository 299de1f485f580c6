// The theory is general in m radiators and n axes (Jikuya & Tamura, JATIS
// 2026): a random full-rank m = 7, n = 3 configuration converges the same way
// as the Nobeyama one. Expected values come from a Householder QR least-
// squares solve, independent of the SVD pseudo-inverse the controller uses.

#include <gtest/gtest.h>

#include <random>

#include "sim/batch_simulator.hpp"

namespace mao::sim {
namespace {

TEST(GeneralConfiguration, SevenRadiatorsThreeAxesConvergeUnsaturatedAndSaturated) {
  constexpr int m = 7, n = 3;
  std::mt19937_64 rng(2026);
  std::uniform_real_distribution<double> entry(-1.0, 1.0), gain(0.5, 2.0), tau(0.05, 0.4);
  control::TelescopeProfile profile;
  profile.name = "random-7x3";
  profile.length_unit = mao::control::LengthUnit::kArbitrary;
  profile.measurement_matrix = Eigen::MatrixXd::NullaryExpr(m, n, [&] { return entry(rng); });
  profile.time_constant_s = Eigen::VectorXd::NullaryExpr(n, [&] { return tau(rng); });
  profile.gains.integral = Eigen::VectorXd::NullaryExpr(n, [&] { return gain(rng); });
  profile.gains.proportional = Eigen::VectorXd::NullaryExpr(n, [&] { return 0.2 * gain(rng); });
  profile.gains.anti_windup = profile.gains.proportional.cwiseInverse();
  profile.homology = std::make_shared<control::ZeroHomology>(m);
  const Eigen::VectorXd w = Eigen::VectorXd::NullaryExpr(m, [&] { return entry(rng); });

  // Independent reference: least squares by Householder QR.
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(profile.measurement_matrix);
  const Eigen::VectorXd pinv_w = qr.solve(w);  // M^+ w
  const Eigen::MatrixXd q1 = qr.householderQ() * Eigen::MatrixXd::Identity(m, n);
  const Eigen::VectorXd residual = w - q1 * (q1.transpose() * w);  // (I - Pi) w
  ASSERT_GT(residual.norm(), 1e-3);  // partly insuppressible, like w1

  scenario::DisturbanceComponent c;
  c.kind = scenario::ComponentKind::kConstant;
  c.start_s = 1.0;
  c.amplitude = 1.0;
  c.direction = w;
  const scenario::Scenario sc("constant", "", 60.0, m, {c}, {{0.0, 0.0}}, Eigen::VectorXd::Zero(m), 1);
  auto final_result = [&sc](const control::TelescopeProfile& p) {
    BatchSimulator sut(p, sc, 0.001);
    const SimulationSample* last = nullptr;
    while (!sut.done()) last = &sut.advance();
    return *last->control;
  };
  // 59 s after the step; the slowest pole of these gains is faster than
  // -0.35 /s, leaving e^-20 of the transient: 1e-6 is the stated tolerance.
  constexpr double kTol = 1e-6;

  // Unsaturated: xi -> 0, q -> (I - Pi) w, u -> -M^+ w.
  profile.saturation_limit = pinv_w.cwiseAbs() * 10.0;
  {
    const auto r = final_result(profile);
    EXPECT_LT(r.xi_hat.cwiseAbs().maxCoeff(), kTol);
    EXPECT_LT((r.q_hat - residual).cwiseAbs().maxCoeff(), kTol);
    EXPECT_LT((r.u + pinv_w).cwiseAbs().maxCoeff(), kTol);
  }

  // Axis 0 saturates (u_bar half its steady-state need), axes 1, 2 do not.
  profile.saturation_limit(0) = 0.5 * std::abs(pinv_w(0));
  const auto r = final_result(profile);

  // Per axis (decoupled in modal coordinates, xi = p + M^+ w):
  // free axes: xi -> 0, u = -(M^+ w)_i; saturated axis 0: u = -sign u_bar,
  // xi_0 = u_0 + (M^+ w)_0, v_0 = -u_0 / k_i (k_a = 1/k_p).
  const double u0 = -std::copysign(profile.saturation_limit(0), pinv_w(0));
  EXPECT_NEAR(r.u(0), u0, kTol);
  EXPECT_EQ(r.saturation(0), u0 > 0 ? 1 : -1);
  EXPECT_NEAR(r.xi_hat(0), u0 + pinv_w(0), kTol);
  EXPECT_NEAR(r.v(0), -u0 / profile.gains.integral(0), kTol);
  for (int i = 1; i < n; ++i) {
    EXPECT_NEAR(r.xi_hat(i), 0.0, kTol) << i;
    EXPECT_NEAR(r.u(i), -pinv_w(i), kTol) << i;
    EXPECT_EQ(r.saturation(i), 0) << i;
  }
  // q = M p + w with p = u at steady state.
  EXPECT_LT((r.q_hat - (profile.measurement_matrix * r.u + w)).cwiseAbs().maxCoeff(), kTol);
}

}  // namespace
}  // namespace mao::sim
