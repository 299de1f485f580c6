#pragma once
// EPL measurement model (paper, eq. plant-02) with measurement noise:
//
//   y = M p + g(gamma) + w + n,   n ~ N(0, diag(sigma^2)), seeded.
//
// The homology model here is the *true* one; the controller may use another
// (model error). measure() does not allocate, throw or log.

#include <Eigen/Dense>
#include <cstdint>
#include <memory>
#include <random>

#include "control/homology.hpp"

namespace mao::control {

class MeasurementModel {
 public:
  // Throws std::invalid_argument on mismatched sizes or negative / non-finite sigma.
  MeasurementModel(Eigen::MatrixXd measurement_matrix,
                   std::shared_ptr<const HomologyModel> true_homology,
                   Eigen::VectorXd noise_sigma, std::uint64_t seed);

  // Writes y (m) and the true homology term g (m) for drive position p (n),
  // elevation gamma and disturbance w (m).
  void measure(const Eigen::Ref<const Eigen::VectorXd>& p, double elevation_rad,
               const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::Ref<Eigen::VectorXd> y,
               Eigen::Ref<Eigen::VectorXd> g) noexcept;

  Eigen::Index radiator_count() const noexcept { return measurement_matrix_.rows(); }
  Eigen::Index axis_count() const noexcept { return measurement_matrix_.cols(); }

 private:
  Eigen::MatrixXd measurement_matrix_;
  std::shared_ptr<const HomologyModel> homology_;
  Eigen::VectorXd noise_sigma_;
  bool noisy_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace mao::control
