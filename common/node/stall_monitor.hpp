#pragma once
// StallMonitor (pure): an axis whose reported position has not moved at all
// for at least 3 of its time constants while its target is away from it is
// not following (a stalled axis, or one held at a mechanical limit). A
// drive that follows, even slowly, moves every step (a first-order drive
// moves (1 - exp(-dt / tau)) of the way), and one at its target is not
// judged. The actuator shows it in its status (README, "Fault campaigns").

#include <Eigen/Dense>
#include <cmath>
#include <string>
#include <vector>

namespace mao::node {

class StallMonitor {
 public:
  explicit StallMonitor(Eigen::VectorXd time_constants_s)
      : tau_(std::move(time_constants_s)),
        still_s_(Eigen::VectorXd::Zero(tau_.size())),
        last_(Eigen::VectorXd::Constant(tau_.size(), std::nan(""))) {}

  // One observation dt_s after the previous one (the drive's position and target).
  void observe(double dt_s, const Eigen::VectorXd& position, const Eigen::VectorXd& target) {
    for (Eigen::Index i = 0; i < tau_.size() && i < position.size() && i < target.size(); ++i) {
      const double p = position(i), t = target(i);
      const bool away = std::isfinite(p) && std::isfinite(t) && std::abs(t - p) > 1e-9 * std::max(1.0, std::abs(t));
      if (away && p == last_(i)) {
        still_s_(i) += dt_s;
      } else {
        still_s_(i) = 0.0;
      }
      last_(i) = p;
    }
  }
  bool stalled(Eigen::Index i) const { return still_s_(i) >= 3.0 * tau_(i); }
  bool any() const {
    for (Eigen::Index i = 0; i < tau_.size(); ++i) {
      if (stalled(i)) return true;
    }
    return false;
  }
  // "axis X not following its target (position unchanged for 3 time
  // constants)" for each stalled axis ("" when none). Steady while it
  // lasts, so the status reason changes only when the set does.
  std::string text(const std::vector<std::string>& names) const {
    std::string s;
    for (Eigen::Index i = 0; i < tau_.size(); ++i) {
      if (!stalled(i)) continue;
      s += (s.empty() ? "" : "; ") + std::string("axis ") + names.at(static_cast<std::size_t>(i)) +
           " not following its target (position unchanged for 3 time constants)";
    }
    return s;
  }

 private:
  Eigen::VectorXd tau_, still_s_, last_;
};

}  // namespace mao::node
