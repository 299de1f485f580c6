// The real-time contract of the hot path: AwpiController::step() and
// FirstOrderPlant::step() do not allocate. This test is compiled together
// with those sources and EIGEN_RUNTIME_NO_MALLOC, so any Eigen heap
// allocation while allocation is switched off aborts via eigen_assert.

#include <gtest/gtest.h>

#include "control/awpi_controller.hpp"
#include "control/first_order_plant.hpp"

namespace mao::control {
namespace {

TEST(RealTime, StepsDoNotAllocateInAnyMode) {
  AwpiConfig c;
  c.measurement_matrix = Eigen::MatrixXd::Random(5, 2);
  c.gains.integral = Eigen::VectorXd::Constant(2, 1.57);
  c.gains.proportional = Eigen::VectorXd::Constant(2, 0.316);
  c.saturation_limit = Eigen::VectorXd::Constant(2, 0.5);
  AwpiController sut(c);
  c.discretisation = Discretisation::kForwardEuler;
  AwpiController euler(c);
  FirstOrderPlant plant(Eigen::VectorXd::Constant(2, 0.2));
  const Eigen::VectorXd y = Eigen::VectorXd::Random(5) * 10.0;
  const Eigen::VectorXd g = Eigen::VectorXd::Random(5);

  Eigen::internal::set_is_malloc_allowed(false);
  for (int k = 0; k < 100; ++k) {
    const auto& r = sut.step(y, g, 0.01 * (k % 7));
    euler.step(y, g, 0.01);
    plant.step(r.u, 0.001 * (1 + k % 3));
    if (k == 50) sut.hold();
    if (k == 60) sut.release();
  }
  sut.reset();
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_TRUE(sut.last_result().u.allFinite());
}

}  // namespace
}  // namespace mao::control
