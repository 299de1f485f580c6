#pragma once
// The optical switch's feed pattern: which feed the correlator sees in each
// integration.
//
// Text: feed names separated by white space, e.g. "c t r b l" or "c t x r b l";
// 'x' is a skip (no feed, the spectrum is not used). Names are the profile's
// radiator names. The feed of a spectrum with sample time t is
//   pattern[floor((t - origin) / integration) mod length],
// i.e. the pattern steps once per integration from the feed origin time.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace mao::correlator {

class FeedPattern {
 public:
  static constexpr int kSkip = -1;

  // Throws std::invalid_argument naming the offending token: an unknown name
  // (with the known ones), an empty pattern, or a pattern of skips only.
  // Feed names must be non-empty, unique and not "x".
  FeedPattern(std::string_view text, const std::vector<std::string>& feed_names);

  // Feed index into feed_names, or kSkip. integration_ns > 0.
  int feed_at(std::int64_t t_ns, std::int64_t origin_ns, std::int64_t integration_ns) const noexcept;

  std::size_t length() const noexcept { return steps_.size(); }
  int step(std::size_t i) const noexcept { return steps_[i]; }
  std::size_t feed_count() const noexcept { return names_.size(); }
  const std::vector<std::string>& feed_names() const noexcept { return names_; }
  // How many times feed i appears per cycle.
  int occurrences(int feed) const noexcept;

 private:
  std::vector<int> steps_;
  std::vector<std::string> names_;
};

}  // namespace mao::correlator
