#include "correlator/epl_estimator.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "correlator/utc_time.hpp"
#include "correlator/vdif.hpp"

namespace mao::correlator {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

double wrap(double phase) noexcept { return std::remainder(phase, kTwoPi); }  // [-pi, pi]

[[noreturn]] void bad(const std::string& what) { throw std::invalid_argument("EPL estimator: " + what); }

}  // namespace

const char* to_string(EplStatus s) noexcept {
  switch (s) {
    case EplStatus::kOk: return "ok";
    case EplStatus::kTooFewSpectra: return "too few spectra";
    case EplStatus::kNoCalibration: return "no calibration yet";
    case EplStatus::kResidualTooHigh: return "fit residual above bound";
  }
  return "unknown";
}

PhaseFit fit_epl(const std::complex<double>* z, const double* f_hz, std::size_t n) noexcept {
  PhaseFit fit;
  if (n < 3) return fit;
  // a. Coarse slope (rad/Hz) from neighbouring unit phasors, then a line on the residuals.
  std::complex<double> lag{0.0, 0.0};
  double f_mean = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    f_mean += f_hz[i];
    if (i > 0) {
      const double a = std::abs(z[i]), b = std::abs(z[i - 1]);
      if (a > 0.0 && b > 0.0) lag += (z[i] / a) * std::conj(z[i - 1] / b);
    }
  }
  f_mean /= static_cast<double>(n);
  const double df = (f_hz[n - 1] - f_hz[0]) / static_cast<double>(n - 1);
  double slope = std::arg(lag) / df;
  std::complex<double> centre{0.0, 0.0};
  for (std::size_t i = 0; i < n; ++i) {
    const double a = std::abs(z[i]);
    if (a > 0.0) centre += (z[i] / a) * std::polar(1.0, -slope * (f_hz[i] - f_mean));
  }
  double phase0 = std::arg(centre);  // phase at f_mean, modulo 2 pi
  double sxy = 0.0, sxx = 0.0, sy = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = f_hz[i] - f_mean;
    const double r = wrap(std::arg(z[i]) - phase0 - slope * x);
    sxy += x * r;
    sxx += x * x;
    sy += r;
  }
  slope += sxy / sxx;
  phase0 += sy / static_cast<double>(n);
  fit.slope_epl_m = slope * kSpeedOfLight / kTwoPi;
  // b. Cycle count at the band centre that matches the slope.
  const double cycles = std::round((slope * f_mean - phase0) / kTwoPi);
  const double epl1 = (phase0 + kTwoPi * cycles) * kSpeedOfLight / (kTwoPi * f_mean);
  // c. Refit through the origin on phases unwrapped about EPL_1.
  const double k1 = kTwoPi * epl1 / kSpeedOfLight;
  double sfr = 0.0, sff = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = wrap(std::arg(z[i]) - k1 * f_hz[i]);
    sfr += f_hz[i] * r;
    sff += f_hz[i] * f_hz[i];
  }
  const double dk = sfr / sff;
  double see = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double e = wrap(std::arg(z[i]) - k1 * f_hz[i]) - dk * f_hz[i];
    see += e * e;
  }
  fit.epl_m = (k1 + dk) * kSpeedOfLight / kTwoPi;
  fit.residual_rad = std::sqrt(see / static_cast<double>(n - 1));
  fit.residual_m = fit.residual_rad * kSpeedOfLight / (kTwoPi * f_mean);
  fit.sigma_m = fit.residual_rad / std::sqrt(sff) * kSpeedOfLight / kTwoPi;
  return fit;
}

EplEstimator::EplEstimator(EplEstimatorConfig config)
    : config_(std::move(config)), pattern_(config_.pattern, config_.feed_names) {
  const EplEstimatorConfig& c = config_;
  if (c.period_ns <= 0) bad("period must be > 0 ns, got " + std::to_string(c.period_ns));
  if (c.bin_channels < 1 || c.bin_channels > 1024) bad("bin_channels must be 1..1024, got " + std::to_string(c.bin_channels));
  if (c.calibration_interval_ns < 0) bad("calibration interval must be >= 0, got " + std::to_string(c.calibration_interval_ns));
  if (c.min_spectra < 1) bad("min_spectra must be >= 1, got " + std::to_string(c.min_spectra));
  if (!(c.max_residual_m > 0.0)) bad("max_residual_m must be > 0, got " + std::to_string(c.max_residual_m));
  const double top_hz = channel_frequency_hz(kValidChannels);
  if (!(c.min_frequency_hz >= kChannel0Hz && c.min_frequency_hz < c.max_frequency_hz && c.max_frequency_hz <= top_hz)) {
    bad("frequency range [" + std::to_string(c.min_frequency_hz) + ", " + std::to_string(c.max_frequency_hz) +
        ") Hz must be increasing and inside [16384e6, 24576e6) Hz");
  }
  // Channels with min <= f_k < max; the small slack keeps exact MHz bounds exact.
  const auto lo = static_cast<int>(std::ceil((c.min_frequency_hz - kChannel0Hz) / kChannelWidthHz - 1e-6));
  const auto hi = static_cast<int>(std::ceil((c.max_frequency_hz - kChannel0Hz) / kChannelWidthHz - 1e-6));
  const int bins = (hi - lo) / c.bin_channels;
  if (bins < 4) bad("the frequency range holds " + std::to_string(bins) + " bins of " + std::to_string(c.bin_channels) + " channels; need >= 4");
  first_channel_ = lo;
  bin_frequency_hz_.resize(static_cast<std::size_t>(bins));
  for (int b = 0; b < bins; ++b) {
    bin_frequency_hz_[static_cast<std::size_t>(b)] =
        channel_frequency_hz(lo + b * c.bin_channels) + 0.5 * (c.bin_channels - 1) * kChannelWidthHz;
  }
  const std::size_t m = c.feed_names.size();
  sums_.assign(m * bins, {0.0, 0.0});
  calibration_.assign(m * bins, {0.0, 0.0});
  counts_.assign(m, 0);
  has_calibration_.assign(m, false);
  bandpass_end_ns_.assign(m, 0);
  reference_ns_.assign(m, 0);
  offset_m_.assign(m, 0.0);
  work_.assign(static_cast<std::size_t>(bins), {0.0, 0.0});
  result_.feeds.resize(m);
}

