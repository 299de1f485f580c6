#include "correlator/epl_estimator.hpp"

#include <algorithm>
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
    case EplStatus::kLowCoverage: return "too little of the band";
  }
  return "unknown";
}

PhaseFit fit_epl(const std::complex<double>* z, const double* f_hz, std::size_t n, double df_hz) noexcept {
  PhaseFit fit;
  if (n < 3) return fit;
  const double df = df_hz > 0.0 ? df_hz : (f_hz[n - 1] - f_hz[0]) / static_cast<double>(n - 1);
  // a. Coarse slope (rad/Hz) from neighbouring unit phasors (one bin apart;
  //    across a gap the step would be a multiple), then a line on the residuals.
  std::complex<double> lag{0.0, 0.0};
  double f_mean = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    f_mean += f_hz[i];
    if (i > 0 && f_hz[i] - f_hz[i - 1] < 1.5 * df) {
      const double a = std::abs(z[i]), b = std::abs(z[i - 1]);
      if (a > 0.0 && b > 0.0) lag += (z[i] / a) * std::conj(z[i - 1] / b);
    }
  }
  f_mean /= static_cast<double>(n);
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
  if (!(c.min_coverage > 0.0 && c.min_coverage <= 1.0)) bad("min_coverage must be in (0, 1], got " + std::to_string(c.min_coverage));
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
  bin_spacing_hz_ = c.bin_channels * kChannelWidthHz;
  bin_frequency_hz_.resize(static_cast<std::size_t>(bins));
  bin_blocks_.resize(static_cast<std::size_t>(bins));
  for (int b = 0; b < bins; ++b) {
    bin_frequency_hz_[static_cast<std::size_t>(b)] =
        channel_frequency_hz(lo + b * c.bin_channels) + 0.5 * (c.bin_channels - 1) * kChannelWidthHz;
    const int block_channels = static_cast<int>(kChannelsPerFrame);
    const int first_block = (lo + b * c.bin_channels) / block_channels;
    const int last_block = (lo + (b + 1) * c.bin_channels - 1) / block_channels;
    std::uint64_t mask = 0;
    for (int k = first_block; k <= last_block; ++k) mask |= std::uint64_t{1} << k;
    bin_blocks_[static_cast<std::size_t>(b)] = mask;
  }
  const std::size_t m = c.feed_names.size();
  const auto nb = static_cast<std::size_t>(bins);
  for (Accumulator* a : {&current_, &pending_}) {
    a->sums.assign(m * nb, {0.0, 0.0});
    a->time_sums.assign(m * nb, {0.0, 0.0});
    a->bin_t1.assign(m * nb, 0.0);
    a->bin_t2.assign(m * nb, 0.0);
    a->feed_t1.assign(m, 0.0);
    a->bin_counts.assign(m * nb, 0);
    a->counts.assign(m, 0);
    a->partial.assign(m, 0);
  }
  calibration_.assign(m * nb, {0.0, 0.0});
  calibration_has_.assign(m * nb, 0);
  has_calibration_.assign(m, false);
  bandpass_end_ns_.assign(m, 0);
  reference_ns_.assign(m, 0);
  offset_m_.assign(m, 0.0);
  work_.assign(nb, {0.0, 0.0});
  work_f_.assign(nb, 0.0);
  result_.feeds.resize(m);
}

int EplEstimator::feed_of(const SpectrumView& s) const noexcept {
  return pattern_.feed_at(s.time_ns, config_.feed_origin_ns, s.integration_ns() > 0 ? s.integration_ns() : 1);
}

void EplEstimator::reset(Accumulator& a) noexcept {
  for (auto& v : a.sums) v = {0.0, 0.0};
  for (auto& v : a.time_sums) v = {0.0, 0.0};
  for (auto& v : a.bin_t1) v = 0.0;
  for (auto& v : a.bin_t2) v = 0.0;
  for (auto& v : a.feed_t1) v = 0.0;
  a.have_tau_origin = false;
  for (auto& v : a.bin_counts) v = 0;
  for (auto& v : a.counts) v = 0;
  for (auto& v : a.partial) v = 0;
  a.newest_end_ns = 0;
  a.skipped = 0;
  a.have_data = false;
  a.active = false;
}

