#pragma once
// A scenario: what the world does to the telescope over time - the disturbance
// w(t) (m radiators), the elevation trajectory gamma(t) and the measurement
// noise. The batch simulator and the scenario player evaluate the same object.
//
// w(t) is the sum of its components, each a scalar time function times a
// direction vector (m), active on [start_s, end_s):
//   constant  amplitude                                  (piecewise-constant segment; a step when
//                                                          end_s is infinite)
//   ramp      rate_per_s (t - start_s); after end_s holds the end value if hold_after_end
//   sine      amplitude sin(2 pi f (t - start_s) + phase)
//   von Karman  a seeded random series per radiator (independent) or along a direction
// Elevation is piecewise linear through (t, gamma) points, held outside them.
// Faults ([[fault]] entries, fault.hpp) are carried with the scenario; the
// scenario itself does not apply them (fault_injector.hpp does).

#include <Eigen/Dense>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "scenario/fault.hpp"
#include "scenario/von_karman.hpp"

namespace mao::scenario {

enum class ComponentKind : std::uint8_t { kConstant, kRamp, kSine, kVonKarman };

const char* to_string(ComponentKind kind) noexcept;

struct DisturbanceComponent {
  ComponentKind kind = ComponentKind::kConstant;
  std::string label;  // e.g. "10 w1" for summaries
  double start_s = 0.0;
  double end_s = std::numeric_limits<double>::infinity();
  Eigen::VectorXd direction;   // m; for von Karman per radiator: the rms scale of each radiator
  double amplitude = 0.0;      // constant, sine
  double rate_per_s = 0.0;     // ramp
  bool hold_after_end = false; // ramp
  double frequency_hz = 0.0;   // sine
  double phase_rad = 0.0;      // sine
  // von Karman: one unit-rms series shared along `direction`, or one per radiator.
  std::vector<SampledSeries> series;
};

struct ElevationPoint {
  double t_s;
  double elevation_rad;
};

class Scenario {
 public:
  Scenario() = default;
  // Validates sizes, times (finite; an end may be +inf) and that every
  // amplitude, rate, frequency, phase, direction and noise sigma is finite;
  // throws std::invalid_argument. (The loader also bounds their magnitude.)
  Scenario(std::string name, std::string description, double duration_s, Eigen::Index radiators,
           std::vector<DisturbanceComponent> components, std::vector<ElevationPoint> elevation,
           Eigen::VectorXd noise_sigma, std::uint64_t noise_seed, std::vector<Fault> faults = {});

  // w(t) into w (size radiator_count()). No allocation.
  void disturbance(double t_s, Eigen::Ref<Eigen::VectorXd> w) const noexcept;
  double elevation_rad(double t_s) const noexcept;

  // Sorted distinct times in [0, duration] where a component starts or ends,
  // with 0 and the duration: the segments the simulator summarises.
  std::vector<double> segment_boundaries() const;

  const std::string& name() const noexcept { return name_; }
  const std::string& description() const noexcept { return description_; }
  double duration_s() const noexcept { return duration_s_; }
  Eigen::Index radiator_count() const noexcept { return m_; }
  const std::vector<DisturbanceComponent>& components() const noexcept { return components_; }
  const std::vector<ElevationPoint>& elevation_track() const noexcept { return elevation_; }
  const Eigen::VectorXd& noise_sigma() const noexcept { return noise_sigma_; }
  std::uint64_t noise_seed() const noexcept { return noise_seed_; }
  const std::vector<Fault>& faults() const noexcept { return faults_; }

 private:
  std::string name_;
  std::string description_;
  double duration_s_ = 0.0;
  Eigen::Index m_ = 0;
  std::vector<DisturbanceComponent> components_;
  std::vector<ElevationPoint> elevation_;
  Eigen::VectorXd noise_sigma_;
  std::uint64_t noise_seed_ = 0;
  std::vector<Fault> faults_;
};

}  // namespace mao::scenario