int EplEstimator::feed_of(const SpectrumView& s) const noexcept {
  return pattern_.feed_at(s.time_ns, config_.feed_origin_ns, s.integration_ns() > 0 ? s.integration_ns() : 1);
}

void EplEstimator::accumulate(int feed, const SpectrumView& s) noexcept {
  if (feed < 0 || static_cast<std::size_t>(feed) >= counts_.size()) return;
  const std::size_t bins = bin_frequency_hz_.size();
  std::complex<double>* sum = sums_.data() + static_cast<std::size_t>(feed) * bins;
  const std::int16_t* p = s.iq + 2 * first_channel_;
  const int n = config_.bin_channels;
  for (std::size_t b = 0; b < bins; ++b) {
    std::int32_t re = 0, im = 0;
    for (int k = 0; k < n; ++k) {
      re += p[2 * k];
      im += p[2 * k + 1];
    }
    sum[b] += std::complex<double>(re, im);
    p += 2 * n;
  }
  ++counts_[static_cast<std::size_t>(feed)];
  have_data_ = true;
}

bool EplEstimator::add(const SpectrumView& s) noexcept {
  const std::int64_t period = floor_div(s.time_ns - config_.period_origin_ns, config_.period_ns);
  bool produced = false;
  if (!have_period_) {
    period_ = period;
    have_period_ = true;
  } else if (period < period_) {
    ++late_;
    return false;
  } else if (period > period_) {
    const std::int64_t start = config_.period_origin_ns + period_ * config_.period_ns;
    estimate(start, start + config_.period_ns);
    produced = true;
    period_ = period;
  }
  const int feed = feed_of(s);
  if (feed == FeedPattern::kSkip) {
    ++skipped_;
    have_data_ = true;
  } else {
    accumulate(feed, s);
  }
  return produced;
}

bool EplEstimator::flush() noexcept {
  if (!have_period_ || !have_data_) return false;
  const std::int64_t start = config_.period_origin_ns + period_ * config_.period_ns;
  estimate(start, start + config_.period_ns);
  ++period_;  // later spectra of the flushed period count as late
  return true;
}

const EplPeriod& EplEstimator::estimate(std::int64_t start_ns, std::int64_t end_ns) noexcept {
  const std::size_t bins = bin_frequency_hz_.size();
  result_.start_ns = start_ns;
  result_.end_ns = end_ns;
  result_.skipped_spectra = skipped_;
  result_.late_spectra = late_;
  for (std::size_t f = 0; f < counts_.size(); ++f) {
    FeedEpl& out = result_.feeds[f];
    out = FeedEpl{};
    out.spectra = counts_[f];
    std::complex<double>* sum = sums_.data() + f * bins;
    std::complex<double>* cal = calibration_.data() + f * bins;
    const auto take_bandpass = [&] {
      const double inv = 1.0 / counts_[f];
      for (std::size_t b = 0; b < bins; ++b) cal[b] = sum[b] * inv;
      bandpass_end_ns_[f] = end_ns;
      out.bandpass_taken = true;
    };
    if (counts_[f] < config_.min_spectra) {
      out.status = EplStatus::kTooFewSpectra;
      out.reference_ns = has_calibration_[f] ? reference_ns_[f] : 0;
    } else if (!has_calibration_[f]) {
      take_bandpass();
      has_calibration_[f] = true;
      offset_m_[f] = 0.0;
      reference_ns_[f] = start_ns + (end_ns - start_ns) / 2;
      out.status = EplStatus::kNoCalibration;
      out.reference_ns = reference_ns_[f];
    } else {
      for (std::size_t b = 0; b < bins; ++b) work_[b] = sum[b] * std::conj(cal[b]);
      const PhaseFit fit = fit_epl(work_.data(), bin_frequency_hz_.data(), bins);
      out.epl_m = offset_m_[f] + fit.epl_m;
      out.residual_m = fit.residual_m;
      out.sigma_m = fit.sigma_m;
      out.valid = fit.residual_m <= config_.max_residual_m && std::isfinite(fit.epl_m);
      out.status = out.valid ? EplStatus::kOk : EplStatus::kResidualTooHigh;
      out.reference_ns = reference_ns_[f];  // what this period was measured against
      if (end_ns - bandpass_end_ns_[f] >= config_.calibration_interval_ns) {
        if (config_.chain_calibrations) {
          if (out.valid) {  // an invalid period would carry its error into every later one
            take_bandpass();
            offset_m_[f] = out.epl_m;
          }
        } else {
          take_bandpass();
          offset_m_[f] = 0.0;
          reference_ns_[f] = start_ns + (end_ns - start_ns) / 2;
        }
      }
    }
    counts_[f] = 0;
    for (std::size_t b = 0; b < bins; ++b) sum[b] = {0.0, 0.0};
  }
  skipped_ = 0;
  late_ = 0;
  have_data_ = false;
  return result_;
}

}  // namespace mao::correlator
