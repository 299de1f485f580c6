#pragma once
// Seeded random disturbance with a von Karman spectrum.
//
// One-sided power spectral density (the von Karman form used for wind
// turbulence acting on structures):
//
//   S(f) = K / (1 + (f / f_c)^2)^(5/6),   f_c = corner frequency (Hz)
//
// K is chosen so that the variance over [f_min, f_max] is rms^2. The series is
// synthesised once by the random-phase method on log-spaced frequencies,
//   x(t) = sum_k a_k cos(2 pi f_k t + phi_k),  a_k = sqrt(2 S(f_k) df_k),
// phi_k uniform from the seed, sampled on a fixed grid and interpolated
// linearly, so any time can be evaluated and the same seed gives the same
// series on every run.

#include <cstdint>
#include <vector>

namespace mao::scenario {

struct VonKarmanParameters {
  double rms = 0.0;                  // standard deviation, length unit
  double corner_frequency_hz = 0.1;  // f_c
  double min_frequency_hz = 0.0;     // f_min; 0: 1 / duration
  double max_frequency_hz = 0.0;     // f_max; 0: Nyquist of the sample interval
  double sample_interval_s = 0.01;   // grid of the synthesised series
  double duration_s = 0.0;           // length of the series
  std::uint64_t seed = 1;
  int components = 256;              // number of sinusoids
};

// One-sided PSD shape 1 / (1 + (f/f_c)^2)^(5/6) (unnormalised).
double von_karman_shape(double frequency_hz, double corner_frequency_hz) noexcept;

class SampledSeries {
 public:
  SampledSeries() = default;
  SampledSeries(double start_s, double interval_s, std::vector<double> values);
  // Linear interpolation; outside the grid the end values are held.
  double at(double t_s) const noexcept;
  const std::vector<double>& values() const noexcept { return values_; }
  double interval_s() const noexcept { return interval_s_; }

 private:
  double start_s_ = 0.0;
  double interval_s_ = 1.0;
  std::vector<double> values_;
};

// Throws std::invalid_argument naming the bad parameter.
SampledSeries synthesize_von_karman(const VonKarmanParameters& parameters);

}  // namespace mao::scenario
