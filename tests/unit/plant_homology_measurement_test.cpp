// Unit tests of the plant (exact ZOH), the homology models and the
// measurement model, against closed-form values.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "control/first_order_plant.hpp"
#include "control/homology.hpp"
#include "control/measurement_model.hpp"
#include "test_profiles.hpp"

namespace mao::control {
namespace {

constexpr double kTight = 1e-12;

TEST(FirstOrderPlant, StepResponseIsTheExactExponential) {
  // T dp/dt + p = u, p(0) = 0, u = 1: p(t) = 1 - exp(-t/T) whatever the steps.
  Eigen::VectorXd t_s(2);
  t_s << 0.2, 1.5;
  FirstOrderPlant sut(t_s);
  const Eigen::VectorXd u = Eigen::VectorXd::Ones(2);
  double t = 0.0;
  for (double h : {0.001, 0.3, 0.05, 1.0, 0.123}) {
    ASSERT_TRUE(sut.step(u, h));
    t += h;
  }
  EXPECT_NEAR(sut.position()(0), 1.0 - std::exp(-t / 0.2), kTight);
  EXPECT_NEAR(sut.position()(1), 1.0 - std::exp(-t / 1.5), kTight);
}

TEST(FirstOrderPlant, BadCommandLeavesPositionUnchanged) {
  FirstOrderPlant sut(Eigen::VectorXd::Constant(2, 0.2));
  sut.step(Eigen::VectorXd::Ones(2), 0.1);
  const Eigen::VectorXd before = sut.position();
  Eigen::VectorXd bad = Eigen::VectorXd::Ones(2);
  bad(1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(sut.step(bad, 0.1));
  EXPECT_FALSE(sut.step(Eigen::VectorXd::Ones(3), 0.1));
  EXPECT_FALSE(sut.step(Eigen::VectorXd::Ones(2), -1.0));
  EXPECT_EQ(sut.position(), before);
}

TEST(FirstOrderPlant, RejectsNonPositiveTimeConstant) {
  Eigen::VectorXd t_s(2);
  t_s << 0.2, 0.0;
  EXPECT_THROW(FirstOrderPlant{t_s}, std::invalid_argument);
}

TEST(Homology, SineModelMatchesTheFeedModelFormula) {
  // Feed c of the 2024 model: A = 0.052957 m, B = 37.508 deg, C = -0.011955 m.
  // At el = 60 deg: 0.052957 sin(22.492 deg) - 0.011955 = 0.0083039 m
  // (sin 22.492 deg = 0.382554 to six digits).
  Eigen::VectorXd a(1), b(1), c(1);
  a << 0.052957;
  b << deg_to_rad(37.508);
  c << -0.011955;
  SineHomology sut(a, b, c);
  Eigen::VectorXd g(1);
  ASSERT_TRUE(sut.evaluate(deg_to_rad(60.0), g));
  EXPECT_NEAR(g(0), 0.052957 * 0.382554 - 0.011955, 1e-7);  // 6-digit sine
}

TEST(Homology, SineModelRelativeToCalibrationElevationIsZeroThere) {
  Eigen::VectorXd a(2), b(2), c(2);
  a << 1.0, 2.0;
  b << 0.1, -0.3;
  c << 0.5, -1.0;
  SineHomology sut(a, b, c, deg_to_rad(45.0));
  Eigen::VectorXd g(2);
  sut.evaluate(deg_to_rad(45.0), g);
  EXPECT_NEAR(g.norm(), 0.0, kTight);
  sut.evaluate(deg_to_rad(90.0), g);
  // g_1(90) - g_1(45) = sin(pi/2 - 0.1) - sin(pi/4 - 0.1).
  EXPECT_NEAR(g(0), std::sin(kPi / 2 - 0.1) - std::sin(kPi / 4 - 0.1), kTight);
}

TEST(Homology, TableInterpolatesLinearlyAndHoldsOutsideItsRange) {
  Eigen::VectorXd el(3);
  el << deg_to_rad(20.0), deg_to_rad(50.0), deg_to_rad(80.0);
  Eigen::MatrixXd values(2, 3);
  values << 0.0, 3.0, 9.0,  //
      1.0, 1.0, -2.0;
  TabulatedHomology sut(el, values);
  Eigen::VectorXd g(2);
  ASSERT_TRUE(sut.evaluate(deg_to_rad(30.0), g));  // a third of the way to 50
  EXPECT_NEAR(g(0), 1.0, kTight);
  EXPECT_NEAR(g(1), 1.0, kTight);
  ASSERT_TRUE(sut.evaluate(deg_to_rad(70.0), g));  // two thirds of the way to 80
  EXPECT_NEAR(g(0), 7.0, kTight);
  EXPECT_NEAR(g(1), -1.0, kTight);
  EXPECT_FALSE(sut.evaluate(deg_to_rad(85.0), g));  // out of range: end value, flagged
  EXPECT_NEAR(g(0), 9.0, kTight);
  EXPECT_FALSE(sut.evaluate(deg_to_rad(10.0), g));
  EXPECT_NEAR(g(1), 1.0, kTight);
}

TEST(Homology, TableRejectsUnsortedElevations) {
  Eigen::VectorXd el(2);
  el << 0.5, 0.5;
  EXPECT_THROW(TabulatedHomology(el, Eigen::MatrixXd::Zero(1, 2)), std::invalid_argument);
}

TEST(Homology, ZeroModelIsZero) {
  ZeroHomology sut(5);
  Eigen::VectorXd g = Eigen::VectorXd::Ones(5);
  EXPECT_TRUE(sut.evaluate(1.0, g));
  EXPECT_EQ(g.norm(), 0.0);
}

TEST(MeasurementModel, NoiselessMeasurementIsMpPlusGPlusW) {
  const Eigen::MatrixXd m = testing::paper_measurement_matrix();
  auto homology = std::make_shared<SineHomology>(Eigen::VectorXd::Ones(5), Eigen::VectorXd::Zero(5),
                                                 Eigen::VectorXd::Zero(5));
  MeasurementModel sut(m, homology, Eigen::VectorXd::Zero(5), 1);
  Eigen::VectorXd p(2);
  p << 0.3, -0.2;
  const Eigen::VectorXd w = testing::paper_w1();
  Eigen::VectorXd y(5), g(5);
  sut.measure(p, kPi / 6, w, y, g);  // sin(30 deg) = 0.5
  EXPECT_NEAR((g - Eigen::VectorXd::Constant(5, 0.5)).norm(), 0.0, kTight);
  EXPECT_NEAR((y - (m * p + g + w)).norm(), 0.0, kTight);
}

TEST(MeasurementModel, NoiseHasTheStatedSigmaAndIsReproducible) {
  const Eigen::MatrixXd m = testing::paper_measurement_matrix();
  Eigen::VectorXd sigma(5);
  sigma << 0.0, 1.0, 2.0, 0.5, 0.008;
  auto zero = std::make_shared<ZeroHomology>(5);
  MeasurementModel sut(m, zero, sigma, 42);
  MeasurementModel twin(m, zero, sigma, 42);
  const int n = 40000;
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(5), sum2 = Eigen::VectorXd::Zero(5);
  Eigen::VectorXd y(5), y_twin(5), g(5);
  const Eigen::VectorXd p = Eigen::VectorXd::Zero(2), w = Eigen::VectorXd::Zero(5);
  for (int k = 0; k < n; ++k) {
    sut.measure(p, 0.0, w, y, g);
    twin.measure(p, 0.0, w, y_twin, g);
    ASSERT_EQ(y, y_twin);
    sum += y;
    sum2 += y.cwiseProduct(y);
  }
  for (int i = 0; i < 5; ++i) {
    const double mean = sum(i) / n;
    const double sd = std::sqrt(sum2(i) / n - mean * mean);
    // Sample sd of n Gaussian draws: relative standard error 1/sqrt(2n) = 0.35 %;
    // 2 % is more than five standard errors.
    EXPECT_NEAR(sd, sigma(i), 0.02 * sigma(i) + 1e-15) << i;
    EXPECT_NEAR(mean, 0.0, 5.0 * sigma(i) / std::sqrt(n) + 1e-15) << i;
  }
}

TEST(MeasurementModel, RejectsNegativeSigma) {
  Eigen::VectorXd sigma = Eigen::VectorXd::Zero(5);
  sigma(3) = -0.1;
  EXPECT_THROW(MeasurementModel(testing::paper_measurement_matrix(),
                                std::make_shared<ZeroHomology>(5), sigma, 1),
               std::invalid_argument);
}

}  // namespace
}  // namespace mao::control
