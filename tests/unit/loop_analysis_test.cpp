// Unit tests of the loop analysis (common/analysis/loop_analysis.hpp).
// Expected values are worked by hand (numbers in the comments) or computed by
// an independent route (Householder QR, the 2x2 state matrix, a closed-loop
// simulation with the real controller and plant), each with its tolerance.

#include "analysis/loop_analysis.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "control/awpi_controller.hpp"
#include "control/first_order_plant.hpp"
#include "control/telescope_profile.hpp"

namespace {

using mao::analysis::AxisParameters;
using mao::analysis::LoopWarning;
using mao::analysis::WarningKind;
using mao::control::Discretisation;
using mao::control::TelescopeProfile;

constexpr double kPi = std::numbers::pi;

// Paper (SPIE 2026): T_s = 0.2 I, k_i = 1.57, k_p = 0.316, K_a = K_p^-1.
constexpr double kT = 0.2;
constexpr double kKi = 1.57;
constexpr double kKp = 0.316;
constexpr double kKa = 1.0 / kKp;

Eigen::MatrixXd paper_m() {
  Eigen::MatrixXd m(5, 2);
  m << 1.960, -0.259,  //
      1.607, -0.731,   //
      1.607, 0.0,      //
      1.607, 0.731,    //
      1.607, 0.0;
  return m;
}

Eigen::VectorXd paper_w1() {
  Eigen::VectorXd w(5);
  w << 0.435, 0.302, 0.302, 0.376, 0.698;
  return w;
}

Eigen::VectorXd paper_w2() {
  Eigen::VectorXd w(5);
  w << 0.434, 0.224, 0.224, 0.597, 0.597;
  return w;
}

// The paper's profile built by hand (no configuration layer). u_bar = 4 lies in
// the range 2.6 .. 5.0 that reproduces the paper's saturation behaviour.
TelescopeProfile paper_profile(Discretisation discretisation = Discretisation::kExactZoh,
                               double ki = kKi) {
  TelescopeProfile p;
  p.name = "paper-by-hand";
  p.source = "loop_analysis_test";
  p.length_unit = mao::control::LengthUnit::kArbitrary;
  p.axis_names = {"Z", "X"};
  p.radiator_names = {"c", "t", "r", "b", "l"};
  p.measurement_matrix = paper_m();
  p.time_constant_s = Eigen::VectorXd::Constant(2, kT);
  p.gains.integral = Eigen::VectorXd::Constant(2, ki);
  p.gains.proportional = Eigen::VectorXd::Constant(2, kKp);
  p.gains.anti_windup = Eigen::VectorXd::Constant(2, kKa);
  p.saturation_limit = Eigen::VectorXd::Constant(2, 4.0);
  p.travel_limit = Eigen::VectorXd::Constant(2, std::numeric_limits<double>::infinity());
  p.step_min = Eigen::VectorXd::Zero(2);
  p.step_max = Eigen::VectorXd::Constant(2, std::numeric_limits<double>::infinity());
  p.sample_interval_s = 0.5;
  p.discretisation = discretisation;
  return p;
}

AxisParameters paper_axis(double ki = kKi) { return {"Z", kT, ki, kKp, kKa, 4.0}; }

bool has_warning(const std::vector<LoopWarning>& warnings, WarningKind kind, Eigen::Index axis) {
  return std::any_of(warnings.begin(), warnings.end(), [&](const LoopWarning& w) {
    return w.kind == kind && w.axis == axis;
  });
}

const LoopWarning* find_warning(const std::vector<LoopWarning>& warnings, WarningKind kind,
                                Eigen::Index axis) {
  for (const LoopWarning& w : warnings) {
    if (w.kind == kind && w.axis == axis) return &w;
  }
  return nullptr;
}

// Householder QR of M: Pi = Q1 Q1^T with Q1 the first n columns of Q.
Eigen::MatrixXd projection_by_qr(const Eigen::MatrixXd& m) {
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(m);
  const Eigen::MatrixXd q1 = qr.householderQ() * Eigen::MatrixXd::Identity(m.rows(), m.cols());
  return q1 * q1.transpose();
}

}  // namespace

