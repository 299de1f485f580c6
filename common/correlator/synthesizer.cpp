#include "correlator/synthesizer.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace mao::correlator {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

std::int16_t to_int16(double v) noexcept {
  const double r = std::nearbyint(v);
  return static_cast<std::int16_t>(std::clamp(r, -32768.0, 32767.0));
}

}  // namespace

Synthesizer::Synthesizer(SynthesizerConfig config)
    : config_(std::move(config)), pattern_(config_.pattern, config_.feed_names), rng_(config_.seed) {
  if (config_.integration_ms != 5 && config_.integration_ms != 10) {
    throw std::invalid_argument("synthesizer: integration must be 5 or 10 ms, got " + std::to_string(config_.integration_ms));
  }
  if (!(config_.snr > 0.0) || !std::isfinite(config_.snr)) {
    throw std::invalid_argument("synthesizer: snr must be a finite number > 0, got " + std::to_string(config_.snr));
  }
  if (!(config_.ripple >= 0.0 && config_.ripple < 1.0)) {
    throw std::invalid_argument("synthesizer: ripple must be in [0, 1), got " + std::to_string(config_.ripple));
  }
  if (config_.first_channel < 0 || config_.end_channel > kSpectrumChannels ||
      config_.first_channel >= config_.end_channel) {
    throw std::invalid_argument("synthesizer: channels [" + std::to_string(config_.first_channel) + ", " +
                                std::to_string(config_.end_channel) + ") are not a range within 0..16384");
  }
  if (config_.thread_id > 1023) {
    throw std::invalid_argument("synthesizer: thread id must be 0..1023, got " + std::to_string(config_.thread_id));
  }
  // Peak amplitude (1 + ripple) times the scale, plus 5 sigma of noise on each
  // component (sigma = A / (snr sqrt 2)), stays below 30000 counts; also the
  // skip steps' noise (sigma = A / sqrt 2).
  const double worst_noise = 5.0 / std::sqrt(2.0) * std::max(1.0, 1.0 / config_.snr);
  scale_ = 30000.0 / ((1.0 + config_.ripple) * (1.0 + worst_noise));
  const std::size_t m = config_.feed_names.size();
  amplitude_.resize(m * kSpectrumChannels);
  phase_.resize(m * kSpectrumChannels);
  for (std::size_t i = 0; i < m; ++i) {
    const double di = static_cast<double>(i);
    for (int k = 0; k < kSpectrumChannels; ++k) {
      const double x = static_cast<double>(k) / kSpectrumChannels;
      const double hump = 0.35 + 0.65 * std::exp(-std::pow((x - 0.4 - 0.02 * di) / 0.3, 2.0));
      const double ripple = 1.0 + config_.ripple * std::cos(kTwoPi * k / 37.0 + di);
      amplitude_[i * kSpectrumChannels + k] = static_cast<float>(scale_ * hump * ripple);
      const double delay_s = 1.3e-9 * (di + 1.0);
      phase_[i * kSpectrumChannels + k] = static_cast<float>(
          std::remainder(kTwoPi * delay_s * channel_frequency_hz(k), kTwoPi) + 0.3 * std::sin(kTwoPi * k / 211.0) + 0.5 * di);
    }
  }
  iq_.resize(2 * kSpectrumChannels);
}

int Synthesizer::feed_at(std::int64_t t_ns) const noexcept {
  return pattern_.feed_at(t_ns, config_.feed_origin_ns, integration_ns());
}

void Synthesizer::spectrum_iq(std::int64_t t_ns, std::span<const double> epl_m, std::int16_t* iq) {
  const int feed = feed_at(t_ns);
  const double noise_sd_rel = feed == FeedPattern::kSkip ? 1.0 / std::sqrt(2.0) : 1.0 / (config_.snr * std::sqrt(2.0));
  const std::size_t row = static_cast<std::size_t>(feed == FeedPattern::kSkip ? 0 : feed) * kSpectrumChannels;
  const double epl = (feed == FeedPattern::kSkip || static_cast<std::size_t>(feed) >= epl_m.size()) ? 0.0
                                                                                                    : epl_m[static_cast<std::size_t>(feed)];
  std::fill(iq, iq + 2 * config_.first_channel, std::int16_t{0});
  std::fill(iq + 2 * config_.end_channel, iq + 2 * kSpectrumChannels, std::int16_t{0});
  for (int k = config_.first_channel; k < config_.end_channel; ++k) {
    const double a = amplitude_[row + k];
    double re = 0.0, im = 0.0;
    if (feed != FeedPattern::kSkip) {
      const double phi = kTwoPi * epl * channel_frequency_hz(k) / kSpeedOfLight + phase_[row + k];
      re = a * std::cos(phi);
      im = a * std::sin(phi);
    }
    const double sd = a * noise_sd_rel;
    re += sd * normal_(rng_);
    im += sd * normal_(rng_);
    iq[2 * k] = to_int16(re);
    iq[2 * k + 1] = to_int16(im);
  }
}

bool Synthesizer::spectrum_frames(std::int64_t t_ns, std::span<const double> epl_m, std::uint8_t* out) {
  const SampleTime st = sample_time_fields(t_ns, config_.integration_ms);
  if (!st.ok) return false;
  spectrum_iq(t_ns, epl_m, iq_.data());
  FrameHeader h;
  h.seconds = st.seconds;
  h.ref_epoch = st.ref_epoch;
  h.thread_id = config_.thread_id;
  h.integration_ms = config_.integration_ms;
  h.frame_length8 = kFrameLength8;
  for (int b = 1; b <= kBlocksPerSpectrum; ++b) {
    h.channel_block = static_cast<std::uint32_t>(b);
    h.frame_number = st.sample_number * kBlocksPerSpectrum + static_cast<std::uint32_t>(b - 1);
    encode_frame(h, iq_.data() + static_cast<std::size_t>(b - 1) * 2 * kChannelsPerFrame,
                 out + static_cast<std::size_t>(b - 1) * kFrameBytes);
  }
  return true;
}

}  // namespace mao::correlator
