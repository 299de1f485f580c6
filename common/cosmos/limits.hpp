#pragma once
// The per-axis limits on what mao sends to COSMOS, checked before anything is
// formatted (pure, standard library only). Same semantics as the actuator's
// CommandLimiter (node/command_limiter.hpp), on the COSMOS
// axes X and Z in millimetres:
//   1. the request is rounded to the wire resolution (4 decimals, 0.1 um),
//      so the limits hold for the value actually transmitted;
//   2. travel: |offset| <= travel_mm (clamped, counted);
//   3. step from the previous offset sent: |step| > step_max_mm is clamped to
//      step_max_mm (counted); 0 < |step| < step_min_mm is not made - the
//      previous offset is kept and nothing is sent for that axis (counted), so
//      a sub-threshold request waits until it accumulates; a zero step sends
//      nothing and is not counted.
// The configured limits may be tighter than the COSMOS ones (the group's
// tool: |X| <= 48, |Z| <= 24 mm; 0.05 <= |step| <= 0.375 mm for X and
// 0.300 mm for Z) but never looser: the constructor refuses that. Limits are
// put on the 0.1 um grid inward (travel and step_max rounded down, step_min
// up) so that a clamped value on the grid still satisfies them.

#include <cstdint>

#include "cosmos/protocol.hpp"

namespace mao::cosmos {

struct AxisLimits {
  double travel_mm = 0.0;
  double step_min_mm = 0.0;
  double step_max_mm = 0.0;
};

// The group's tool (mao-45m v0.8.0), FACTS.md section 2.
inline constexpr AxisLimits kCosmosLimitsX{48.0, 0.05, 0.375};
inline constexpr AxisLimits kCosmosLimitsZ{24.0, 0.05, 0.300};

struct AxisLimitCounts {
  std::uint64_t travel_clamped = 0;
  std::uint64_t step_clamped = 0;
  std::uint64_t below_step_min = 0;
};

struct LimitedAxis {
  double offset_mm = 0.0;  // the offset to hold from now on (on the 0.1 um grid)
  bool send = false;       // true: differs from the previous offset, send it
  bool travel_clamped = false;
  bool step_clamped = false;
  bool below_step_min = false;
};

struct LimitedOffsets {
  LimitedAxis x, z;
  bool any_send() const noexcept { return x.send || z.send; }
};

class OffsetLimiter {
 public:
  // Throws std::invalid_argument naming the axis and values when a limit is
  // not finite, not positive, step_min > step_max, or looser than COSMOS's.
  OffsetLimiter(AxisLimits x, AxisLimits z);

  // Limits a requested (x, z) against the previous offsets and makes the
  // result the previous one. Throws std::invalid_argument for NaN / inf
  // (nothing changes then).
  LimitedOffsets apply(double x_mm, double z_mm);

  // The previous offsets become (x, z) (rounded to the grid, clamped to travel):
  // after a failed exchange, to what COSMOS last confirmed.
  void rebase(double x_mm, double z_mm);

  double previous_mm(Axis axis) const noexcept { return axis == Axis::kX ? previous_x_ : previous_z_; }
  const AxisLimits& limits(Axis axis) const noexcept { return axis == Axis::kX ? x_ : z_; }
  const AxisLimitCounts& counts(Axis axis) const noexcept { return axis == Axis::kX ? counts_x_ : counts_z_; }

 private:
  LimitedAxis limit(Axis axis, double requested_mm);

  AxisLimits x_, z_;
  double previous_x_ = 0.0, previous_z_ = 0.0;
  AxisLimitCounts counts_x_, counts_z_;
};

}  // namespace mao::cosmos
