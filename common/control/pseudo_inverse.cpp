#include "control/pseudo_inverse.hpp"

#include <limits>
#include <sstream>
#include <stdexcept>

namespace mao::control {

PseudoInverse compute_pseudo_inverse(const Eigen::MatrixXd& measurement_matrix) {
  PseudoInverse out;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(measurement_matrix,
                                              Eigen::ComputeThinU | Eigen::ComputeThinV);
  out.singular_values = svd.singularValues();
  const double sigma_max = out.singular_values.size() > 0 ? out.singular_values(0) : 0.0;
  const double threshold = kRankTolerance * sigma_max;
  Eigen::VectorXd inverse_sigma = Eigen::VectorXd::Zero(out.singular_values.size());
  for (Eigen::Index i = 0; i < out.singular_values.size(); ++i) {
    if (out.singular_values(i) > threshold && out.singular_values(i) > 0.0) {
      inverse_sigma(i) = 1.0 / out.singular_values(i);
      ++out.rank;
    }
  }
  out.pinv = svd.matrixV() * inverse_sigma.asDiagonal() * svd.matrixU().transpose();
  out.projection = measurement_matrix * out.pinv;
  const double sigma_min =
      out.singular_values.size() > 0 ? out.singular_values(out.singular_values.size() - 1) : 0.0;
  out.condition_number = sigma_min > 0.0 ? sigma_max / sigma_min
                                         : std::numeric_limits<double>::infinity();
  return out;
}

PseudoInverse require_full_column_rank(const Eigen::MatrixXd& measurement_matrix,
                                       const std::string& what) {
  const auto m = measurement_matrix.rows();
  const auto n = measurement_matrix.cols();
  if (n < 1 || m < n) {
    std::ostringstream msg;
    msg << what << " is " << m << "x" << n
        << ": it needs at least one column (axis) and at least as many rows (radiators) as columns";
    throw std::invalid_argument(msg.str());
  }
  if (!measurement_matrix.allFinite()) {
    throw std::invalid_argument(what + " has a non-finite entry (NaN or infinity)");
  }
  PseudoInverse out = compute_pseudo_inverse(measurement_matrix);
  if (out.rank < n) {
    std::ostringstream msg;
    msg << what << " (" << m << "x" << n << ") does not have full column rank: numerical rank "
        << out.rank << " < " << n << " axes, singular values [";
    for (Eigen::Index i = 0; i < out.singular_values.size(); ++i) {
      msg << (i ? ", " : "") << out.singular_values(i);
    }
    msg << "]; the axes' columns are linearly dependent, so M^+ does not exist";
    throw std::invalid_argument(msg.str());
  }
  return out;
}

}  // namespace mao::control
