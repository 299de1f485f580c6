#include "sim/segment_summary.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mao::sim {

double settle_tolerance(const Eigen::MatrixXd& pinv, const Eigen::VectorXd& noise_sigma,
                        double largest_disturbance) {
  const Eigen::MatrixXd xi_covariance =
      pinv * noise_sigma.array().square().matrix().asDiagonal() * pinv.transpose();
  const double xi_sigma = std::sqrt(xi_covariance.diagonal().maxCoeff());
  return 1e-4 * std::max(1.0, largest_disturbance) + 6.0 * xi_sigma;
}

SegmentSummarizer::SegmentSummarizer(std::vector<double> boundaries, double tolerance)
    : boundaries_(std::move(boundaries)), tolerance_(tolerance) {
  if (boundaries_.size() < 2) throw std::invalid_argument("segment summary needs two boundaries");
}

void SegmentSummarizer::close_segment() {
  if (!have_sample_) return;
  current_.xi_spread = tail_started_ ? (xi_max_ - xi_min_).maxCoeff() : 0.0;
  current_.tolerance = tolerance_;
  current_.xi_settled = tail_started_ && current_.xi_spread <= tolerance_;
  current_.xi_at_zero = current_.xi_settled && current_.xi_hat.cwiseAbs().maxCoeff() <= tolerance_;
  done_.push_back(current_);
  have_sample_ = false;
  tail_started_ = false;
}

void SegmentSummarizer::observe(const SimulationSample& sample) {
  const double t = sample.t_s;
  // Every segment is [start, end), the last one too: the run's final sample
  // at t = duration_s is in none. A disturbance that ends at duration_s has
  // ended at that sample (active while t < end_s), so judging the segment
  // with it would judge the loop on the step after the disturbance went.
  if (t >= boundaries_.back()) return;
  // Move to the segment containing t.
  while (segment_ + 2 < boundaries_.size() && t >= boundaries_[segment_ + 1]) {
    close_segment();
    ++segment_;
  }
  const double start = boundaries_[segment_];
  const double end = boundaries_[segment_ + 1];
  if (!have_sample_) {
    current_ = SegmentSummary{};
    current_.start_s = start;
    current_.end_s = end;
    have_sample_ = true;
  }
  const auto& r = *sample.control;
  current_.last_t_s = t;
  current_.w = sample.w;
  current_.q_hat = r.q_hat;
  current_.xi_hat = r.xi_hat;
  current_.v = r.v;
  current_.u = r.u;
  current_.p = sample.p;
  current_.saturation = r.saturation;
  if (t >= start + 0.8 * (end - start)) {
    if (!tail_started_) {
      xi_min_ = r.xi_hat;
      xi_max_ = r.xi_hat;
      tail_started_ = true;
    } else {
      xi_min_ = xi_min_.cwiseMin(r.xi_hat);
      xi_max_ = xi_max_.cwiseMax(r.xi_hat);
    }
  }
}

std::vector<SegmentSummary> SegmentSummarizer::finish() {
  close_segment();
  return std::move(done_);
}

}  // namespace mao::sim