TEST(LoopAnalysis, ContinuousPolesMatchTheQuadraticWorkedByHand) {
  // Arrange
  const AxisParameters axis = paper_axis();

  // Act
  const auto sut = mao::analysis::analyze_continuous(axis);

  // Assert: 0.2 s^2 + 1.316 s + 1.57 = 0,
  //   disc = 1.316^2 - 4 * 0.2 * 1.57 = 1.731856 - 1.256 = 0.475856, sqrt = 0.689823
  //   s = (-1.316 +- 0.689823) / 0.4 = -1.565442, -5.014558  (FACTS: -1.57, -5.01).
  // Tolerance 1e-5: the hand values carry six decimals.
  EXPECT_TRUE(sut.stable);
  EXPECT_NEAR(sut.poles[0].real(), -1.565442, 1e-5);
  EXPECT_NEAR(sut.poles[1].real(), -5.014558, 1e-5);
  EXPECT_EQ(sut.poles[0].imag(), 0.0);
  EXPECT_EQ(sut.poles[1].imag(), 0.0);
}

TEST(LoopAnalysis, ContinuousCrossoverMatchesTheClosedForm) {
  // Arrange
  const AxisParameters axis = paper_axis();
  // |L(jw)| = 1  <=>  T^2 x^2 + (1 - k_p^2) x - k_i^2 = 0, x = w^2:
  //   0.04 x^2 + 0.900144 x - 2.4649 = 0
  //   x = (-0.900144 + sqrt(0.810259 + 0.394384)) / 0.08 = (-0.900144 + 1.097562) / 0.08
  //     = 2.467725,  w_c = 1.570900 rad/s (0.250016 Hz).
  const double q = 1.0 - kKp * kKp;
  const double x = (-q + std::sqrt(q * q + 4.0 * kT * kT * kKi * kKi)) / (2.0 * kT * kT);

  // Act
  const auto sut = mao::analysis::analyze_continuous(axis);

  // Assert: the library uses the cancellation-free form of the same root, so the
  // two agree to rounding (1e-12 relative); the hand value to its 6 decimals.
  EXPECT_NEAR(sut.crossover_rad_s, std::sqrt(x), 1e-12 * std::sqrt(x));
  EXPECT_NEAR(sut.crossover_rad_s, 1.570900, 2e-6);
  EXPECT_NEAR(sut.crossover_hz, sut.crossover_rad_s / (2.0 * kPi), 1e-15);
  EXPECT_NEAR(std::abs(mao::analysis::continuous_loop_gain(axis, sut.crossover_rad_s)), 1.0, 1e-12);
}

TEST(LoopAnalysis, ContinuousPhaseMarginMatchesArgLAtCrossoverAndGainMarginIsInfinite) {
  // Arrange
  const AxisParameters axis = paper_axis();

  // Act
  const auto sut = mao::analysis::analyze_continuous(axis);

  // Assert: arg L(j w_c) = atan2(-k_i / w_c, k_p) - atan(T w_c); at w_c = 1.570900:
  //   k_i / w_c = 0.999427, atan2(-0.999427, 0.316) = -1.264399 rad,
  //   atan(0.314180) = 0.304585 rad, arg L = -1.568984 rad = -89.8962 deg,
  //   PM = 180 - 89.8962 = 90.1038 deg. Tolerance 1e-3 deg (hand rounding).
  const double w = sut.crossover_rad_s;
  const double arg_l = std::atan2(-kKi / w, kKp) - std::atan(kT * w);
  EXPECT_NEAR(sut.phase_margin_deg, 180.0 + arg_l * 180.0 / kPi, 1e-9);
  EXPECT_NEAR(sut.phase_margin_deg, 90.1038, 1e-3);
  // The phase stays in (-180, -90] deg: no phase crossover, infinite gain margin.
  EXPECT_TRUE(std::isinf(sut.gain_margin) && sut.gain_margin > 0.0);
  EXPECT_TRUE(std::isinf(sut.gain_margin_db) && sut.gain_margin_db > 0.0);
}

