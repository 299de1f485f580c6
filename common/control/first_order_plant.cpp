#include "control/first_order_plant.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace mao::control {

FirstOrderPlant::FirstOrderPlant(const Eigen::VectorXd& time_constants_s)
    : time_constants_(time_constants_s),
      p_(Eigen::VectorXd::Zero(time_constants_s.size())),
      decay_(Eigen::VectorXd::Zero(time_constants_s.size())) {
  if (time_constants_.size() == 0) throw std::invalid_argument("plant needs at least one axis");
  for (Eigen::Index i = 0; i < time_constants_.size(); ++i) {
    if (!std::isfinite(time_constants_(i)) || !(time_constants_(i) > 0.0)) {
      std::ostringstream s;
      s << "time constant T_s[" << i << "] = " << time_constants_(i)
        << " s: must be finite and > 0";
      throw std::invalid_argument(s.str());
    }
  }
}

bool FirstOrderPlant::step(const Eigen::Ref<const Eigen::VectorXd>& u, double h) noexcept {
  if (u.size() != p_.size() || !u.allFinite() || !std::isfinite(h) || h < 0.0) return false;
  if (h != cached_h_) {
    decay_ = (-h / time_constants_.array()).exp().matrix();
    cached_h_ = h;
  }
  p_.array() = decay_.array() * p_.array() + (1.0 - decay_.array()) * u.array();
  return true;
}

void FirstOrderPlant::reset(const Eigen::Ref<const Eigen::VectorXd>& p0) {
  if (p0.size() != p_.size() || !p0.allFinite()) {
    throw std::invalid_argument("plant reset: wrong size or non-finite position");
  }
  p_ = p0;
}

}  // namespace mao::control
