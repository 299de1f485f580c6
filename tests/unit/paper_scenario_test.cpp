// The paper's simulation (SPIE 2026, section 3) through the batch simulator,
// with the shipped profile and scenario, checked against values derived
// independently of this code: by hand from the steady-state equations and
// evaluated with numpy (numbers below, 12 digits).
//
// Steady state per axis in modal coordinates: xi = p + M^+ w (M^+ M = I).
// Unsaturated: xi -> 0, p = u = -M^+ w, q -> (I - Pi) w.
// Saturated axis i at u_i = -u_bar: p_i = -u_bar, xi_i = -u_bar + (M^+ w)_i,
// and the anti-windup integrator settles where dv/dt = 0:
// v_i = (xi_i (1 - k_a k_p) - k_a u_i)/(k_a k_i) = u_bar / k_i for k_a = 1/k_p.

#include <gtest/gtest.h>

#include <map>

#include "config/loader.hpp"
#include "sim/batch_simulator.hpp"

namespace mao::sim {
namespace {

struct Recorded {
  double t;
  Eigen::VectorXd q, xi, v, u, p;
  Eigen::VectorXi saturation;
};

// Runs the paper at 1 ms and keeps every sample (90 001 of them).
std::vector<Recorded> run_paper(double anti_windup_gain = -1.0) {
  auto profile = config::load_profile("nobeyama45m-paper");
  if (anti_windup_gain >= 0.0) profile.gains.anti_windup.setConstant(anti_windup_gain);
  const auto scenario = config::load_scenario("paper", profile);
  BatchSimulator sut(profile, scenario, 0.001);
  std::vector<Recorded> out;
  out.reserve(sut.step_count() + 1);
  while (!sut.done()) {
    const auto& s = sut.advance();
    const auto& c = *s.control;
    out.push_back({s.t_s, c.q_hat, c.xi_hat, c.v, c.u, s.p, c.saturation});
  }
  return out;
}

const std::vector<Recorded>& paper_run() {
  static const std::vector<Recorded> run = run_paper();
  return run;
}

const Recorded& at(const std::vector<Recorded>& run, double t) {
  return run.at(static_cast<std::size_t>(std::llround(t / 0.001)));
}

Eigen::VectorXd v5(double a, double b, double c, double d, double e) {
  Eigen::VectorXd v(5);
  v << a, b, c, d, e;
  return v;
}
Eigen::VectorXd v2(double a, double b) {
  Eigen::VectorXd v(2);
  v << a, b;
  return v;
}

// After 10 s the slowest closed-loop pole (-1.565 /s) leaves e^-15.6 ~ 2e-7 of
// a transient of size ~5: 1e-5 absolute is the stated tolerance.
constexpr double kSettled = 1e-5;

void expect_near(const Eigen::VectorXd& actual, const Eigen::VectorXd& expected, double tol,
                 const char* what) {
  ASSERT_EQ(actual.size(), expected.size()) << what;
  EXPECT_LT((actual - expected).cwiseAbs().maxCoeff(), tol)
      << what << ": got [" << actual.transpose() << "], expected [" << expected.transpose() << "]";
}

TEST(PaperScenario, TenW1IsSuppressedUpToItsInsuppressiblePart) {
  const auto& r = at(paper_run(), 19.999);
  expect_near(r.xi, Eigen::VectorXd::Zero(2), kSettled, "xi_hat");
  // (I - Pi) 10 w1 (numpy):
  expect_near(r.q, v5(-0.442888794177, -0.591496344199, -1.039956123742, -0.748415903285, 2.920043876258),
              kSettled, "q");
  expect_near(r.u, v2(-2.526419492061, -0.61348807051), kSettled, "u = -M^+ 10 w1");
  EXPECT_EQ(r.saturation.cwiseAbs().sum(), 0);
}

TEST(PaperScenario, TenW2IsNotFullySuppressedBecauseW2IsNotInImageM) {
  // FACTS / README: w2 as printed has unequal 3rd and 5th entries, but rows 3
  // and 5 of M are equal, so (I - Pi) 10 w2 = [-0.0041, 0.0020, -1.8637,
  // 0.0005, 1.8663] != 0 (numpy). The paper's text says q -> 0 here.
  const auto& r = at(paper_run(), 39.999);
  expect_near(r.xi, Eigen::VectorXd::Zero(2), kSettled, "xi_hat");
  expect_near(r.q, v5(-4.136166871179e-03, 1.993924343110e-03, -1.863738816573, 5.284425105050e-04,
                      1.866261183427),
              kSettled, "q");
  EXPECT_GT(r.q.norm(), 2.6);  // |(I - Pi) 10 w2| = 2.6375
  expect_near(r.u, v2(-2.553664478266, -2.552301971158), kSettled, "u = -M^+ 10 w2");
}

TEST(PaperScenario, TwentyW1SaturatesU1AndTheIntegratorStaysFlat) {
  const auto& run = paper_run();
  // u_1 sits at -u_bar_1 = -4 from about 1 s after the step (the integrator
  // has to build up first) to the segment's end.
  for (double t = 52.0; t < 60.0; t += 0.25) {
    EXPECT_EQ(at(run, t).u(0), -4.0) << "t = " << t;
    EXPECT_EQ(at(run, t).saturation(0), -1) << "t = " << t;
    EXPECT_EQ(at(run, t).saturation(1), 0) << "t = " << t;
  }
  const auto& r = at(run, 59.999);
  // xi_1 = -u_bar + (M^+ 20 w1)_1 = -4 + 5.052838984122; xi_2 -> 0.
  expect_near(r.xi, v2(1.052838984122, 0.0), kSettled, "xi_hat");
  // v_1 = u_bar / k_i = 4 / 1.57; v_2 = (M^+ 20 w1)_2 / k_i = 1.226976141021 / 1.57.
  expect_near(r.v, v2(2.547770700637, 0.781513465618), kSettled, "v");
  expect_near(r.u, v2(-4.0, -1.226976141021), kSettled, "u");
  // q = M p + w with p = [-4, -1.226976141021] (numpy).
  expect_near(r.q, v5(1.177786820524, 0.508919559086, -0.388, 0.195080440914, 7.532), kSettled, "q");
  // Flat: over the second half of the segment v moves by less than the tolerance.
  double v_min = 1e9, v_max = -1e9;
  for (double t = 55.0; t < 60.0; t += 0.001) {
    v_min = std::min(v_min, at(run, t).v(0));
    v_max = std::max(v_max, at(run, t).v(0));
  }
  EXPECT_LT(v_max - v_min, kSettled);
}

TEST(PaperScenario, TwentyW2SaturatesBothAxesWithBoundedIntegrators) {
  // With u_bar = 4 for both axes, 20 w2 (M^+ 20 w2 = [5.107, 5.105]) saturates
  // both: p = [-4, -4], xi = [-4 + 5.107328956532, -4 + 5.104603942315],
  // v = [4/1.57, 4/1.57], q = M p + 20 w2 = [1.876, 0.976, -1.948, 2.588, 5.512].
  const auto& r = at(paper_run(), 79.999);
  expect_near(r.u, v2(-4.0, -4.0), 0.0 + 1e-15, "u");
  expect_near(r.xi, v2(1.107328956532, 1.104603942315), kSettled, "xi_hat");
  expect_near(r.v, v2(2.547770700637, 2.547770700637), kSettled, "v");
  expect_near(r.q, v5(1.876, 0.976, -1.948, 2.588, 5.512), kSettled, "q");
}

TEST(PaperScenario, EverythingReturnsToZeroAfterEachSegmentAndAtTheEnd) {
  const auto& run = paper_run();
  for (double t : {29.999, 49.999, 69.999, 90.0}) {
    const auto& r = at(run, t);
    EXPECT_LT(r.q.cwiseAbs().maxCoeff(), kSettled) << t;
    EXPECT_LT(r.xi.cwiseAbs().maxCoeff(), kSettled) << t;
    EXPECT_LT(r.v.cwiseAbs().maxCoeff(), kSettled) << t;
    EXPECT_LT(r.u.cwiseAbs().maxCoeff(), kSettled) << t;
    EXPECT_LT(r.p.cwiseAbs().maxCoeff(), kSettled) << t;
  }
  // Bounded throughout: the integrator never exceeds its saturated value.
  double v_peak = 0.0;
  for (const auto& r : run) v_peak = std::max(v_peak, r.v.cwiseAbs().maxCoeff());
  EXPECT_LT(v_peak, 4.0 / 1.57 + 1e-9);
}

TEST(PaperScenario, WithoutAntiWindupTheIntegratorWindsUp) {
  // K_a = 0: in saturation dv_1/dt = xi_1 = -4 + 5.052838984122 = 1.0528...
  // once p_1 has reached -4, so v_1 grows linearly at that rate - unbounded -
  // and u_1 stays saturated well after the disturbance has gone.
  const auto windup = run_paper(0.0);
  const double slope = (at(windup, 59.999).v(0) - at(windup, 55.0).v(0)) / 4.999;
  EXPECT_NEAR(slope, 1.052838984122, 1e-4);
  // Linear: the slope over (55, 57.5) equals the one over (57.5, 60).
  const double first = (at(windup, 57.5).v(0) - at(windup, 55.0).v(0)) / 2.5;
  const double second = (at(windup, 59.999).v(0) - at(windup, 57.5).v(0)) / 2.499;
  EXPECT_NEAR(first, second, 1e-4);
  EXPECT_GT(at(windup, 59.999).v(0), 3.0 * 4.0 / 1.57);
  // Recovery: the AWPI leaves saturation at once, the wound-up one does not.
  EXPECT_GT(at(paper_run(), 60.5).u(0), -4.0);
  EXPECT_EQ(at(windup, 61.0).u(0), -4.0);
}

}  // namespace
}  // namespace mao::sim
