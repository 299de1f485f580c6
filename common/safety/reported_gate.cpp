#include "safety/reported_gate.hpp"

#include <charconv>
#include <cinttypes>
#include <cstdio>
#include <sstream>

namespace mao::safety {

namespace {
constexpr std::int64_t kLogEveryNs = 1'000'000'000;

std::string hex(std::uint64_t v) {
  char buffer[24];
  std::snprintf(buffer, sizeof buffer, "%016" PRIx64, v);
  return buffer;
}
}  // namespace

std::string shortest(double v) {
  char buffer[32];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, r.ptr);
}

ReportedGate::ReportedGate(std::string what, std::string key, GateLimits limits, LogSink& log)
    : what_(std::move(what)), key_(std::move(key)), gate_(limits), log_(log) {}

std::string ReportedGate::describe(Verdict v, std::uint64_t incarnation, std::uint64_t sequence) const {
  const auto& l = gate_.limits();
  char buffer[160];
  switch (v) {
    case Verdict::kFromFuture:
      std::snprintf(buffer, sizeof buffer, "from the future by %.3f s (clock skew bound %.3f s)",
                    gate_.last_time_offset_s(), l.max_future_s);
      break;
    case Verdict::kTooOld:
      std::snprintf(buffer, sizeof buffer, "too old: %.3f s before this host's clock (bound %.3f s)",
                    -gate_.last_time_offset_s(), l.max_age_s);
      break;
    case Verdict::kNotNewer:
      std::snprintf(buffer, sizeof buffer, "not newer than sequence %llu of the same writer",
                    static_cast<unsigned long long>(gate_.last_sequence()));
      break;
    case Verdict::kSecondWriter:
      return what_ + " " + std::to_string(sequence) + " refused: a second writer (incarnation " + hex(incarnation) +
             ") while writer " + hex(gate_.writer()) + " is live (maoctl accept-writer to follow it instead)";
    default:
      return {};
  }
  return what_ + " " + std::to_string(sequence) + " refused: " + buffer;
}

Verdict ReportedGate::admit(std::uint64_t incarnation, std::uint64_t sequence, std::int64_t source_time_ns,
                            std::int64_t now_ns) {
  const bool had_writer = gate_.have_writer();
  const std::uint64_t previous = gate_.writer();
  const auto v = gate_.admit(incarnation, sequence, source_time_ns, now_ns);
  if (v == Verdict::kNewWriter) {
    if (had_writer) {
      std::string why;
      switch (gate_.last_takeover()) {
        case TakeOver::kGone: why = "its process is gone: LOST or shut down"; break;
        case TakeOver::kAccepted: why = "accepted by an operator"; break;
        default: why = "silent for more than the take-over time " + shortest(gate_.limits().takeover_s) + " s";
      }
      log_.warn(what_ + "s: writer " + hex(incarnation) + " took over from " + hex(previous) + " (" + why + ")");
    } else {
      log_.info(what_ + "s: writer " + hex(incarnation));
    }
  }
  if (accepted(v)) return v;
  last_refusal_ = describe(v, incarnation, sequence);
  const auto k = static_cast<std::size_t>(v);
  if (last_logged_ns_[k] == 0 || now_ns - last_logged_ns_[k] >= kLogEveryNs) {
    if (unlogged_[k] > 0) {
      log_.warn(last_refusal_ + " (and " + std::to_string(unlogged_[k]) + " more like it since the last message)");
    } else {
      log_.warn(last_refusal_);
    }
    last_logged_ns_[k] = now_ns;
    unlogged_[k] = 0;
  } else {
    ++unlogged_[k];
  }
  return v;
}

std::string ReportedGate::detail() const {
  if (gate_.refused() == 0) return {};
  std::ostringstream s;
  s << key_ << "_refused=" << gate_.refused() << "(future=" << gate_.count(Verdict::kFromFuture)
    << ",old=" << gate_.count(Verdict::kTooOld) << ",not_newer=" << gate_.count(Verdict::kNotNewer)
    << ",second_writer=" << gate_.count(Verdict::kSecondWriter) << ")";
  return s.str();
}

}  // namespace mao::safety