TEST(LoopAnalysis, DiscreteSpectralRadiusAtHalfSecondMatchesTheStateMatrix) {
  // Arrange: h = 0.5, a = exp(-2.5) = 0.082085, 1 - a = 0.917915.
  //   A = [[a - (1-a) k_p, -(1-a) k_i], [h, 1]] = [[-0.207976, -1.441127], [0.5, 1]]
  //   tr = 0.792024, det = -0.207976 + 0.720563 = 0.512587,
  //   tr^2 - 4 det = 0.627302 - 2.050348 < 0: complex pair, |z| = sqrt(det) = 0.715952
  //   (FACTS: 0.72).
  const double h = 0.5;
  const double a = std::exp(-h / kT);
  Eigen::Matrix2d state;
  state << a - (1.0 - a) * kKp, -(1.0 - a) * kKi,  //
      h, 1.0;
  const Eigen::EigenSolver<Eigen::Matrix2d> eig(state);

  // Act
  const auto sut = mao::analysis::analyze_discrete(paper_axis(), h);

  // Assert
  ASSERT_GT(std::abs(eig.eigenvalues()(0).imag()), 0.1);  // complex pair, as worked above
  EXPECT_NEAR(sut.spectral_radius, std::sqrt(state.determinant()), 1e-12);
  EXPECT_NEAR(sut.spectral_radius, 0.715952, 1e-6);  // hand value, 6 decimals
  EXPECT_NEAR(sut.poly_c, state.determinant(), 1e-12);
  EXPECT_NEAR(sut.poly_b, -state.trace(), 1e-12);
  EXPECT_TRUE(sut.stable);
  // Both poles are eigenvalues of A (to rounding).
  for (const auto& z : sut.z_poles) {
    const double d = std::min(std::abs(z - eig.eigenvalues()(0)), std::abs(z - eig.eigenvalues()(1)));
    EXPECT_LT(d, 1e-12);
  }
  // Equivalent s-poles: exp(s h) = z.
  for (std::size_t j = 0; j < 2; ++j) {
    EXPECT_LT(std::abs(std::exp(sut.s_poles[j] * h) - sut.z_poles[j]), 1e-12);
  }
  // Stable up to c = 1, i.e. h = (1 + k_p) / k_i = 1.316 / 1.57 = 0.838217 s
  // (the other Jury conditions hold for these gains); tolerance 1e-6 s.
  EXPECT_NEAR(sut.stability_limit_s, 0.838217, 1e-6);
}

