// Unit tests of scenarios: each disturbance kind evaluated against its
// formula, the elevation track, segment boundaries, and the von Karman
// series' variance and spectral shape.

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <limits>

#include "scenario/scenario.hpp"
#include "scenario/von_karman.hpp"

namespace mao::scenario {
namespace {

constexpr double kTight = 1e-12;
constexpr double kInf = std::numeric_limits<double>::infinity();

Eigen::VectorXd dir(double a, double b) {
  Eigen::VectorXd v(2);
  v << a, b;
  return v;
}

Scenario make(std::vector<DisturbanceComponent> c, std::vector<ElevationPoint> el = {{0.0, 0.5}}) {
  return Scenario("test", "", 100.0, 2, std::move(c), std::move(el), Eigen::VectorXd::Zero(2), 1);
}

TEST(Scenario, ConstantSegmentIsActiveOnItsHalfOpenInterval) {
  DisturbanceComponent c;
  c.kind = ComponentKind::kConstant;
  c.start_s = 10.0;
  c.end_s = 20.0;
  c.amplitude = 10.0;
  c.direction = dir(0.5, -1.0);
  const Scenario sut = make({c});
  Eigen::VectorXd w(2);
  sut.disturbance(9.999, w);
  EXPECT_EQ(w.norm(), 0.0);
  sut.disturbance(10.0, w);
  EXPECT_NEAR(w(0), 5.0, kTight);
  EXPECT_NEAR(w(1), -10.0, kTight);
  sut.disturbance(20.0, w);
  EXPECT_EQ(w.norm(), 0.0);
}

TEST(Scenario, RampRisesThenHoldsOrDrops) {
  DisturbanceComponent c;
  c.kind = ComponentKind::kRamp;
  c.start_s = 2.0;
  c.end_s = 6.0;
  c.rate_per_s = 0.5;
  c.direction = dir(1.0, 2.0);
  c.hold_after_end = true;
  Eigen::VectorXd w(2);
  make({c}).disturbance(4.0, w);  // 0.5 * 2 s = 1
  EXPECT_NEAR(w(1), 2.0, kTight);
  make({c}).disturbance(50.0, w);  // held at 0.5 * 4 s = 2
  EXPECT_NEAR(w(0), 2.0, kTight);
  c.hold_after_end = false;
  make({c}).disturbance(50.0, w);
  EXPECT_EQ(w.norm(), 0.0);
}

TEST(Scenario, SineHasItsAmplitudeFrequencyAndPhase) {
  DisturbanceComponent c;
  c.kind = ComponentKind::kSine;
  c.start_s = 1.0;
  c.amplitude = 3.0;
  c.frequency_hz = 0.25;
  c.phase_rad = 0.5;
  c.direction = dir(1.0, 0.0);
  Eigen::VectorXd w(2);
  make({c}).disturbance(3.0, w);  // 3 sin(2 pi 0.25 * 2 + 0.5) = 3 sin(pi + 0.5)
  EXPECT_NEAR(w(0), 3.0 * std::sin(M_PI + 0.5), kTight);
}

TEST(Scenario, ComponentsAdd) {
  DisturbanceComponent a;
  a.kind = ComponentKind::kConstant;
  a.start_s = 0.0;
  a.end_s = kInf;
  a.amplitude = 1.0;
  a.direction = dir(1.0, 1.0);
  DisturbanceComponent b = a;
  b.amplitude = -3.0;
  b.direction = dir(0.0, 1.0);
  Eigen::VectorXd w(2);
  make({a, b}).disturbance(5.0, w);
  EXPECT_NEAR(w(0), 1.0, kTight);
  EXPECT_NEAR(w(1), -2.0, kTight);
}

TEST(Scenario, ElevationInterpolatesLinearlyAndHoldsAtTheEnds) {
  const Scenario sut = make({}, {{10.0, 0.2}, {20.0, 0.6}, {40.0, 0.4}});
  EXPECT_NEAR(sut.elevation_rad(0.0), 0.2, kTight);
  EXPECT_NEAR(sut.elevation_rad(15.0), 0.4, kTight);
  EXPECT_NEAR(sut.elevation_rad(30.0), 0.5, kTight);
  EXPECT_NEAR(sut.elevation_rad(99.0), 0.4, kTight);
}

TEST(Scenario, SegmentBoundariesAreTheDistinctStartAndEndTimes) {
  DisturbanceComponent a;
  a.kind = ComponentKind::kConstant;
  a.start_s = 10.0;
  a.end_s = 20.0;
  a.direction = dir(1.0, 0.0);
  DisturbanceComponent b = a;
  b.start_s = 20.0;
  b.end_s = kInf;
  const auto sut = make({a, b}).segment_boundaries();
  ASSERT_EQ(sut.size(), 4U);
  EXPECT_EQ(sut[0], 0.0);
  EXPECT_EQ(sut[1], 10.0);
  EXPECT_EQ(sut[2], 20.0);
  EXPECT_EQ(sut[3], 100.0);
}

TEST(Scenario, RejectsWrongDirectionSizeAndBadTimes) {
  DisturbanceComponent a;
  a.kind = ComponentKind::kConstant;
  a.start_s = 10.0;
  a.end_s = 20.0;
  a.direction = Eigen::VectorXd::Ones(3);
  EXPECT_THROW(make({a}), std::invalid_argument);
  a.direction = dir(1.0, 0.0);
  a.end_s = 5.0;
  EXPECT_THROW(make({a}), std::invalid_argument);
  EXPECT_THROW(make({}, {{1.0, 0.1}, {1.0, 0.2}}), std::invalid_argument);
}

// Issue 9: amplitude = inf reached w(t) (and mao-sim called the segment
// "converged to 0"); sin(2 pi inf t) is NaN. Every number that enters w(t)
// is refused when not finite, naming the component; an infinite end is not
// (a step that never ends).
TEST(Scenario, RejectsNonFiniteAmplitudeRateFrequencyPhaseDirectionAndNoise) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  DisturbanceComponent good;
  good.kind = ComponentKind::kSine;
  good.start_s = 0.0;
  good.end_s = kInf;
  good.amplitude = 1.0;
  good.frequency_hz = 0.5;
  good.direction = dir(1.0, 0.0);
  EXPECT_NO_THROW(make({good}));
  auto message = [](const DisturbanceComponent& c) -> std::string {
    try {
      make({c});
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  for (const double bad : {kInf, -kInf, nan}) {
    DisturbanceComponent c = good;
    c.amplitude = bad;
    EXPECT_NE(message(c).find("disturbance[0] (sine): amplitude, rate, frequency, phase and direction must be finite"),
              std::string::npos)
        << bad << ": " << message(c);
    c = good;
    c.rate_per_s = bad;
    EXPECT_NE(message(c).find("must be finite"), std::string::npos) << bad;
    c = good;
    c.frequency_hz = bad;
    EXPECT_NE(message(c).find("must be finite"), std::string::npos) << bad;
    c = good;
    c.phase_rad = bad;
    EXPECT_NE(message(c).find("must be finite"), std::string::npos) << bad;
    c = good;
    c.direction = dir(1.0, bad);
    EXPECT_NE(message(c).find("must be finite"), std::string::npos) << bad;
    Eigen::VectorXd sigma = Eigen::VectorXd::Zero(2);
    sigma(1) = bad;
    EXPECT_THROW(Scenario("test", "", 100.0, 2, {good}, {{0.0, 0.5}}, sigma, 1), std::invalid_argument) << bad;
  }
  EXPECT_THROW(Scenario("test", "", 100.0, 2, {good}, {{0.0, 0.5}}, Eigen::VectorXd::Constant(2, -1.0), 1),
               std::invalid_argument);
}

TEST(VonKarman, SeriesHasTheRequestedRmsAndIsReproducible) {
  VonKarmanParameters p;
  p.rms = 0.3;
  p.corner_frequency_hz = 0.5;
  p.sample_interval_s = 0.01;
  p.duration_s = 2000.0;
  p.seed = 3;
  const SampledSeries sut = synthesize_von_karman(p);
  const SampledSeries twin = synthesize_von_karman(p);
  ASSERT_EQ(sut.values(), twin.values());
  double sum = 0.0, sum2 = 0.0;
  for (double v : sut.values()) {
    sum += v;
    sum2 += v * v;
  }
  const double n = static_cast<double>(sut.values().size());
  const double sd = std::sqrt(sum2 / n - (sum / n) * (sum / n));
  // The power of the random-phase sum is rms^2 exactly; the sample variance
  // over 2000 s (1000 corner periods) fluctuates by a few per cent: 10 %.
  EXPECT_NEAR(sd, 0.3, 0.03);
  p.seed = 4;
  EXPECT_NE(synthesize_von_karman(p).values(), sut.values());
}

TEST(VonKarman, SpectrumFallsWithTheMinusFiveThirdsLawAboveTheCorner) {
  // Estimate the power in two octave-wide bands well above f_c by a direct
  // DFT over the bands; the ratio of the band powers of S ~ f^-5/3 between
  // [f, 2f] and [4f, 8f] is 4^(2/3) = 2.52 (integral of f^-5/3 over octaves).
  VonKarmanParameters p;
  p.rms = 1.0;
  p.corner_frequency_hz = 0.05;
  p.sample_interval_s = 0.05;
  p.duration_s = 400.0;
  p.seed = 9;
  const SampledSeries series = synthesize_von_karman(p);
  const auto& x = series.values();
  const double dt = p.sample_interval_s;
  const double duration = dt * static_cast<double>(x.size());
  auto band_power = [&](double f_lo, double f_hi) {
    double power = 0.0;
    for (double f = f_lo; f < f_hi; f += 1.0 / duration) {
      std::complex<double> acc = 0.0;
      std::complex<double> phasor = 1.0;
      const std::complex<double> rotation = std::polar(1.0, -2.0 * M_PI * f * dt);
      for (double value : x) {
        acc += value * phasor;
        phasor *= rotation;
      }
      power += std::norm(acc);
    }
    return power;
  };
  const double ratio = band_power(1.0, 2.0) / band_power(4.0, 8.0);
  // Tolerance: 30 %, for the random phases and band-edge leakage.
  EXPECT_NEAR(ratio, std::pow(4.0, 2.0 / 3.0), 0.3 * std::pow(4.0, 2.0 / 3.0));
}

TEST(VonKarman, RejectsBadParameters) {
  VonKarmanParameters p;
  p.duration_s = 10.0;
  p.corner_frequency_hz = -1.0;
  EXPECT_THROW(synthesize_von_karman(p), std::invalid_argument);
  p.corner_frequency_hz = 1.0;
  p.max_frequency_hz = 1000.0;  // above Nyquist of 0.01 s
  EXPECT_THROW(synthesize_von_karman(p), std::invalid_argument);
}

}  // namespace
}  // namespace mao::scenario
