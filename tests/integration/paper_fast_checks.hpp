#pragma once
// The checks of a run of the time-scaled paper (profile and scenario
// paper-fast, T = 0.01 s) through the distributed loop, observed on a
// TestBus: the paper's claims segment by segment, and the recorded command
// against the batch simulator's. One place for the loopback test
// (services_test) and the several-hosts test (hosts_test).

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <vector>

#include "config/loader.hpp"
#include "loop_helpers.hpp"
#include "sim/batch_simulator.hpp"
#include "test_bus.hpp"

namespace mao::testing {

inline void expect_paper_fast_run(const TestBus& bus, const std::filesystem::path& logs) {
  const double offset_ns = scenario_offset_ns(bus.disturbances);
  const auto run = trajectory(bus.telemetry, offset_ns);
  ASSERT_GT(run.size(), 1500U) << "closed-loop telemetry samples (100 Hz for 18 s); logs in " << logs;

  // The paper's claims at the time scale 1/5 (profile nobeyama45m-paper-fast),
  // averaged over the last 0.3 s of each segment. The expected values are
  // the batch simulator's test values (numpy, tests/unit/paper_scenario_test.cpp);
  // v scales by 1/5. Tolerance 2e-3: the loop is settled there (e^-14), the
  // rest is the distributed loop's timing (state up to 1 ms old).
  const double tol = 2e-3;
  EXPECT_LT(mean_over(run, 3.65, 3.95, &Point::xi).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT((mean_over(run, 3.65, 3.95, &Point::u) - v2(-2.526419492061, -0.61348807051)).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT(mean_over(run, 7.65, 7.95, &Point::xi).cwiseAbs().maxCoeff(), tol);
  Eigen::VectorXd q_w2(5);
  q_w2 << -4.136166871179e-03, 1.993924343110e-03, -1.863738816573, 5.284425105050e-04, 1.866261183427;
  EXPECT_LT((mean_over(run, 7.65, 7.95, &Point::q) - q_w2).cwiseAbs().maxCoeff(), tol);  // w2 not in Image M
  // 20 w1: u_1 at -u_bar = -4, v_1 = u_bar / k_i = 4 / 7.85, xi_1 = 1.0528.
  for (const auto& p : run) {
    if (p.t > 10.5 && p.t < 11.95) {
      EXPECT_EQ(p.u(0), -4.0) << "t = " << p.t;
    }
  }
  EXPECT_NEAR(mean_over(run, 11.65, 11.95, &Point::v)(0), 4.0 / 7.85, tol);
  EXPECT_NEAR(mean_over(run, 11.65, 11.95, &Point::xi)(0), 1.052838984122, tol);
  // 20 w2: both axes saturated.
  EXPECT_LT((mean_over(run, 15.65, 15.95, &Point::u) - v2(-4.0, -4.0)).cwiseAbs().maxCoeff(), 1e-12);
  // Back to zero at the end.
  EXPECT_LT(mean_over(run, 17.6, 17.95, &Point::u).cwiseAbs().maxCoeff(), tol);

  // The recorded trajectory against the batch simulator at the same step.
  auto profile = config::load_profile("nobeyama45m-paper-fast");
  profile.sample_interval_s = 0.01;
  const auto scenario = config::load_scenario("paper-fast", profile);
  sim::BatchSimulator batch(profile, scenario, 0.01);
  std::vector<Eigen::VectorXd> batch_u;
  while (!batch.done()) batch_u.push_back(batch.advance().control->u);
  // A late sample makes the controller (or the actuator) hold for a period:
  // the loop's defined answer, which the batch simulator does not have. Held
  // instants (scenario time) and the 0.5 s after them - four time constants
  // of the slowest mode (k_i = 7.85/s), a hold's trace then below 2 % - are
  // left out of the comparisons with the batch run. Holds are counted and
  // printed, not bounded: how often inputs are late is the host's timing
  // (a loaded 2-core VM gave 118 in 1800 samples), the hold is what the loop
  // promises then. What is judged is that enough is left to compare: at
  // least half of the transient samples and of the settled ones.
  std::vector<double> holds;
  for (const auto& s : bus.telemetry) {
    if (s.mode == mao_msg_MODE_HOLD) holds.push_back((static_cast<double>(s.source_time_ns) - offset_ns) * 1e-9);
  }
  std::size_t held_samples = 0;  // controller samples in HOLD, and actuator holds (each counted once)
  for (const double h : holds) held_samples += (h > 0.1 && h < 17.9) ? 1 : 0;
  bool was_holding = false;
  for (const auto& s : bus.states) {
    const bool holding = s.holding && s.command_sequence > 0;  // before the first command it holds anyway
    const double t = (static_cast<double>(s.source_time_ns) - offset_ns) * 1e-9;
    if (holding) holds.push_back(t);
    if (holding && !was_holding && t > 0.1 && t < 17.9) ++held_samples;
    was_holding = holding;
  }
  // The batch simulator's u at scenario time t, interpolated between its samples.
  const auto batch_at = [&](double t) -> Eigen::VectorXd {
    const double k = std::clamp(t / 0.01, 0.0, static_cast<double>(batch_u.size() - 2));
    const auto i = static_cast<std::size_t>(k);
    const double s = k - static_cast<double>(i);
    return (1.0 - s) * batch_u[i] + s * batch_u[i + 1];
  };
  // Compared: every closed-loop sample from 30 ms after a step of w to 30 ms
  // before the next (within 30 ms the two loops see the step at different
  // instants: the player's 10 ms period, DDS delivery), not near a hold.
  constexpr int kSegments = 9;  // steps of w every 2 s (paper-fast)
  std::vector<std::vector<const Point*>> compared(kSegments);
  double worst_settled = 0.0;
  std::size_t after_hold = 0, candidates = 0, settled_candidates = 0, settled_compared = 0;
  for (const auto& p : run) {
    if (p.t < 0.1 || p.t > 17.9) continue;
    const double into_segment = std::fmod(p.t, 2.0);
    if (into_segment < 0.03 || into_segment > 1.97) continue;
    const bool near_hold =
        std::any_of(holds.begin(), holds.end(), [&](double h) { return p.t >= h - 0.011 && p.t <= h + 0.5; });
    ++candidates;
    if (into_segment > 1.5) {
      ++settled_candidates;
      if (!near_hold) {
        ++settled_compared;
        worst_settled = std::max(worst_settled, (p.u - batch_at(p.t)).cwiseAbs().maxCoeff());
      }
    }
    if (near_hold) {
      ++after_hold;
      continue;
    }
    compared[std::min(kSegments - 1, static_cast<int>(p.t / 2.0))].push_back(&p);
  }
  // A step of w reaches the sensor bridge when the player's next tick
  // publishes it and DDS delivers it: on a loaded host tens of ms after the
  // batch simulator's instant (a flake once: 0.68 at a step seen late). The
  // loop is time-invariant and settled before each step, so a step seen d
  // later gives the same transient d later: each segment is compared with
  // the batch run shifted by its own d (0..kMaxShift, the best fit), and d
  // is reported, not judged - it is the host's timing, not the loop's.
  constexpr double kMaxShift = 0.2;  // s, 20 periods
  double worst = 0.0, worst_unshifted = 0.0, largest_shift = 0.0;
  for (const auto& points : compared) {
    if (points.empty()) continue;
    double best = INFINITY, best_shift = 0.0;
    for (double d = 0.0; d <= kMaxShift + 1e-9; d += 0.001) {
      double m = 0.0;
      for (const Point* p : points) {
        m = std::max(m, (p->u - batch_at(p->t - d)).cwiseAbs().maxCoeff());
        if (m >= best) break;
      }
      if (d == 0.0) worst_unshifted = std::max(worst_unshifted, m);
      if (m < best) {
        best = m;
        best_shift = d;
      }
    }
    worst = std::max(worst, best);
    largest_shift = std::max(largest_shift, best_shift);
  }
  // Stated tolerances: in the last quarter of every 2 s segment within 5e-3
  // (no shift: settled there; not within 0.5 s after a hold); anywhere else (transients, where the
  // distributed loop's timing shows: samples are not on the batch grid, the
  // state is up to 1 ms old) within 0.5, an eighth of u_bar, of the batch
  // run shifted by the segment's delay.
  EXPECT_GE(2 * (candidates - after_hold), candidates)
      << held_samples << " holds left too little to compare (" << after_hold << " of " << candidates << " samples near one)";
  EXPECT_GE(2 * settled_compared, settled_candidates) << held_samples << " holds left too few settled samples";
  EXPECT_LT(worst_settled, 5e-3);
  EXPECT_LT(worst, 0.5) << "unshifted " << worst_unshifted << ", largest shift " << largest_shift << " s";
  std::cout << "distributed vs batch: max |du| " << worst << " in transients (with each segment's delay, at most "
            << largest_shift << " s; " << worst_unshifted << " without), " << worst_settled << " settled; "
            << held_samples << " holds, " << after_hold << " samples within 0.5 s after one not compared\n";
}

}  // namespace mao::testing