TEST(LoopAnalysis, SimulatedClosedLoopDecaysAtThePredictedSpectralRadius) {
  // Arrange: the real controller (exact-zoh, u_bar huge: never saturates) and
  // plant on the paper's M, a constant disturbance 10 w2 from t = 0, h = 0.5 s.
  const double h = 0.5;
  mao::control::AwpiConfig config;
  config.measurement_matrix = paper_m();
  config.gains.integral = Eigen::VectorXd::Constant(2, kKi);
  config.gains.proportional = Eigen::VectorXd::Constant(2, kKp);
  config.gains.anti_windup = Eigen::VectorXd::Constant(2, kKa);
  config.saturation_limit = Eigen::VectorXd::Constant(2, 1e9);
  config.discretisation = Discretisation::kExactZoh;
  mao::control::AwpiController controller(config);
  mao::control::FirstOrderPlant plant(Eigen::VectorXd::Constant(2, kT));
  const Eigen::VectorXd w = 10.0 * paper_w2();
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(5);
  const double rho = mao::analysis::analyze_discrete(paper_axis(), h).spectral_radius;

  // Act: record xi_hat of axis Z (column 0) for 90 samples.
  std::vector<double> xi;
  for (int k = 0; k < 90; ++k) {
    const Eigen::VectorXd y = paper_m() * plant.position() + w;
    const auto& r = controller.step(y, g, h);
    ASSERT_EQ(r.status, mao::control::StepStatus::kOk);
    xi.push_back(r.xi_hat(0));
    ASSERT_TRUE(plant.step(r.u, h));
  }

  // Assert 1 (exact): xi_k = A z^k + conj, so the Hankel determinant
  // D_k = xi_{k+1}^2 - xi_k xi_{k+2} = D_0 (z zbar)^k = D_0 rho^(2k). Over 20 steps
  // its 40th root must equal rho to rounding: tolerance 1e-8 (xi_20 ~ 1e-3 xi_0).
  auto hankel = [&](int k) { return xi[k + 1] * xi[k + 1] - xi[k] * xi[k + 2]; };
  const double rho_hankel = std::pow(hankel(22) / hankel(2), 1.0 / 40.0);
  EXPECT_NEAR(rho_hankel, rho, 1e-8);

  // Assert 2 (envelope): the largest |xi| in a 7-sample window (one oscillation
  // is 2 pi / arg z = 6.4 samples) falls as rho^k. Window maxima lie between
  // cos(arg z / 2) = 0.88 and 1 times the envelope, and the envelope changes by
  // rho^6 within a window, so over N = 70 steps the estimate is within a factor
  // rho^(+-6/70) 0.88^(-+1/70) of rho, i.e. 3.5 %: tolerance 0.035 rho. The
  // continuous-time rate exp(-1.565 h) = 0.457 would fail it.
  auto window_max = [&](int k0) {
    double m = 0.0;
    for (int k = k0; k < k0 + 7; ++k) m = std::max(m, std::abs(xi[k]));
    return m;
  };
  const double rho_envelope = std::pow(window_max(80) / window_max(10), 1.0 / 70.0);
  EXPECT_NEAR(rho_envelope, rho, 0.035 * rho);
}

TEST(LoopAnalysis, DiscreteMarginsSatisfyTheirDefinitionsOnTheUnitCircle) {
  // Arrange: an independent evaluation of L(z) = (k_p + k_i h/(z-1)) (1-a)/(z-a).
  const double h = 0.5;
  const double a = std::exp(-h / kT);
  auto loop = [&](double w) {
    const std::complex<double> z = std::polar(1.0, w * h);
    return (kKp + kKi * h / (z - 1.0)) * (1.0 - a) / (z - a);
  };

  // Act
  const auto sut = mao::analysis::analyze_discrete(paper_axis(), h);

  // Assert: one gain crossover below pi/h with |L| = 1 and PM = 180 + arg L
  // there; L real and negative at the phase crossover with GM = 1/|L|.
  // Tolerances: 1e-9 (bisection converges to rounding).
  ASSERT_EQ(sut.gain_crossover_count, 1);
  ASSERT_GT(sut.crossover_rad_s, 0.0);
  ASSERT_LT(sut.crossover_rad_s, kPi / h);
  EXPECT_NEAR(std::abs(loop(sut.crossover_rad_s)), 1.0, 1e-9);
  EXPECT_NEAR(sut.phase_margin_deg, 180.0 + std::arg(loop(sut.crossover_rad_s)) * 180.0 / kPi, 1e-9);
  ASSERT_TRUE(std::isfinite(sut.phase_crossover_rad_s));
  const std::complex<double> l_pc = loop(sut.phase_crossover_rad_s);
  EXPECT_NEAR(l_pc.imag(), 0.0, 1e-9);
  EXPECT_LT(l_pc.real(), 0.0);
  EXPECT_NEAR(sut.gain_margin, 1.0 / std::abs(l_pc), 1e-9);
  EXPECT_NEAR(sut.gain_margin_db, 20.0 * std::log10(sut.gain_margin), 1e-12);
  // Sampling costs phase: less than the continuous 90.1 deg, still positive.
  EXPECT_GT(sut.phase_margin_deg, 0.0);
  EXPECT_LT(sut.phase_margin_deg, 90.0);
  EXPECT_GT(sut.gain_margin, 1.0);
}

