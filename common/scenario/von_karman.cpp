#include "scenario/von_karman.hpp"

#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

namespace mao::scenario {

namespace {
constexpr double kTwoPi = 6.28318530717958647692;

void require(bool ok, const char* name, double value, const char* rule) {
  if (ok) return;
  std::ostringstream s;
  s << "von Karman disturbance: " << name << " = " << value << ": " << rule;
  throw std::invalid_argument(s.str());
}
}  // namespace

double von_karman_shape(double frequency_hz, double corner_frequency_hz) noexcept {
  const double x = frequency_hz / corner_frequency_hz;
  return std::pow(1.0 + x * x, -5.0 / 6.0);
}

SampledSeries::SampledSeries(double start_s, double interval_s, std::vector<double> values)
    : start_s_(start_s), interval_s_(interval_s), values_(std::move(values)) {
  if (!(interval_s_ > 0.0) || values_.empty()) {
    throw std::invalid_argument("sampled series needs a positive interval and at least one value");
  }
}

double SampledSeries::at(double t_s) const noexcept {
  if (values_.empty()) return 0.0;
  const double position = (t_s - start_s_) / interval_s_;
  if (!(position > 0.0)) return values_.front();
  const auto last = values_.size() - 1;
  if (position >= static_cast<double>(last)) return values_.back();
  const auto k = static_cast<std::size_t>(position);
  const double s = position - static_cast<double>(k);
  return (1.0 - s) * values_[k] + s * values_[k + 1];
}

SampledSeries synthesize_von_karman(const VonKarmanParameters& p) {
  require(std::isfinite(p.rms) && p.rms >= 0.0, "rms", p.rms, "must be finite and >= 0");
  require(std::isfinite(p.corner_frequency_hz) && p.corner_frequency_hz > 0.0,
          "corner_frequency_hz", p.corner_frequency_hz, "must be finite and > 0");
  require(std::isfinite(p.sample_interval_s) && p.sample_interval_s > 0.0, "sample_interval_s",
          p.sample_interval_s, "must be finite and > 0");
  require(std::isfinite(p.duration_s) && p.duration_s > 0.0, "duration_s", p.duration_s,
          "must be finite and > 0");
  require(p.components >= 2, "components", p.components, "must be >= 2");
  const double f_min = p.min_frequency_hz > 0.0 ? p.min_frequency_hz : 1.0 / p.duration_s;
  const double nyquist = 0.5 / p.sample_interval_s;
  const double f_max = p.max_frequency_hz > 0.0 ? p.max_frequency_hz : nyquist;
  require(f_max > f_min, "max_frequency_hz", f_max, "must exceed the lowest frequency");
  require(f_max <= nyquist * (1.0 + 1e-12), "max_frequency_hz", f_max,
          "must not exceed the Nyquist frequency of sample_interval_s");

  // Log-spaced band centres with their widths; amplitudes from S(f) df.
  const int k_count = p.components;
  const double log_ratio = std::log(f_max / f_min);
  std::vector<double> frequency(k_count), amplitude(k_count), phase(k_count);
  double power = 0.0;
  for (int k = 0; k < k_count; ++k) {
    const double lo = f_min * std::exp(log_ratio * k / k_count);
    const double hi = f_min * std::exp(log_ratio * (k + 1) / k_count);
    frequency[k] = std::sqrt(lo * hi);
    const double band_power = von_karman_shape(frequency[k], p.corner_frequency_hz) * (hi - lo);
    amplitude[k] = std::sqrt(2.0 * band_power);
    power += band_power;
  }
  const double scale = power > 0.0 ? p.rms / std::sqrt(power) : 0.0;
  std::mt19937_64 rng(p.seed);
  std::uniform_real_distribution<double> uniform(0.0, kTwoPi);
  for (int k = 0; k < k_count; ++k) {
    amplitude[k] *= scale;
    phase[k] = uniform(rng);
  }
  const auto samples = static_cast<std::size_t>(std::ceil(p.duration_s / p.sample_interval_s)) + 1;
  std::vector<double> values(samples, 0.0);
  for (int k = 0; k < k_count; ++k) {
    const double omega_dt = kTwoPi * frequency[k] * p.sample_interval_s;
    for (std::size_t j = 0; j < samples; ++j) {
      values[j] += amplitude[k] * std::cos(omega_dt * static_cast<double>(j) + phase[k]);
    }
  }
  return SampledSeries(0.0, p.sample_interval_s, std::move(values));
}

}  // namespace mao::scenario