void EplEstimator::accumulate(int feed, const SpectrumView& s) noexcept {
  if (feed < 0 || static_cast<std::size_t>(feed) >= current_.counts.size()) return;
  const std::size_t bins = bin_frequency_hz_.size();
  const auto f = static_cast<std::size_t>(feed);
  std::complex<double>* sum = current_.sums.data() + f * bins;
  std::complex<double>* time_sum = current_.time_sums.data() + f * bins;
  double* t1 = current_.bin_t1.data() + f * bins;
  double* t2 = current_.bin_t2.data() + f * bins;
  int* bin_count = current_.bin_counts.data() + f * bins;
  const std::int16_t* p = s.iq + 2 * first_channel_;
  const int n = config_.bin_channels;
  const bool whole = s.complete();
  // The spectrum's time, s, from the first spectrum folded in (a constant
  // offset, which the time balance does not see; small, for precision).
  if (!current_.have_tau_origin) {
    current_.tau_origin_ns = s.time_ns;
    current_.have_tau_origin = true;
  }
  const double tau = static_cast<double>(s.time_ns - current_.tau_origin_ns) * 1e-9;
  bool any = false;
  for (std::size_t b = 0; b < bins; ++b, p += 2 * n) {
    if (!whole && (s.blocks & bin_blocks_[b]) != bin_blocks_[b]) continue;  // a block of this bin is missing
    std::int32_t re = 0, im = 0;
    for (int k = 0; k < n; ++k) {
      re += p[2 * k];
      im += p[2 * k + 1];
    }
    const std::complex<double> z(re, im);
    sum[b] += z;
    time_sum[b] += tau * z;
    t1[b] += tau;
    t2[b] += tau * tau;
    ++bin_count[b];
    any = true;
  }
  current_.have_data = true;
  if (!any) return;  // nothing of the band arrived
  current_.feed_t1[f] += tau;
  ++current_.counts[f];
  if (!whole) {
    ++current_.partial[f];
    ++partial_total_;
  }
}

void EplEstimator::fold(Accumulator& a, const SpectrumView& s) noexcept {
  if (&a != &current_) std::swap(a, current_);  // accumulate() works on current_
  const int feed = feed_of(s);
  if (feed == FeedPattern::kSkip) {
    ++current_.skipped;
    current_.have_data = true;
  } else {
    accumulate(feed, s);
  }
  current_.newest_end_ns = std::max(current_.newest_end_ns, s.time_ns + s.integration_ns());
  if (&a != &current_) std::swap(a, current_);
}

bool EplEstimator::add(const SpectrumView& s, const SpectrumAssembler* in_flight) noexcept {
  const std::int64_t period = floor_div(s.time_ns - config_.period_origin_ns, config_.period_ns);
  const std::int64_t oldest_open = pending_.active ? pending_.period : (current_.active ? current_.period : period);
  if ((have_closed_ && period <= closed_) || period < oldest_open ||
      (current_.active && period < current_.period && !(pending_.active && period == pending_.period))) {
    ++late_;
    ++late_total_;
    return false;
  }
  bool produced = false;
  if (pending_.active && period == pending_.period) {
    fold(pending_, s);
    return false;
  }
  if (!current_.active) {
    current_.active = true;
    current_.period = period;
  } else if (period > current_.period) {
    if (pending_.active) {  // a period two on: the pending one's stragglers are late now
      estimate(pending_);
      produced = true;
    }
    if (in_flight) {
      std::swap(pending_, current_);  // pending_ now holds the period that ended
    } else {
      estimate(current_);
      produced = true;
    }
    current_.active = true;
    current_.period = period;
  }
  fold(current_, s);
  return produced;
}

bool EplEstimator::settle(const SpectrumAssembler& in_flight) noexcept {
  if (!pending_.active) return false;
  const std::int64_t start = start_of(pending_.period);
  if (in_flight.in_flight_between(start, start + config_.period_ns)) return false;
  estimate(pending_);
  return true;
}

bool EplEstimator::flush() noexcept {
  if (pending_.active) {
    estimate(pending_);
    return true;
  }
  if (!current_.active) return false;
  if (!current_.have_data) {
    current_.active = false;
    return false;
  }
  estimate(current_);
  return true;
}

void EplEstimator::restart_time() noexcept {
  reset(pending_);
  reset(current_);
  have_closed_ = false;
}

bool EplEstimator::current_whole() const noexcept {
  return current_.active && !pending_.active && current_.have_data &&
         current_.newest_end_ns >= start_of(current_.period) + config_.period_ns;
}

const EplPeriod& EplEstimator::estimate(Accumulator& a) noexcept {
  if (&a != &current_) std::swap(a, current_);
  const std::int64_t start = start_of(current_.period);
  const bool whole = current_.newest_end_ns >= start + config_.period_ns;
  closed_ = have_closed_ ? std::max(closed_, current_.period) : current_.period;
  have_closed_ = true;
  estimate(start, start + config_.period_ns);
  result_.whole = whole;
  current_.active = false;
  if (&a != &current_) std::swap(a, current_);
  return result_;
}

