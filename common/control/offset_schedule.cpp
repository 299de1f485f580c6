#include "control/offset_schedule.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace mao::control {

OffsetSchedule::OffsetSchedule(Eigen::Index radiator_count, std::vector<ScheduledOffset> entries)
    : entries_(std::move(entries)) {
  for (std::size_t k = 0; k < entries_.size(); ++k) {
    const auto& e = entries_[k];
    const std::string which = "EPL offset schedule entry " + std::to_string(k + 1);
    if (e.offset.size() != radiator_count) {
      throw std::invalid_argument(which + ": " + std::to_string(e.offset.size()) + " offsets, expected one per radiator (" +
                                  std::to_string(radiator_count) + ")");
    }
    if (!e.offset.allFinite()) throw std::invalid_argument(which + ": an offset is not finite");
    if (k > 0 && e.from_ns <= entries_[k - 1].from_ns) {
      throw std::invalid_argument(which + ": its time is not after the previous entry's (times must increase)");
    }
  }
}

std::ptrdiff_t OffsetSchedule::index_at(std::int64_t t_ns) const noexcept {
  const auto it = std::upper_bound(entries_.begin(), entries_.end(), t_ns,
                                   [](std::int64_t t, const ScheduledOffset& e) { return t < e.from_ns; });
  return (it - entries_.begin()) - 1;
}

const Eigen::VectorXd* OffsetSchedule::at(std::int64_t t_ns) const noexcept {
  const auto k = index_at(t_ns);
  return k < 0 ? nullptr : &entries_[static_cast<std::size_t>(k)].offset;
}

}  // namespace mao::control