TEST(LoopAnalysis, DiscreteLoopApproachesTheContinuousOneForSmallSampleIntervals) {
  // Arrange
  const AxisParameters axis = paper_axis();
  const auto continuous = mao::analysis::analyze_continuous(axis);

  // Act
  const auto sut = mao::analysis::analyze_discrete(axis, 1e-4);

  // Assert: z = exp(s h) + O(h^2): the s-poles ln(z)/h are within 1e-3 rad/s
  // of -1.565 and -5.015; crossover within 1e-4 relative, phase margin within
  // 0.05 deg (the ZOH lag is w_c h / 2 = 0.0045 deg).
  EXPECT_NEAR(sut.s_poles[0].real(), continuous.poles[0].real(), 1e-3);
  EXPECT_NEAR(sut.s_poles[1].real(), continuous.poles[1].real(), 1e-3);
  EXPECT_NEAR(sut.crossover_rad_s, continuous.crossover_rad_s, 1e-4 * continuous.crossover_rad_s);
  EXPECT_NEAR(sut.phase_margin_deg, continuous.phase_margin_deg, 0.05);
}

TEST(LoopAnalysis, ForwardEulerAntiWindupFactorAtHalfSecondIsUnstableAndWarned) {
  // Arrange: h k_i k_a = 0.5 * 1.57 / 0.316 = 2.484177; |1 - 2.484177| = 1.484177
  // (FACTS: 1.48); limit 2 / (k_i k_a) = 2 * 0.316 / 1.57 = 0.402548 s.
  const TelescopeProfile profile = paper_profile(Discretisation::kForwardEuler);

  // Act
  const auto sut = mao::analysis::analyze_anti_windup(paper_axis(), 0.5);
  const auto warnings = mao::analysis::loop_warnings(profile, 0.5);

  // Assert: tolerance 1e-6 on the 6-decimal hand values.
  EXPECT_NEAR(sut.forward_euler_factor, 1.484177, 1e-6);
  EXPECT_FALSE(sut.forward_euler_stable);
  EXPECT_NEAR(sut.forward_euler_limit_s, 0.402548, 1e-6);
  EXPECT_NEAR(sut.exact_zoh_factor, std::exp(-2.484177), 1e-6);
  EXPECT_TRUE(sut.exact_zoh_stable);
  for (Eigen::Index axis = 0; axis < 2; ++axis) {
    const LoopWarning* w = find_warning(warnings, WarningKind::kAntiWindupUnstable, axis);
    ASSERT_NE(w, nullptr) << "axis " << axis;
    EXPECT_NE(w->message.find(axis == 0 ? "axis Z" : "axis X"), std::string::npos) << w->message;
    EXPECT_NE(w->message.find("1.48"), std::string::npos) << w->message;
    EXPECT_NE(w->message.find("h = 0.5 s"), std::string::npos) << w->message;
    EXPECT_NE(w->message.find("0.403"), std::string::npos) << w->message;
  }
  // The unsaturated loop itself is fine at 0.5 s.
  EXPECT_FALSE(has_warning(warnings, WarningKind::kDiscreteLoopUnstable, 0));
  // Just below the limit the forward-Euler loop is stable: no warning.
  EXPECT_TRUE(mao::analysis::loop_warnings(profile, 0.40).empty());
}

TEST(LoopAnalysis, ExactZohAtHalfSecondHasNoLoopOrAntiWindupWarning) {
  // Arrange
  const TelescopeProfile profile = paper_profile(Discretisation::kExactZoh);

  // Act
  const auto sut = mao::analysis::analyze_loop(profile, 0.5);

  // Assert: rho = 0.716 < 1 and exp(-2.484) = 0.083 < 1: neither the
  // unsaturated nor the anti-windup loop is flagged; only the informational
  // note that forward Euler would diverge at this h remains.
  for (Eigen::Index axis = 0; axis < 2; ++axis) {
    EXPECT_FALSE(has_warning(sut.warnings, WarningKind::kDiscreteLoopUnstable, axis));
    EXPECT_FALSE(has_warning(sut.warnings, WarningKind::kAntiWindupUnstable, axis));
    EXPECT_FALSE(has_warning(sut.warnings, WarningKind::kNoAntiWindup, axis));
    const LoopWarning* w =
        find_warning(sut.warnings, WarningKind::kForwardEulerAntiWindupUnstable, axis);
    ASSERT_NE(w, nullptr);
    EXPECT_NE(w->message.find("1.48"), std::string::npos) << w->message;
  }
  EXPECT_EQ(sut.warnings.size(), 2u);
  EXPECT_EQ(sut.discretisation, Discretisation::kExactZoh);
  // Below the forward-Euler limit nothing at all is reported.
  EXPECT_TRUE(mao::analysis::loop_warnings(profile, 0.1).empty());
}

