#pragma once
// Synthetic correlator output for the emulator and the tests.
//
// Channel k of a spectrum whose sample time falls on feed i of the pattern:
//   v_k = A_i(k) exp(j (2 pi EPL_i f_k / c + theta_i(k))) + n_k
// - A_i(k): a bandpass: broad hump over the 16384 channels with a ripple of
//   relative size `ripple` (period 37 channels), different per feed;
// - theta_i(k): a fixed instrumental phase (a per-feed delay of
//   1.3 (i + 1) ns, a 0.3 rad ripple and a constant), divided out by the
//   estimator's bandpass calibration;
// - n_k: complex Gaussian noise with E|n|^2 = (A_i(k) / snr)^2, i.e. `snr` is
//   |signal| / rms|noise| per channel per spectrum, flat across the band (as
//   for a correlator whose noise follows the system temperature);
// - skip steps ('x') carry noise of the bandpass's size only.
// Values are scaled so that the peak amplitude plus 5 noise sigmas stays
// below 30000 counts, then rounded and (never expected) saturated to int16.
// The random stream is seeded: same seed, same frames.

#include <cstddef>
#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "correlator/feed_pattern.hpp"
#include "correlator/vdif.hpp"

namespace mao::correlator {

struct SynthesizerConfig {
  std::vector<std::string> feed_names{"c", "t", "r", "b", "l"};
  std::string pattern = "c t r b l";
  std::int64_t feed_origin_ns = 0;
  std::uint32_t integration_ms = 10;  // 5 or 10
  std::uint32_t thread_id = 0;
  double snr = 100.0;  // > 0
  std::uint64_t seed = 1;
  double ripple = 0.1;  // 0 <= ripple < 1
  // Channels [first_channel, end_channel) are synthesized; the others are
  // written as 0 (an emulator that must keep real time synthesizes only the
  // band the estimator uses). Default: all 16384.
  int first_channel = 0;
  int end_channel = kSpectrumChannels;
};

inline constexpr std::size_t kSpectrumFrameBytes = kBlocksPerSpectrum * kFrameBytes;

class Synthesizer {
 public:
  // Throws std::invalid_argument naming the bad setting.
  explicit Synthesizer(SynthesizerConfig config);

  // The 64 frames of the spectrum at sample time t_ns (an integration
  // boundary) into out (kSpectrumFrameBytes), block 1 first. epl_m: one EPL per
  // feed, metres. False if t_ns is not representable (not on an integration
  // boundary, before 2000 or after epoch 63).
  bool spectrum_frames(std::int64_t t_ns, std::span<const double> epl_m, std::uint8_t* out);

  // The spectrum's values only: 2 x 16384 int16, (re, im) interleaved.
  void spectrum_iq(std::int64_t t_ns, std::span<const double> epl_m, std::int16_t* iq);

  int feed_at(std::int64_t t_ns) const noexcept;
  std::int64_t integration_ns() const noexcept { return static_cast<std::int64_t>(config_.integration_ms) * 1'000'000; }
  const FeedPattern& pattern() const noexcept { return pattern_; }
  const SynthesizerConfig& config() const noexcept { return config_; }

 private:
  SynthesizerConfig config_;
  FeedPattern pattern_;
  double scale_ = 0.0;
  std::vector<float> amplitude_;  // feeds x channels, counts
  std::vector<float> phase_;      // feeds x channels, rad
  std::vector<std::int16_t> iq_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace mao::correlator
