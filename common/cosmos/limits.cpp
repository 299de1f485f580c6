#include "cosmos/limits.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace mao::cosmos {

namespace {

constexpr double kGrid = 1e4;  // grid points per mm
// A few ulps of slack so that 0.375 written in a profile is not rounded to 0.3749.
constexpr double kSlack = 1e-9;

double grid_down(double v) { return std::floor(v * kGrid + kSlack) / kGrid; }
double grid_up(double v) { return std::ceil(v * kGrid - kSlack) / kGrid; }

AxisLimits checked(AxisLimits l, const AxisLimits& cosmos, char name) {
  std::ostringstream why;
  why << "axis " << name << " limits (travel " << l.travel_mm << " mm, step " << l.step_min_mm << " .. "
      << l.step_max_mm << " mm): ";
  if (!std::isfinite(l.travel_mm) || !std::isfinite(l.step_min_mm) || !std::isfinite(l.step_max_mm)) {
    throw std::invalid_argument(why.str() + "every limit must be finite");
  }
  if (l.travel_mm <= 0.0 || l.step_max_mm <= 0.0 || l.step_min_mm < 0.0) {
    throw std::invalid_argument(why.str() + "travel and step_max must be > 0, step_min >= 0");
  }
  if (l.step_min_mm > l.step_max_mm) throw std::invalid_argument(why.str() + "step_min exceeds step_max");
  if (l.travel_mm > cosmos.travel_mm || l.step_max_mm > cosmos.step_max_mm || l.step_min_mm < cosmos.step_min_mm) {
    std::ostringstream c;
    c << "looser than the COSMOS limits (travel " << cosmos.travel_mm << " mm, step " << cosmos.step_min_mm << " .. "
      << cosmos.step_max_mm << " mm)";
    throw std::invalid_argument(why.str() + c.str());
  }
  return AxisLimits{grid_down(l.travel_mm), grid_up(l.step_min_mm), grid_down(l.step_max_mm)};
}

}  // namespace

OffsetLimiter::OffsetLimiter(AxisLimits x, AxisLimits z)
    : x_(checked(x, kCosmosLimitsX, 'X')), z_(checked(z, kCosmosLimitsZ, 'Z')) {}

LimitedAxis OffsetLimiter::limit(Axis axis, double requested_mm) {
  const AxisLimits& l = limits(axis);
  AxisLimitCounts& c = axis == Axis::kX ? counts_x_ : counts_z_;
  const double previous = previous_mm(axis);
  LimitedAxis r;
  double t = quantise_mm(requested_mm);
  if (t > l.travel_mm || t < -l.travel_mm) {
    t = std::clamp(t, -l.travel_mm, l.travel_mm);
    r.travel_clamped = true;
    ++c.travel_clamped;
  }
  const double step = t - previous;
  // Steps compare on the grid: within half a grid point means equal.
  constexpr double kHalf = 0.5e-4;
  if (std::abs(step) > l.step_max_mm + kHalf) {
    t = quantise_mm(previous + (step > 0 ? l.step_max_mm : -l.step_max_mm));
    r.step_clamped = true;
    ++c.step_clamped;
  } else if (std::abs(step) < kHalf) {
    t = previous;  // unchanged
  } else if (std::abs(step) < l.step_min_mm - kHalf) {
    t = previous;
    r.below_step_min = true;
    ++c.below_step_min;
  }
  r.offset_mm = t;
  r.send = t != previous;
  return r;
}

LimitedOffsets OffsetLimiter::apply(double x_mm, double z_mm) {
  if (!std::isfinite(x_mm) || !std::isfinite(z_mm)) {
    std::ostringstream why;
    why << "offset request x " << x_mm << " mm, z " << z_mm << " mm is not finite";
    throw std::invalid_argument(why.str());
  }
  LimitedOffsets r{limit(Axis::kX, x_mm), limit(Axis::kZ, z_mm)};
  previous_x_ = r.x.offset_mm;
  previous_z_ = r.z.offset_mm;
  return r;
}

void OffsetLimiter::rebase(double x_mm, double z_mm) {
  if (std::isfinite(x_mm)) previous_x_ = std::clamp(quantise_mm(x_mm), -x_.travel_mm, x_.travel_mm);
  if (std::isfinite(z_mm)) previous_z_ = std::clamp(quantise_mm(z_mm), -z_.travel_mm, z_.travel_mm);
}

}  // namespace mao::cosmos