TEST(LoopAnalysis, HighIntegralGainMakesTheDiscreteLoopUnstableAndWarned) {
  // Arrange: k_i = 20 at h = 0.5: c = 0.082085 - 0.290061 + 0.917915 * 20 * 0.5
  //   = 8.971174 > 1, so |z_1 z_2| > 1 and rho > 1 (rho = sqrt(c) = 2.995 if complex).
  const TelescopeProfile profile = paper_profile(Discretisation::kExactZoh, 20.0);

  // Act
  const auto sut = mao::analysis::analyze_loop(profile, 0.5);

  // Assert
  for (Eigen::Index axis = 0; axis < 2; ++axis) {
    const auto& d = sut.axes[static_cast<std::size_t>(axis)].discrete;
    EXPECT_NEAR(d.poly_c, 8.971174, 1e-5);
    EXPECT_GT(d.spectral_radius, 1.0);
    EXPECT_FALSE(d.stable);
    EXPECT_LT(d.stability_limit_s, 0.5);
    // The continuous loop is stable for any positive gains.
    EXPECT_TRUE(sut.axes[static_cast<std::size_t>(axis)].continuous.stable);
    const LoopWarning* w = find_warning(sut.warnings, WarningKind::kDiscreteLoopUnstable, axis);
    ASSERT_NE(w, nullptr);
    EXPECT_NE(w->message.find("spectral radius"), std::string::npos) << w->message;
    EXPECT_NE(w->message.find("h = 0.5 s"), std::string::npos) << w->message;
  }
}

TEST(LoopAnalysis, NoAntiWindupGainIsWarned) {
  // Arrange
  TelescopeProfile profile = paper_profile();
  profile.gains.anti_windup = Eigen::VectorXd::Zero(2);

  // Act
  const auto sut = mao::analysis::loop_warnings(profile, 0.5);

  // Assert
  EXPECT_TRUE(has_warning(sut, WarningKind::kNoAntiWindup, 0));
  EXPECT_TRUE(has_warning(sut, WarningKind::kNoAntiWindup, 1));
}

TEST(LoopAnalysis, DisturbanceSplitOfW2MatchesFacts) {
  // Arrange: rows 3 and 5 of M are equal, so Image(M) has equal 3rd and 5th
  // entries and w2 (0.224 vs 0.597 there) is not in it.
  const TelescopeProfile profile = paper_profile();
  const Eigen::VectorXd w = paper_w2();

  // Act
  const auto sut = mao::analysis::split_disturbance(profile, w);

  // Assert: FACTS (numpy, 3 decimals): (I - Pi) w2 ~ [0, 0, -0.186, 0, 0.187],
  // norm 0.264, cosine 0.965; tolerance 1e-3 (rounding 5e-4 plus margin).
  Eigen::VectorXd expected(5);
  expected << 0.0, 0.0, -0.186, 0.0, 0.187;
  for (Eigen::Index i = 0; i < 5; ++i) EXPECT_NEAR(sut.insuppressible(i), expected(i), 1e-3) << i;
  EXPECT_NEAR(sut.insuppressible_norm, 0.264, 1e-3);
  EXPECT_NEAR(sut.cosine, 0.965, 1e-3);
  // Pi w + (I - Pi) w = w; the parts are orthogonal; cos = |Pi w| / |w|.
  EXPECT_LT((sut.suppressible + sut.insuppressible - w).norm(), 1e-15);
  EXPECT_NEAR(sut.suppressible.dot(sut.insuppressible), 0.0, 1e-14);
  EXPECT_NEAR(sut.cosine, sut.suppressible_norm / w.norm(), 1e-15);
  // The suppressible part has equal 3rd and 5th entries.
  EXPECT_NEAR(sut.suppressible(2), sut.suppressible(4), 1e-14);
}

