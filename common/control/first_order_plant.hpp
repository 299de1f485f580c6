#pragma once
// Subreflector drive: decoupled first-order axes (paper, eq. plant-01)
//
//   T_s dp/dt + p = u,   T_s = diag(T_1 .. T_n)  (time constants, s)
//
// discretised exactly for a command held constant over the step
// (zero-order hold): p(t + h) = a p(t) + (1 - a) u, a = exp(-h / T_i).
// step() does not allocate, throw or log.

#include <Eigen/Dense>

namespace mao::control {

class FirstOrderPlant {
 public:
  // Throws std::invalid_argument unless every time constant is finite and > 0.
  explicit FirstOrderPlant(const Eigen::VectorXd& time_constants_s);

  // Advances the drive by h seconds with command u held. Returns false and
  // leaves p unchanged for a wrong-sized or non-finite u or a bad h.
  bool step(const Eigen::Ref<const Eigen::VectorXd>& u, double h) noexcept;

  void reset(const Eigen::Ref<const Eigen::VectorXd>& p0);
  const Eigen::VectorXd& position() const noexcept { return p_; }
  const Eigen::VectorXd& time_constants() const noexcept { return time_constants_; }
  Eigen::Index axis_count() const noexcept { return p_.size(); }

 private:
  Eigen::VectorXd time_constants_;
  Eigen::VectorXd p_;
  Eigen::VectorXd decay_;  // a = exp(-h/T) for cached_h_
  double cached_h_ = -1.0;
};

}  // namespace mao::control
