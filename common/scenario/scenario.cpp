#include "scenario/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace mao::scenario {

namespace {
constexpr double kTwoPi = 6.28318530717958647692;
}

const char* to_string(ComponentKind kind) noexcept {
  switch (kind) {
    case ComponentKind::kConstant: return "constant";
    case ComponentKind::kRamp: return "ramp";
    case ComponentKind::kSine: return "sine";
    case ComponentKind::kVonKarman: return "von-karman";
  }
  return "unknown";
}

Scenario::Scenario(std::string name, std::string description, double duration_s,
                   Eigen::Index radiators, std::vector<DisturbanceComponent> components,
                   std::vector<ElevationPoint> elevation, Eigen::VectorXd noise_sigma,
                   std::uint64_t noise_seed, std::vector<Fault> faults)
    : name_(std::move(name)),
      description_(std::move(description)),
      duration_s_(duration_s),
      m_(radiators),
      components_(std::move(components)),
      elevation_(std::move(elevation)),
      noise_sigma_(std::move(noise_sigma)),
      noise_seed_(noise_seed),
      faults_(std::move(faults)) {
  auto fail = [this](const std::string& what) {
    throw std::invalid_argument("scenario '" + name_ + "': " + what);
  };
  if (!std::isfinite(duration_s_) || !(duration_s_ > 0.0)) fail("duration must be finite and > 0");
  if (m_ < 1) fail("needs at least one radiator");
  for (std::size_t i = 0; i < components_.size(); ++i) {
    const auto& c = components_[i];
    std::ostringstream where;
    where << "disturbance[" << i << "] (" << to_string(c.kind) << ")";
    if (c.direction.size() != m_) {
      std::ostringstream s;
      s << where.str() << ": direction has " << c.direction.size() << " entries, expected " << m_;
      fail(s.str());
    }
    if (!std::isfinite(c.start_s) || std::isnan(c.end_s) || !(c.end_s > c.start_s)) {
      std::ostringstream s;
      s << where.str() << ": needs start_s < end_s (got " << c.start_s << ", " << c.end_s << ")";
      fail(s.str());
    }
    // A non-finite number here would make w(t) inf or NaN (sin(inf) is NaN).
    if (!std::isfinite(c.amplitude) || !std::isfinite(c.rate_per_s) || !std::isfinite(c.frequency_hz) ||
        !std::isfinite(c.phase_rad) || !c.direction.allFinite()) {
      std::ostringstream s;
      s << where.str() << ": amplitude, rate, frequency, phase and direction must be finite (got amplitude "
        << c.amplitude << ", rate " << c.rate_per_s << "/s, frequency " << c.frequency_hz << " Hz, phase "
        << c.phase_rad << " rad)";
      fail(s.str());
    }
    if (c.kind == ComponentKind::kVonKarman && c.series.size() != 1 &&
        c.series.size() != static_cast<std::size_t>(m_)) {
      fail(where.str() + ": needs one series, or one per radiator");
    }
  }
  if (elevation_.empty()) fail("needs an elevation (one point at least)");
  for (std::size_t k = 0; k < elevation_.size(); ++k) {
    if (!std::isfinite(elevation_[k].t_s) || !std::isfinite(elevation_[k].elevation_rad)) {
      fail("elevation track has a non-finite point");
    }
    if (k > 0 && !(elevation_[k].t_s > elevation_[k - 1].t_s)) {
      fail("elevation track times must increase strictly");
    }
  }
  if (noise_sigma_.size() != m_) fail("noise sigma needs one entry per radiator");
  if (!noise_sigma_.allFinite() || (noise_sigma_.array() < 0.0).any()) fail("noise sigma must be finite and >= 0");
  try {
    // Axis targets are checked against the profile by whoever applies them
    // (the loader, BatchSimulator): a scenario does not know the axis count.
    validate_faults(faults_, static_cast<std::size_t>(m_), std::numeric_limits<std::size_t>::max());
  } catch (const std::invalid_argument& e) {
    fail(e.what());
  }
}

void Scenario::disturbance(double t_s, Eigen::Ref<Eigen::VectorXd> w) const noexcept {
  w.setZero();
  for (const auto& c : components_) {
    if (t_s < c.start_s) continue;
    const bool active = t_s < c.end_s;
    switch (c.kind) {
      case ComponentKind::kConstant:
        if (active) w += c.amplitude * c.direction;
        break;
      case ComponentKind::kRamp:
        if (active) {
          w += c.rate_per_s * (t_s - c.start_s) * c.direction;
        } else if (c.hold_after_end) {
          w += c.rate_per_s * (c.end_s - c.start_s) * c.direction;
        }
        break;
      case ComponentKind::kSine:
        if (active) {
          w += c.amplitude * std::sin(kTwoPi * c.frequency_hz * (t_s - c.start_s) + c.phase_rad) *
               c.direction;
        }
        break;
      case ComponentKind::kVonKarman:
        if (!active) break;
        if (c.series.size() == 1) {
          w += c.series.front().at(t_s - c.start_s) * c.direction;
        } else {
          for (Eigen::Index i = 0; i < m_; ++i) {
            w(i) += c.direction(i) * c.series[static_cast<std::size_t>(i)].at(t_s - c.start_s);
          }
        }
        break;
    }
  }
}

double Scenario::elevation_rad(double t_s) const noexcept {
  if (elevation_.empty()) return 0.0;
  if (t_s <= elevation_.front().t_s) return elevation_.front().elevation_rad;
  if (t_s >= elevation_.back().t_s) return elevation_.back().elevation_rad;
  const auto upper = std::upper_bound(elevation_.begin(), elevation_.end(), t_s,
                                      [](double t, const ElevationPoint& p) { return t < p.t_s; });
  const auto lower = upper - 1;
  const double s = (t_s - lower->t_s) / (upper->t_s - lower->t_s);
  return (1.0 - s) * lower->elevation_rad + s * upper->elevation_rad;
}

std::vector<double> Scenario::segment_boundaries() const {
  std::vector<double> times{0.0, duration_s_};
  for (const auto& c : components_) {
    if (c.start_s > 0.0 && c.start_s < duration_s_) times.push_back(c.start_s);
    if (c.end_s > 0.0 && c.end_s < duration_s_) times.push_back(c.end_s);
  }
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  return times;
}

}  // namespace mao::scenario
