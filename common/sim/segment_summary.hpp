#pragma once
// Per-segment summary of a simulation: for each interval [start, end)
// between the scenario's segment boundaries (the last one too: a sample at
// the final boundary, duration_s, is in no segment), the values at its last
// sample and whether xi_hat
// settled (its spread over the last fifth of the segment within tolerance)
// and settled at zero (|xi_hat| within tolerance at the end).

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "sim/batch_simulator.hpp"

namespace mao::sim {

struct SegmentSummary {
  double start_s = 0.0;
  double end_s = 0.0;
  double last_t_s = 0.0;  // time of the last sample in the segment
  Eigen::VectorXd w, q_hat, xi_hat, v, u, p;  // at last_t_s
  Eigen::VectorXi saturation;
  double xi_spread = 0.0;  // max over axes of (max - min) of xi_hat in the last fifth
  double tolerance = 0.0;
  bool xi_settled = false;
  bool xi_at_zero = false;
};

// Tolerance for "settled": relative to the largest disturbance the run sees
// (1e-4 of max(1, |w|_inf)), plus six standard deviations of the noise
// propagated to xi_hat (sqrt of the largest diagonal entry of M^+ Sigma M^+T).
double settle_tolerance(const Eigen::MatrixXd& pinv, const Eigen::VectorXd& noise_sigma,
                        double largest_disturbance);

class SegmentSummarizer {
 public:
  // boundaries: sorted, at least two. tolerance: absolute, in the length unit.
  SegmentSummarizer(std::vector<double> boundaries, double tolerance);
  void observe(const SimulationSample& sample);
  // Closes the last segment; returns one summary per segment that saw samples.
  std::vector<SegmentSummary> finish();

 private:
  void close_segment();

  std::vector<double> boundaries_;
  double tolerance_;
  std::size_t segment_ = 0;
  bool have_sample_ = false;
  SegmentSummary current_;
  Eigen::VectorXd xi_min_, xi_max_;
  bool tail_started_ = false;
  std::vector<SegmentSummary> done_;
};

}  // namespace mao::sim