TEST(LoopAnalysis, DisturbanceSplitOfW1MatchesFactsAndItsSteadyStateCommand) {
  // Arrange
  const TelescopeProfile profile = paper_profile();  // u_bar = 4 on both axes

  // Act
  const auto sut = mao::analysis::split_disturbance(profile, paper_w1());
  const auto ten = mao::analysis::split_disturbance(profile, 10.0 * paper_w1());
  const auto twenty = mao::analysis::split_disturbance(profile, 20.0 * paper_w1());

  // Assert: FACTS: residual norm 0.327, cosine 0.945 (tolerance 1e-3);
  // u = -M^+ (10 w1) = [-2.526, -0.613], -M^+ (20 w1) = [-5.053, -1.227]
  // (tolerance 1e-3): 10 w1 stays inside u_bar = 4, 20 w1 saturates Z only.
  EXPECT_NEAR(sut.insuppressible_norm, 0.327, 1e-3);
  EXPECT_NEAR(sut.cosine, 0.945, 1e-3);
  EXPECT_NEAR(ten.steady_state_command(0), -2.526, 1e-3);
  EXPECT_NEAR(ten.steady_state_command(1), -0.613, 1e-3);
  EXPECT_EQ(ten.saturates, (std::vector<bool>{false, false}));
  EXPECT_NEAR(twenty.steady_state_command(0), -5.053, 1e-3);
  EXPECT_NEAR(twenty.steady_state_command(1), -1.227, 1e-3);
  EXPECT_EQ(twenty.saturates, (std::vector<bool>{true, false}));
}

