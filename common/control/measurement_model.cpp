#include "control/measurement_model.hpp"

#include <sstream>
#include <stdexcept>

namespace mao::control {

MeasurementModel::MeasurementModel(Eigen::MatrixXd measurement_matrix,
                                   std::shared_ptr<const HomologyModel> true_homology,
                                   Eigen::VectorXd noise_sigma, std::uint64_t seed)
    : measurement_matrix_(std::move(measurement_matrix)),
      homology_(std::move(true_homology)),
      noise_sigma_(std::move(noise_sigma)),
      noisy_(false),
      rng_(seed) {
  const auto m = measurement_matrix_.rows();
  if (!homology_ || homology_->radiator_count() != m) {
    throw std::invalid_argument("measurement model: the homology model must cover every radiator");
  }
  if (noise_sigma_.size() != m) {
    std::ostringstream s;
    s << "measurement model: noise sigma has " << noise_sigma_.size() << " entries, expected " << m;
    throw std::invalid_argument(s.str());
  }
  for (Eigen::Index i = 0; i < m; ++i) {
    if (!std::isfinite(noise_sigma_(i)) || noise_sigma_(i) < 0.0) {
      std::ostringstream s;
      s << "measurement model: noise sigma[" << i << "] = " << noise_sigma_(i)
        << ": must be finite and >= 0";
      throw std::invalid_argument(s.str());
    }
    noisy_ = noisy_ || noise_sigma_(i) > 0.0;
  }
}

void MeasurementModel::measure(const Eigen::Ref<const Eigen::VectorXd>& p, double elevation_rad,
                               const Eigen::Ref<const Eigen::VectorXd>& w,
                               Eigen::Ref<Eigen::VectorXd> y,
                               Eigen::Ref<Eigen::VectorXd> g) noexcept {
  homology_->evaluate(elevation_rad, g);
  // Plain loops: cheaper than Eigen's dynamic-size product for a 5 x 2 M.
  const Eigen::Index m = measurement_matrix_.rows();
  const Eigen::Index n = measurement_matrix_.cols();
  for (Eigen::Index j = 0; j < m; ++j) y(j) = g(j) + w(j);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double* column = measurement_matrix_.data() + i * m;
    const double p_i = p(i);
    for (Eigen::Index j = 0; j < m; ++j) y(j) += column[j] * p_i;
  }
  if (noisy_) {
    for (Eigen::Index i = 0; i < y.size(); ++i) y(i) += noise_sigma_(i) * normal_(rng_);
  }
}

}  // namespace mao::control