void EplEstimator::balance_times(std::size_t f) noexcept {
  if (current_.counts[f] == 0) return;
  const std::size_t bins = bin_frequency_hz_.size();
  std::complex<double>* sum = current_.sums.data() + f * bins;
  const std::complex<double>* time_sum = current_.time_sums.data() + f * bins;
  const double* t1 = current_.bin_t1.data() + f * bins;
  const double* t2 = current_.bin_t2.data() + f * bins;
  const int* count = current_.bin_counts.data() + f * bins;
  const double tau_feed = current_.feed_t1[f] / static_cast<double>(current_.counts[f]);
  // Two spectra 5 ms apart have a spread of 1.25e-5 s^2; below 1e-9 s^2 the
  // times are one (or rounding): nothing to fit a line through.
  constexpr double min_spread = 1e-9;
  for (std::size_t b = 0; b < bins; ++b) {
    if (count[b] < 2) continue;
    const double n = static_cast<double>(count[b]);
    const double tau_bin = t1[b] / n;
    const double spread = t2[b] - t1[b] * tau_bin;  // sum (tau - tau_bin)^2
    if (!(spread > min_spread) || std::abs(tau_bin - tau_feed) < 1e-12) continue;
    // sum + n (tau_feed - tau_bin) x slope, slope = sum (tau - tau_bin) z / spread
    sum[b] += (n * (tau_feed - tau_bin) / spread) * (time_sum[b] - tau_bin * sum[b]);
  }
}

const EplPeriod& EplEstimator::estimate(std::int64_t start_ns, std::int64_t end_ns) noexcept {
  const std::size_t bins = bin_frequency_hz_.size();
  result_.start_ns = start_ns;
  result_.end_ns = end_ns;
  result_.skipped_spectra = current_.skipped;
  result_.late_spectra = late_;
  result_.whole = current_.newest_end_ns >= end_ns;
  const double all_bins = static_cast<double>(bins);
  for (std::size_t f = 0; f < current_.counts.size(); ++f) {
    FeedEpl& out = result_.feeds[f];
    out = FeedEpl{};
    out.spectra = current_.counts[f];
    out.partial_spectra = current_.partial[f];
    std::complex<double>* sum = current_.sums.data() + f * bins;
    const int* count = current_.bin_counts.data() + f * bins;
    balance_times(f);
    std::complex<double>* cal = calibration_.data() + f * bins;
    std::uint8_t* cal_has = calibration_has_.data() + f * bins;
    std::size_t with_data = 0;
    for (std::size_t b = 0; b < bins; ++b) with_data += count[b] > 0 ? 1 : 0;
    const auto take_bandpass = [&] {
      for (std::size_t b = 0; b < bins; ++b) {
        cal_has[b] = count[b] > 0 ? 1 : 0;
        cal[b] = count[b] > 0 ? sum[b] / static_cast<double>(count[b]) : std::complex<double>{0.0, 0.0};
      }
      bandpass_end_ns_[f] = end_ns;
      out.bandpass_taken = true;
    };
    if (current_.counts[f] < config_.min_spectra) {
      out.status = EplStatus::kTooFewSpectra;
      out.reference_ns = has_calibration_[f] ? reference_ns_[f] : 0;
    } else if (!has_calibration_[f]) {
      out.coverage = static_cast<double>(with_data) / all_bins;
      if (out.coverage < config_.min_coverage) {
        out.status = EplStatus::kLowCoverage;  // not good enough to be every later period's reference
      } else {
        take_bandpass();
        has_calibration_[f] = true;
        offset_m_[f] = 0.0;
        reference_ns_[f] = start_ns + (end_ns - start_ns) / 2;
        out.status = EplStatus::kNoCalibration;
        out.reference_ns = reference_ns_[f];
      }
    } else {
      std::size_t n = 0;
      for (std::size_t b = 0; b < bins; ++b) {
        if (count[b] == 0 || !cal_has[b]) continue;
        work_[n] = sum[b] * std::conj(cal[b]);
        work_f_[n] = bin_frequency_hz_[b];
        ++n;
      }
      out.coverage = static_cast<double>(n) / all_bins;
      out.reference_ns = reference_ns_[f];  // what this period was measured against
      if (out.coverage < config_.min_coverage || n < 3) {
        out.status = EplStatus::kLowCoverage;
      } else {
        const PhaseFit fit = fit_epl(work_.data(), work_f_.data(), n, bin_spacing_hz_);
        out.epl_m = offset_m_[f] + fit.epl_m;
        out.residual_m = fit.residual_m;
        out.sigma_m = fit.sigma_m;
        out.valid = fit.residual_m <= config_.max_residual_m && std::isfinite(fit.epl_m);
        out.status = out.valid ? EplStatus::kOk : EplStatus::kResidualTooHigh;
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
    }
  }
  reset(current_);
  late_ = 0;
  return result_;
}

}  // namespace mao::correlator
