#include "correlator/feed_pattern.hpp"

#include <algorithm>
#include <stdexcept>

#include "correlator/utc_time.hpp"

namespace mao::correlator {

namespace {

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

}  // namespace

FeedPattern::FeedPattern(std::string_view text, const std::vector<std::string>& feed_names) : names_(feed_names) {
  if (names_.empty()) throw std::invalid_argument("feed pattern: no feed names given");
  for (std::size_t i = 0; i < names_.size(); ++i) {
    if (names_[i].empty()) throw std::invalid_argument("feed pattern: feed name " + std::to_string(i + 1) + " is empty");
    if (names_[i] == "x") throw std::invalid_argument("feed pattern: a feed may not be named 'x' (it means skip)");
    if (std::find(names_.begin() + static_cast<long>(i) + 1, names_.end(), names_[i]) != names_.end()) {
      throw std::invalid_argument("feed pattern: feed name '" + names_[i] + "' appears twice");
    }
  }
  std::size_t pos = 0;
  const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  while (pos < text.size()) {
    while (pos < text.size() && is_space(text[pos])) ++pos;
    std::size_t end = pos;
    while (end < text.size() && !is_space(text[end])) ++end;
    if (end == pos) break;
    const std::string token(text.substr(pos, end - pos));
    if (token == "x") {
      steps_.push_back(kSkip);
    } else {
      const auto it = std::find(names_.begin(), names_.end(), token);
      if (it == names_.end()) {
        throw std::invalid_argument("feed pattern '" + std::string(text) + "': unknown feed '" + token +
                                    "' at position " + std::to_string(steps_.size() + 1) +
                                    " (known: " + joined(names_) + ", x = skip)");
      }
      steps_.push_back(static_cast<int>(it - names_.begin()));
    }
    pos = end;
  }
  if (steps_.empty()) throw std::invalid_argument("feed pattern is empty (expected e.g. \"c t r b l\")");
  if (std::all_of(steps_.begin(), steps_.end(), [](int s) { return s == kSkip; })) {
    throw std::invalid_argument("feed pattern '" + std::string(text) + "' has only skips");
  }
}

int FeedPattern::feed_at(std::int64_t t_ns, std::int64_t origin_ns, std::int64_t integration_ns) const noexcept {
  const std::int64_t step = floor_div(t_ns - origin_ns, integration_ns);
  return steps_[static_cast<std::size_t>(floor_mod(step, static_cast<std::int64_t>(steps_.size())))];
}

int FeedPattern::occurrences(int feed) const noexcept {
  return static_cast<int>(std::count(steps_.begin(), steps_.end(), feed));
}

}  // namespace mao::correlator
