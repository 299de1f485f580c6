#pragma once
// The actuator's own safety limits, applied to every command whatever the
// controller sends (pure; the clock is injected: the caller passes the time
// since its previous apply()):
//   absolute: |target_i| <= travel_limit_i (clamped);
//   per command step: |target_i - previous_i| <= step_max_i (clamped: the
//   drive moves at most step_max per command);
//   in time (slew): |target_i - previous_i| <= slew_i x s_i, where s_i is the
//   time since axis i's target last changed (the sum of the elapsed times
//   passed in since then; "for ever" before the first change). So over any
//   interval T the target moves at most step_max_i + slew_i x T, however many
//   commands arrive (a flood of commands moves it no faster than slew_i),
//   and one command after a long pause still moves at most step_max_i. Time spent without a change (below step_min, or waiting
//   for the allowance) accumulates, so a slow slew still makes steps of at
//   least step_min at any command rate;
//   steps smaller than step_min_i are not made (the previous target is kept,
//   as the group's tool does), so a sub-threshold request waits until it
//   accumulates.
// Counts: travel_clamped, step_clamped (step_max was the binding limit),
// slew_clamped (the slew allowance was: the step was cut, or not made because
// the allowance was still below step_min), below_step_min.

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

namespace mao::node {

struct LimitCounts {
  std::uint64_t travel_clamped = 0;
  std::uint64_t step_clamped = 0;
  std::uint64_t slew_clamped = 0;
  std::uint64_t below_step_min = 0;
};

class CommandLimiter {
 public:
  // slew_limit_per_s: length unit per second, > 0 (inf: no slew limit).
  // Throws std::invalid_argument when the sizes differ or a slew limit is not > 0.
  CommandLimiter(Eigen::VectorXd travel_limit, Eigen::VectorXd step_min, Eigen::VectorXd step_max,
                 Eigen::VectorXd slew_limit_per_s)
      : travel_(std::move(travel_limit)),
        step_min_(std::move(step_min)),
        step_max_(std::move(step_max)),
        slew_(std::move(slew_limit_per_s)),
        previous_(Eigen::VectorXd::Zero(travel_.size())),
        since_change_s_(Eigen::VectorXd::Constant(travel_.size(), std::numeric_limits<double>::infinity())) {
    const Eigen::Index n = travel_.size();
    if (step_min_.size() != n || step_max_.size() != n || slew_.size() != n) {
      throw std::invalid_argument("command limiter: " + std::to_string(n) + " travel limits but " +
                                  std::to_string(step_min_.size()) + " step_min, " + std::to_string(step_max_.size()) +
                                  " step_max, " + std::to_string(slew_.size()) + " slew limits");
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!(slew_(i) > 0.0)) {
        throw std::invalid_argument("command limiter: axis " + std::to_string(i) + " slew limit " +
                                    std::to_string(slew_(i)) + " per s: must be > 0");
      }
    }
  }

  // Returns the limited target and remembers it as the previous one.
  // elapsed_s: the time since the previous apply() (a negative or NaN value
  // counts as 0: no allowance is made up from a bad clock).
  const Eigen::VectorXd& apply(const Eigen::VectorXd& requested, double elapsed_s) {
    const double dt = elapsed_s > 0.0 ? elapsed_s : 0.0;  // NaN -> 0
    for (Eigen::Index i = 0; i < requested.size(); ++i) {
      since_change_s_(i) += dt;
      double t = requested(i);
      if (t > travel_(i)) { t = travel_(i); ++counts_.travel_clamped; }
      if (t < -travel_(i)) { t = -travel_(i); ++counts_.travel_clamped; }
      const double step = t - previous_(i);
      // inf x 0 is NaN: an infinite slew gives no bound (step_max still does).
      const double slew_allowance = std::isinf(slew_(i)) ? slew_(i) : slew_(i) * since_change_s_(i);
      const bool slew_binds = slew_allowance < step_max_(i);
      const double allowance = slew_binds ? slew_allowance : step_max_(i);
      if (std::abs(step) > allowance) {
        ++(slew_binds ? counts_.slew_clamped : counts_.step_clamped);
        // Cut to the allowance, unless that is still below step_min: wait.
        t = allowance < step_min_(i) ? previous_(i) : previous_(i) + (step > 0 ? allowance : -allowance);
      } else if (std::abs(step) < step_min_(i)) {
        t = previous_(i);
        ++counts_.below_step_min;
      }
      if (t != previous_(i)) since_change_s_(i) = 0.0;
      previous_(i) = t;
    }
    return previous_;
  }
  // Re-bases the previous target (e.g. when holding the current position, or
  // on a drive's confirmed offsets). The slew allowance is left as it is.
  void rebase(const Eigen::VectorXd& position) {
    for (Eigen::Index i = 0; i < position.size(); ++i) {
      previous_(i) = std::clamp(position(i), -travel_(i), travel_(i));
    }
  }
  const Eigen::VectorXd& previous() const noexcept { return previous_; }
  const LimitCounts& counts() const noexcept { return counts_; }

 private:
  Eigen::VectorXd travel_, step_min_, step_max_, slew_, previous_;
  Eigen::VectorXd since_change_s_;  // per axis: time since its target last changed, s
  LimitCounts counts_;
};

}  // namespace mao::node
