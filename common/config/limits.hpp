#pragma once
// The bounds on every number of mao's configuration files.
//
// Numbers: every number in a profile, a scenario or an offset schedule is
// finite and within +-kMaxMagnitude (1e9), except where +inf means "no
// limit" or "never ends" (travel_limit, step_max, a disturbance's end_s).
// The bound is far above any real value of the loop (gains, lengths in m, mm
// or um, times in s, frequencies in Hz) and far below overflow: the loop
// multiplies a handful of such numbers (a gain by an error by a period, an
// amplitude by a direction by a unit scale of at most 1e6, 2 pi f t), and
// (1e9)^8 = 1e72 is still finite. Derived numbers are held to the same bound:
// each scenario component's largest entry of w (amplitude, ramp reach
// rate x time or rms, times its direction, in the profile's unit). A von
// Karman series has at most kMaxSeriesSamples samples (duration /
// sample_interval_s) and kMaxSeriesComponents sinusoids.

#include <cstdint>

namespace mao::config {

inline constexpr double kMaxMagnitude = 1e9;
inline constexpr double kMaxSeriesSamples = 1e7;       // 80 MB per series
inline constexpr std::uint64_t kMaxSeriesComponents = 100'000;

}  // namespace mao::config
