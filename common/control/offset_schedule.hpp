#pragma once
// The operator's EPL offset schedule: the group's "manual focus offset", a
// list of per-radiator EPL offsets, each in effect from its time until the
// next one; nothing (zero) before the first. The controller adds the offset
// in effect at a sample's source time to the homology correction before M^+:
// q_hat = y - g(gamma) - offset. Pure: Eigen + standard library.

#include <Eigen/Dense>
#include <cstdint>
#include <vector>

namespace mao::control {

struct ScheduledOffset {
  std::int64_t from_ns;    // UTC ns since the Unix epoch
  Eigen::VectorXd offset;  // per radiator, profile length unit
};

class OffsetSchedule {
 public:
  OffsetSchedule() = default;
  // Throws std::invalid_argument naming the entry when sizes differ from
  // radiator_count, a value is not finite, or times are not strictly
  // increasing.
  OffsetSchedule(Eigen::Index radiator_count, std::vector<ScheduledOffset> entries);

  // The offset in effect at t, or nullptr before the first entry (and when
  // empty). Binary search; no allocation.
  const Eigen::VectorXd* at(std::int64_t t_ns) const noexcept;
  // Index of the entry in effect at t, -1 before the first.
  std::ptrdiff_t index_at(std::int64_t t_ns) const noexcept;

  bool empty() const noexcept { return entries_.empty(); }
  std::size_t size() const noexcept { return entries_.size(); }
  const std::vector<ScheduledOffset>& entries() const noexcept { return entries_; }

 private:
  std::vector<ScheduledOffset> entries_;
};

}  // namespace mao::control
