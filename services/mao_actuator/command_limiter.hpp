#pragma once
// The actuator's own safety limits, applied to every command whatever the
// controller sends (pure):
//   absolute: |target_i| <= travel_limit_i (clamped);
//   per command step: |target_i - previous_i| <= step_max_i (clamped: the
//   drive moves at most step_max per command), and steps smaller than
//   step_min_i are not made (the previous target is kept, as the group's tool
//   does), so a sub-threshold request waits until it accumulates.

#include <Eigen/Dense>
#include <cstdint>

namespace mao::services {

struct LimitCounts {
  std::uint64_t travel_clamped = 0;
  std::uint64_t step_clamped = 0;
  std::uint64_t below_step_min = 0;
};

class CommandLimiter {
 public:
  CommandLimiter(Eigen::VectorXd travel_limit, Eigen::VectorXd step_min, Eigen::VectorXd step_max)
      : travel_(std::move(travel_limit)), step_min_(std::move(step_min)), step_max_(std::move(step_max)),
        previous_(Eigen::VectorXd::Zero(travel_.size())) {}

  // Returns the limited target and remembers it as the previous one.
  const Eigen::VectorXd& apply(const Eigen::VectorXd& requested) {
    for (Eigen::Index i = 0; i < requested.size(); ++i) {
      double t = requested(i);
      if (t > travel_(i)) { t = travel_(i); ++counts_.travel_clamped; }
      if (t < -travel_(i)) { t = -travel_(i); ++counts_.travel_clamped; }
      const double step = t - previous_(i);
      if (std::abs(step) > step_max_(i)) {
        t = previous_(i) + (step > 0 ? step_max_(i) : -step_max_(i));
        ++counts_.step_clamped;
      } else if (std::abs(step) < step_min_(i)) {
        t = previous_(i);
        ++counts_.below_step_min;
      }
      previous_(i) = t;
    }
    return previous_;
  }
  // Re-bases the previous target (e.g. when holding the current position).
  void rebase(const Eigen::VectorXd& position) {
    for (Eigen::Index i = 0; i < position.size(); ++i) {
      previous_(i) = std::clamp(position(i), -travel_(i), travel_(i));
    }
  }
  const Eigen::VectorXd& previous() const noexcept { return previous_; }
  const LimitCounts& counts() const noexcept { return counts_; }

 private:
  Eigen::VectorXd travel_, step_min_, step_max_, previous_;
  LimitCounts counts_;
};

}  // namespace mao::services
