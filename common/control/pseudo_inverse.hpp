#pragma once
// Moore-Penrose pseudo-inverse of a measurement matrix of full column rank.
//
//   M^+ = (M^T M)^-1 M^T   (paper, after eq. AWPI-0)
//
// computed through the singular value decomposition M = U S V^T as
// M^+ = V S^-1 U^T, which does not square the condition number the way the
// normal equations do. Also gives the orthogonal projection Pi = M M^+ onto
// Image(M) (the suppressible subspace).

#include <Eigen/Dense>
#include <string>

namespace mao::control {

struct PseudoInverse {
  Eigen::MatrixXd pinv;             // M^+, n x m
  Eigen::MatrixXd projection;       // Pi = M M^+, m x m
  Eigen::VectorXd singular_values;  // of M, descending
  Eigen::Index rank = 0;            // numerical rank
  double condition_number = 0.0;    // sigma_max / sigma_min
};

// Relative tolerance below which a singular value counts as zero.
inline constexpr double kRankTolerance = 1e-10;

// Computes M^+ for any m x n matrix with m >= n >= 1. Does not check the rank;
// callers that need full column rank use require_full_column_rank().
PseudoInverse compute_pseudo_inverse(const Eigen::MatrixXd& measurement_matrix);

// Throws std::invalid_argument naming the shape, the numerical rank and the
// singular values when M (m x n) is not of full column rank n, or m < n.
// `what` names the matrix in the message (e.g. a configuration key).
PseudoInverse require_full_column_rank(const Eigen::MatrixXd& measurement_matrix,
                                       const std::string& what = "measurement matrix M");

}  // namespace mao::control