TEST(LoopAnalysis, ProjectionMatchesHouseholderQr) {
  // Arrange
  const TelescopeProfile profile = paper_profile();
  const Eigen::MatrixXd pi_qr = projection_by_qr(paper_m());

  // Act
  const auto sut = mao::analysis::analyze_loop(profile, 0.5);
  const auto split1 = mao::analysis::split_disturbance(profile, paper_w1());
  const auto split2 = mao::analysis::split_disturbance(profile, paper_w2());

  // Assert: two independent factorisations (SVD in the library, QR here) agree
  // to 1e-12; Pi is symmetric and idempotent.
  EXPECT_LT((sut.pseudo_inverse.projection - pi_qr).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((split1.suppressible - pi_qr * paper_w1()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((split2.suppressible - pi_qr * paper_w2()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((pi_qr * pi_qr - pi_qr).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(LoopAnalysis, SensitivityTendsToOneAtHighAndToOmegaOverKiAtLowFrequency) {
  // Arrange
  const TelescopeProfile profile = paper_profile();
  const double h = 0.5;
  const Eigen::VectorXd f = mao::analysis::log_frequency_grid(1e-5, 1e4, 181);

  // Act
  const auto sut = mao::analysis::sensitivity_curve(profile, h, f);

  // Assert
  ASSERT_EQ(sut.continuous.rows(), 181);
  ASSERT_EQ(sut.continuous.cols(), 2);
  EXPECT_NEAR(sut.nyquist_hz, 1.0, 1e-15);
  EXPECT_DOUBLE_EQ(sut.frequency_hz(0), 1e-5);
  EXPECT_DOUBLE_EQ(sut.frequency_hz(180), 1e4);
  // High frequency: S = 1 - L/(1+L), |L| ~ k_p / (T w) = 0.316 / (0.2 * 6.3e4) = 2.5e-5
  // at 10 kHz: |S| within 1e-4 of 1.
  EXPECT_NEAR(sut.continuous(180, 0), 1.0, 1e-4);
  // Low frequency: S(jw) = jw / k_i (1 + O(w)); at 1e-5 Hz, w = 6.28e-5 rad/s and
  // the relative error is about (1 + k_p)/k_i w = 5e-5: tolerance 1e-4 relative.
  const double w0 = sut.omega_rad_s(0);
  EXPECT_NEAR(sut.continuous(0, 0), w0 / kKi, 1e-4 * w0 / kKi);
  // The discrete loop has the same integrator: |S| ~ w / k_i too (same tolerance).
  EXPECT_NEAR(sut.discrete(0, 0), w0 / kKi, 1e-4 * w0 / kKi);
  // Discrete values exist up to the Nyquist frequency (1 Hz; the grid has a
  // point there, 1 + 2e-16 after rounding) and are NaN above it.
  for (Eigen::Index k = 0; k < f.size(); ++k) {
    EXPECT_EQ(std::isnan(sut.discrete(k, 1)), f(k) > 1.0 + 1e-9) << f(k);
  }
  // |S| = 1/|1 + L| for the discrete loop, from an independent L(z) (1e-12).
  const double a = std::exp(-h / kT);
  for (Eigen::Index k = 0; k < f.size() && f(k) < 1.0; k += 10) {
    const std::complex<double> z = std::polar(1.0, sut.omega_rad_s(k) * h);
    const std::complex<double> l = (kKp + kKi * h / (z - 1.0)) * (1.0 - a) / (z - a);
    EXPECT_NEAR(sut.discrete(k, 0), 1.0 / std::abs(1.0 + l), 1e-9 * sut.discrete(k, 0)) << f(k);
  }
}

TEST(LoopAnalysis, BadInputsThrow) {
  // Arrange
  const TelescopeProfile profile = paper_profile();
  const AxisParameters axis = paper_axis();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  // Act / Assert: non-positive or non-finite h.
  for (const double h : {0.0, -0.5, nan, inf}) {
    EXPECT_THROW(mao::analysis::analyze_discrete(axis, h), std::invalid_argument) << h;
    EXPECT_THROW(mao::analysis::analyze_anti_windup(axis, h), std::invalid_argument) << h;
    EXPECT_THROW(mao::analysis::analyze_loop(profile, h), std::invalid_argument) << h;
    EXPECT_THROW(mao::analysis::loop_warnings(profile, h), std::invalid_argument) << h;
  }
  // The message names the bad value.
  try {
    mao::analysis::analyze_discrete(axis, -0.5);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("h = -0.5"), std::string::npos) << e.what();
  }
  // Disturbance of the wrong size or with a NaN.
  EXPECT_THROW(mao::analysis::split_disturbance(profile, Eigen::VectorXd::Ones(4)),
               std::invalid_argument);
  Eigen::VectorXd w = paper_w1();
  w(2) = nan;
  EXPECT_THROW(mao::analysis::split_disturbance(profile, w), std::invalid_argument);
  // Bad axis parameters and frequencies.
  AxisParameters bad = axis;
  bad.time_constant_s = 0.0;
  EXPECT_THROW(mao::analysis::analyze_continuous(bad), std::invalid_argument);
  bad = axis;
  bad.integral_gain = nan;
  EXPECT_THROW(mao::analysis::analyze_continuous(bad), std::invalid_argument);
  EXPECT_THROW(mao::analysis::discrete_loop_gain(axis, 0.5, 3.0 * kPi), std::invalid_argument);
  EXPECT_THROW(mao::analysis::continuous_sensitivity(axis, 0.0), std::invalid_argument);
  EXPECT_THROW(mao::analysis::log_frequency_grid(1.0, 0.5, 10), std::invalid_argument);
  EXPECT_THROW(mao::analysis::log_frequency_grid(0.0, 1.0, 10), std::invalid_argument);
  EXPECT_THROW(mao::analysis::log_frequency_grid(1e-3, 1.0, 1), std::invalid_argument);
  EXPECT_THROW(mao::analysis::sensitivity_curve(profile, 0.5, Eigen::VectorXd::Constant(3, nan)),
               std::invalid_argument);
  // A profile whose sizes do not match M.
  TelescopeProfile wrong = profile;
  wrong.time_constant_s = Eigen::VectorXd::Constant(3, kT);
  EXPECT_THROW(mao::analysis::analyze_loop(wrong, 0.5), std::invalid_argument);
}
