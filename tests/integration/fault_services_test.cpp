// Faults through the distributed system (README, "Faults in scenario files"):
// the scenario player publishes a scenario's faults on mao_fault, the
// simulated EPL source and the simulated drive apply them, the production
// services (controller, homology) report seeing them without applying them,
// and the batch simulator, given the same file, predicts the run: the
// controller holds through a silent sensor exactly where mao-sim holds, and
// a stalled axis stalls in both; and the emulators apply theirs. Services as
// processes, loopback DDS, domains 101, 102 and 190 (the correlator emulator's
// faults: correlator_fault_test.cpp, a `rate` test).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "config/loader.hpp"
#include "../unit/read_file.hpp"
#include "cosmos_emulator_process.hpp"
#include "dds_layer/clock.hpp"
#include "dds_layer/endpoints.hpp"
#include "dds_layer/topics.hpp"
#include "loop_helpers.hpp"
#include "service/fault_feed.hpp"
#include "service_process.hpp"
#include "sim/batch_simulator.hpp"
#include "test_bus.hpp"

namespace mao::testing {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> common_args(int domain) {
  return {"--domain", std::to_string(domain), "--profile", "nobeyama45m-paper-fast", "--enable", "--heartbeat", "0.2"};
}


// The paper-fast scenario cut to its first segment (10 w1 on [2, 4) s, T =
// 0.01 s) with three faults: X stalled while w steps, the EPL stream silent
// once the loop has settled, feed r2 invalid at constant w.
std::string faulty_scenario() {
  std::string text = testing::deploy_file("scenarios/paper-fast.toml");
  const std::string from = "duration_s = 18.0";
  text.replace(text.find(from), from.size(), "duration_s = 4.6");
  const std::string name = "name = \"paper-fast\"";
  text.replace(text.find(name), name.size(), "name = \"paper-fast-faults\"");
  return text + R"(
[[fault]]
id = "stall-x"
kind = "axis-stalled"
target = "axis:X"
start_s = 2.0
end_s = 2.4

[[fault]]
id = "silent"
kind = "sensor-silent"
start_s = 2.9
end_s = 3.1

[[fault]]
id = "dropout-r2"
kind = "feed-invalid"
target = "radiator:r2"
start_s = 3.4
end_s = 3.8
)";
}

// The four loop services, the drive and its state at 1 kHz.
struct LoopProcesses {
  LoopProcesses(const std::vector<std::string>& args, const fs::path& logs)
      : homology("mao-homology", args, logs / "homology.log"),
        actuator("mao-actuator", plus(args, {"--drive-rate", "1000", "--state-rate", "1000"}), logs / "actuator.log"),
        // --epl-takeover 0.1 (10 periods): a sequence-reset fault is a new
        // EPL incarnation in the same process, followed once the old one has
        // been silent that long (issue 24: take-over needs evidence; the
        // default, 3 heartbeats = 0.6 s, outlasts these scenarios).
        controller("mao-controller", plus(args, {"--epl-takeover", "0.1"}), logs / "controller.log"),
        bridge("mao-sensor-bridge", args, logs / "sensor-bridge.log") {}
  ServiceProcess homology, actuator, controller, bridge;
};

struct Batch {
  std::vector<Eigen::VectorXd> u, p;
  std::vector<bool> stepped;
};
Batch batch_run(const scenario::Scenario& scenario, const control::TelescopeProfile& profile) {
  sim::BatchSimulator sut(profile, scenario, 0.01);
  Batch b;
  while (!sut.done()) {
    const auto& s = sut.advance();
    b.u.push_back(s.control->u);
    b.p.push_back(s.p);
    b.stepped.push_back(s.controller_stepped);
  }
  return b;
}

Eigen::VectorXd batch_at(const std::vector<Eigen::VectorXd>& series, double t) {
  const double k = std::clamp(t / 0.01, 0.0, static_cast<double>(series.size() - 2));
  const auto i = static_cast<std::size_t>(k);
  const double s = k - static_cast<double>(i);
  return (1.0 - s) * series[i] + s * series[i + 1];
}

TEST(FaultsThroughTheServices, TheBatchSimulatorPredictsAStallASilentSensorAndADropout) {
  use_loopback_dds();
  const int domain = 101;
  const auto logs = log_dir("faults-services");
  const fs::path scenario_file = logs / "paper-fast-faults.toml";
  std::ofstream(scenario_file) << faulty_scenario();
  TestBus bus(domain);
  const auto args = common_args(domain);
  const LoopProcesses loop(args, logs);
  ASSERT_TRUE(loop_services_reported(bus, 20.0)) << "services did not report; logs in " << logs;
  ServiceProcess player("mao-scenario-player",
                        plus(args, {"--scenario", scenario_file.string(), "--start-delay", "0.5"}),
                        logs / "scenario-player.log");
  // A late joiner on mao_fault (transient-local) sees every fault of the scenario.
  ASSERT_TRUE(bus.poll_until([&] { return !bus.disturbances.empty() && bus.disturbances.back().scenario_time_s > 2.95; }, 30.0));
  dds_layer::Reader<mao_msg_Fault> late(bus.participant(), service::fault_qos());
  // While the sensor is silent: the controller says why (input_late, "EPL samples late").
  const bool late_reported = bus.poll_until(
      [&] {
        const auto* s = bus.latest_status("controller");
        return s != nullptr && s->input_late && std::string(s->reason).find("EPL samples late") != std::string::npos;
      },
      1.0);
  EXPECT_TRUE(late_reported) << "the controller did not report the silent sensor; logs in " << logs;
  bus.poll_until([&] { return !player.running(); }, 20.0);
  bus.poll_for(0.3);
  std::vector<std::string> ids;
  late.take_each([&](const mao_msg_Fault& f) { ids.push_back(text(f.fault_id, sizeof f.fault_id)); });
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(ids, (std::vector<std::string>{"dropout-r2", "silent", "stall-x"}));

  // Production paths saw the faults and did not apply them; the simulated parts did.
  const auto detail = [&](const char* c) {
    const auto* s = bus.latest_status(c);
    return s == nullptr ? std::string("(none)") : std::string(s->detail);
  };
  EXPECT_NE(detail("controller").find("faults_seen=3, not applied"), std::string::npos) << detail("controller");
  EXPECT_NE(detail("homology").find("faults_seen=3, not applied"), std::string::npos) << detail("homology");
  EXPECT_NE(detail("sensor-bridge").find("faults=2/3"), std::string::npos) << detail("sensor-bridge");
  EXPECT_NE(detail("actuator").find("faults=1/3"), std::string::npos) << detail("actuator");
  EXPECT_NE(read_file((logs / "controller.log").string()).find("not applied (controller is a production path"),
            std::string::npos);

  const double offset_ns = scenario_offset_ns(bus.disturbances);
  const auto scenario_t = [&](std::int64_t ns) { return (static_cast<double>(ns) - offset_ns) * 1e-9; };
  auto profile = config::load_profile("nobeyama45m-paper-fast");
  const auto scenario = config::parse_scenario(faulty_scenario(), scenario_file.string(), profile);
  const Batch batch = batch_run(scenario, profile);

  // The silent sensor: no EPL sample, no command in (2.9, 3.1) in either; the
  // actuator's target is held; the command held is
  // the batch simulator's held one within 0.05.
  double held_target_spread = 0.0;
  Eigen::VectorXd held_target;
  for (const auto& s : bus.states) {
    const double t = scenario_t(s.source_time_ns);
    if (t < 2.93 || t > 3.08) continue;
    const Eigen::VectorXd target = Eigen::Map<const Eigen::VectorXd>(s.target_m, 2);
    if (held_target.size() == 0) held_target = target;
    held_target_spread = std::max(held_target_spread, (target - held_target).cwiseAbs().maxCoeff());
  }
  ASSERT_GT(held_target.size(), 0) << "no actuator state during the silence";
  // (The actuator holds the drive where it is after its 2 T command deadline:
  // the settled position, within 1e-9 of the last command.)
  EXPECT_LT(held_target_spread, 1e-9) << "the command moved while the sensor was silent";
  for (const auto& e : bus.epls) {
    const double t = scenario_t(e.source_time_ns);
    EXPECT_FALSE(t > 2.91 && t < 3.09) << "an EPL sample at t = " << t << " in the silent window";
  }
  for (std::size_t k = 291; k < 310; ++k) EXPECT_FALSE(batch.stepped[k]) << "batch stepped at step " << k;
  EXPECT_LT((held_target - batch_at(batch.u, 3.0)).cwiseAbs().maxCoeff(), 0.05) << "held command vs batch";

  // The stall: X's position does not move in (2.0, 2.4) in either run, Z does.
  double x_spread = 0.0, z_range = 0.0;
  double x_ref = NAN, z_min = INFINITY, z_max = -INFINITY;
  for (const auto& s : bus.states) {
    const double t = scenario_t(s.source_time_ns);
    if (t < 2.02 || t > 2.38) continue;
    if (std::isnan(x_ref)) x_ref = s.p_m[1];
    x_spread = std::max(x_spread, std::abs(s.p_m[1] - x_ref));
    z_min = std::min(z_min, s.p_m[0]);
    z_max = std::max(z_max, s.p_m[0]);
  }
  z_range = z_max - z_min;
  EXPECT_EQ(x_spread, 0.0) << "the stalled axis moved";
  EXPECT_GT(z_range, 1.0) << "Z should follow the 10 w1 step";
  for (std::size_t k = 202; k <= 240; ++k) EXPECT_EQ(batch.p[k](1), batch.p[201](1)) << "batch X moved at step " << k;
  EXPECT_NEAR(x_ref, batch.p[201](1), 0.01) << "where X stalled";

  // u against the batch simulator over the whole run, except within 30 ms of
  // the step of w and of each fault window's edges (the two loops see an
  // instant 0..10 ms apart): within 0.5 in transients (the tolerance of
  // DistributedLoop.PaperScenario..., the loop's own timing), within 5e-3 in
  // [3.8, 3.95] where the loop has settled after every fault, and the dropout
  // of r2 at constant w moves u by less than 5e-3 from the batch.
  const auto run = trajectory(bus.telemetry, offset_ns);
  ASSERT_GT(run.size(), 300U) << "closed-loop telemetry; logs in " << logs;
  const double edges[] = {2.0, 2.4, 2.9, 3.1, 3.4, 3.8, 4.0};
  double worst = 0.0, worst_settled = 0.0, worst_dropout = 0.0;
  for (const auto& p : run) {
    if (p.t < 0.1 || p.t > 4.5) continue;
    if (std::any_of(std::begin(edges), std::end(edges), [&](double e) { return std::abs(p.t - e) < 0.03; })) continue;
    const double d = (p.u - batch_at(batch.u, p.t)).cwiseAbs().maxCoeff();
    worst = std::max(worst, d);
    if (p.t > 3.8 && p.t < 3.95) worst_settled = std::max(worst_settled, d);
    if (p.t > 3.5 && p.t < 3.77) worst_dropout = std::max(worst_dropout, d);
  }
  EXPECT_LT(worst, 0.5);
  EXPECT_LT(worst_settled, 5e-3);
  EXPECT_LT(worst_dropout, 5e-3);
  std::cout << "faults, distributed vs batch: max |du| " << worst << " overall, " << worst_dropout
            << " during the dropout, " << worst_settled << " settled; X stalled at " << x_ref << " (batch "
            << batch.p[201](1) << "), held command vs batch "
            << (held_target - batch_at(batch.u, 3.0)).cwiseAbs().maxCoeff() << "\n";
}

// Ten more kinds through the processes (each unit-tested in fault_test, and
// one scenario each in the standard campaign): the simulated EPL source and
// the simulated drive apply them, each only to its target, one scenario,
// windows apart, at 10 w1 from 0.5 s (settled by 1.5 s). The EPL checks use
// the insuppressible part r = (I - Pi) y, Pi = M M^+: y = M p + w (homology
// zero), the loop moves y only within Image(M), so at constant w a change of
// r is the fault's own, (I - Pi) times the change it made to y, exactly,
// whatever the loop does.
std::string ten_kinds_scenario() {
  return R"(name = "ten-kinds"
length_unit = "arbitrary"
duration_s = 5.2
radiator_count = 5

[directions]
w1 = [0.435, 0.302, 0.302, 0.376, 0.698]

[[disturbance]]
kind = "step"
start_s = 0.5
direction = "w1"
amplitude = 10.0

[elevation]
constant_deg = 45.0

[[fault]]
id = "bias-r3"
kind = "feed-bias"
target = "radiator:r3"
start_s = 1.5
end_s = 1.8
bias = 0.5

[[fault]]
id = "slow-z"
kind = "drive-slow"
target = "axis:Z"
start_s = 1.5
end_s = 1.8
factor = 20

[[fault]]
id = "drift-r4"
kind = "feed-drift"
target = "radiator:r4"
start_s = 2.0
end_s = 2.3
rate_per_s = 2.0

[[fault]]
id = "frozen-r5"
kind = "feed-frozen"
target = "radiator:r5"
start_s = 3.2
end_s = 3.5

[[fault]]
id = "nan-r2"
kind = "feed-nonfinite"
target = "radiator:r2"
start_s = 2.5
end_s = 2.6

[[fault]]
id = "spikes-r1"
kind = "feed-spikes"
target = "radiator:r1"
start_s = 2.8
end_s = 3.0
amplitude = 1.0
every = 4

[[fault]]
id = "travel-z"
kind = "travel-reduced"
target = "axis:Z"
start_s = 3.2
end_s = 3.5
limit = 1.0

[[fault]]
id = "skew"
kind = "timestamp-skew"
start_s = 3.7
end_s = 3.8
offset_s = 0.5

[[fault]]
id = "jump"
kind = "timestamp-jump"
start_s = 3.95
offset_s = 1000

[[fault]]
id = "drive-fault"
kind = "drive-fault"
start_s = 4.1
end_s = 4.4

[[fault]]
id = "lost"
kind = "commands-lost"
start_s = 4.5
end_s = 4.65
fraction = 1.0

[[fault]]
id = "reset"
kind = "sequence-reset"
start_s = 4.8
)";
}

long long after_key(const std::string& text, const std::string& key) {
  const auto at = text.find(key);
  if (at == std::string::npos) return -1;
  return std::atoll(text.c_str() + at + key.size());
}

TEST(FaultsThroughTheServices, TenMoreKindsActOnTheirTargetsOnly) {
  use_loopback_dds();
  const int domain = 190;
  const auto logs = log_dir("faults-ten-kinds");
  const fs::path scenario_file = logs / "ten-kinds.toml";
  std::ofstream(scenario_file) << ten_kinds_scenario();
  TestBus bus(domain);
  const auto args = common_args(domain);
  const LoopProcesses loop(args, logs);
  ASSERT_TRUE(loop_services_reported(bus, 20.0)) << "services did not report; logs in " << logs;
  ServiceProcess player("mao-scenario-player", plus(args, {"--scenario", scenario_file.string(), "--start-delay", "0.5"}),
                        logs / "scenario-player.log");
  // The drive in FAULT: the actuator says so while it lasts.
  bool drive_fault_said = false;
  ASSERT_TRUE(bus.poll_until([&] { return !bus.disturbances.empty() && bus.disturbances.back().scenario_time_s > 4.15; }, 30.0))
      << "logs in " << logs;
  drive_fault_said = bus.poll_until(
      [&] {
        const auto* s = bus.latest_status("actuator");
        return s != nullptr && s->input_late && std::string(s->reason).find("drive in FAULT") != std::string::npos;
      },
      0.3);
  bus.poll_until([&] { return !player.running(); }, 20.0);
  bus.poll_for(0.3);
  EXPECT_TRUE(drive_fault_said) << "the actuator did not say the drive was in FAULT; logs in " << logs;

  const double offset_ns = scenario_offset_ns(bus.disturbances);
  const auto scenario_t = [&](std::int64_t ns) { return (static_cast<double>(ns) - offset_ns) * 1e-9; };
  const auto profile = config::load_profile("nobeyama45m-paper-fast");
  const Eigen::MatrixXd& M = profile.measurement_matrix;
  const Eigen::MatrixXd I_Pi =
      Eigen::MatrixXd::Identity(5, 5) - M * (M.transpose() * M).ldlt().solve(M.transpose());
  struct Epl {
    double t;
    Eigen::VectorXd y;
    bool valid2;
    std::uint64_t sequence, incarnation;
  };
  std::vector<Epl> epl;
  for (const auto& e : bus.epls) {
    epl.push_back({scenario_t(e.source_time_ns), Eigen::Map<const Eigen::VectorXd>(e.epl_m, 5), e.valid[1] != 0,
                   e.sequence_number, e.writer_incarnation});
  }
  ASSERT_GT(epl.size(), 400U) << "logs in " << logs;
  const auto last_before = [&](double t) {
    const Epl* best = nullptr;
    for (const auto& e : epl) {
      if (e.t < t && e.t > t - 0.05 && (best == nullptr || e.t > best->t)) best = &e;
    }
    return best;
  };
  const auto first_from = [&](double t) {
    const Epl* best = nullptr;
    for (const auto& e : epl) {
      if (e.t >= t && e.t < t + 0.05 && (best == nullptr || e.t < best->t)) best = &e;
    }
    return best;
  };
  const Eigen::VectorXd e3 = Eigen::VectorXd::Unit(5, 2), e4 = Eigen::VectorXd::Unit(5, 3);

  // feed-bias r3 +0.5 on [1.5, 1.8): r jumps by (I - Pi) 0.5 e3 at the onset
  // and back at the end (the loop answers within Image(M) only).
  {
    // 5 ms from each edge: the bridge judges the edge on the player's clock,
    // this test on the disturbance samples' (within a millisecond).
    const auto *a = last_before(1.495), *b = first_from(1.505), *c = last_before(1.795), *d = first_from(1.805);
    ASSERT_TRUE(a && b && c && d) << "EPL samples around the bias window";
    EXPECT_LT((I_Pi * (b->y - a->y) - I_Pi * e3 * 0.5).cwiseAbs().maxCoeff(), 1e-9) << "bias onset";
    EXPECT_LT((I_Pi * (d->y - c->y) + I_Pi * e3 * 0.5).cwiseAbs().maxCoeff(), 1e-9) << "bias end";
  }
  // feed-drift r4 at 2/s on [2.0, 2.3): r moves by (I - Pi) e4 x 2 x dt.
  {
    const Epl *first = nullptr, *last = nullptr;
    for (const auto& e : epl) {
      if (e.t < 2.005 || e.t >= 2.295) continue;
      if (first == nullptr || e.t < first->t) first = &e;
      if (last == nullptr || e.t > last->t) last = &e;
    }
    ASSERT_TRUE(first && last && last->t - first->t > 0.2);
    EXPECT_LT((I_Pi * (last->y - first->y) - I_Pi * e4 * 2.0 * (last->t - first->t)).cwiseAbs().maxCoeff(), 2e-3)
        << "drift: within the samples' time stamps' jitter (1 ms x 2 / s)";
  }
  // feed-frozen r5 on [3.2, 3.5), while Z is limited (below): r5 keeps one
  // value while r1 (free) moves with the loop.
  {
    const Epl* first = nullptr;
    double r1_min = INFINITY, r1_max = -INFINITY;
    for (const auto& e : epl) {
      if (e.t < 3.205 || e.t >= 3.495) continue;
      if (first == nullptr) first = &e;
      EXPECT_EQ(e.y(4), first->y(4)) << "r5 not frozen at t = " << e.t;
      r1_min = std::min(r1_min, e.y(0));
      r1_max = std::max(r1_max, e.y(0));
    }
    ASSERT_NE(first, nullptr);
    EXPECT_GT(r1_max - r1_min, 0.1) << "r1 should move with the loop while r5 is frozen";
  }
  // feed-nonfinite r2 on [2.5, 2.6): NaN, still marked valid, others finite;
  // the controller leaves r2 out and goes on commanding.
  int nan_samples = 0, commands_nan = 0;
  for (const auto& e : epl) {
    if (e.t < 2.505 || e.t >= 2.595) continue;
    ++nan_samples;
    EXPECT_TRUE(std::isnan(e.y(1)) && e.valid2) << "r2 at t = " << e.t;
    EXPECT_TRUE(std::isfinite(e.y(0)) && std::isfinite(e.y(2)) && std::isfinite(e.y(3)) && std::isfinite(e.y(4)));
  }
  const auto commands_in = [&](double t0, double t1) {
    int n = 0;
    for (const auto& t : bus.telemetry) {
      const double ts = scenario_t(t.source_time_ns);
      n += t.mode == mao_msg_MODE_CLOSED_LOOP && ts >= t0 && ts < t1 ? 1 : 0;
    }
    return n;
  };
  commands_nan = commands_in(2.5, 2.6);
  EXPECT_GE(nan_samples, 8);
  EXPECT_GE(commands_nan, 8) << "the controller should leave r2 out, not hold";
  // feed-spikes r1 +1.0 on every 4th sample of [2.8, 3.0): r steps by
  // (I - Pi) e1 up at each spike and down after it: 20 samples, 5 spikes.
  {
    int spikes = 0;
    const Eigen::VectorXd e1 = Eigen::VectorXd::Unit(5, 0);
    const Epl* previous = nullptr;
    for (const auto& e : epl) {
      if (e.t < 2.75 || e.t >= 3.05) continue;
      if (previous != nullptr && (I_Pi * (e.y - previous->y) - I_Pi * e1).cwiseAbs().maxCoeff() < 1e-9) ++spikes;
      previous = &e;
    }
    EXPECT_GE(spikes, 4);
    EXPECT_LE(spikes, 6);
  }
  // travel-reduced Z to 1.0 on [3.2, 3.5): the drive's goal is clamped to
  // +-1.0, so |Z| (about 2.5 before) goes to 1.0 with tau = 0.04 s and never
  // inside it: from 5 tau on within (|Z(3.2)| - 1) exp(-5) of it (+10 % for
  // the states' stamps).
  double z_before = 0.0, z_worst = 0.0, z_least = INFINITY;
  for (const auto& s : bus.states) {
    const double t = scenario_t(s.source_time_ns);
    if (t > 3.05 && t < 3.15) z_before = std::max(z_before, std::abs(s.p_m[0]));
    if (t > 3.40 && t < 3.49) z_worst = std::max(z_worst, std::abs(s.p_m[0]));
    if (t > 3.21 && t < 3.49) z_least = std::min(z_least, std::abs(s.p_m[0]));
  }
  EXPECT_GT(z_before, 1.5);
  EXPECT_LE(z_worst, 1.0 + 1.1 * (z_before - 1.0) * std::exp(-5.0));
  EXPECT_GE(z_least, 1.0 - 1e-9);
  // drive-slow Z x 20 on [1.5, 1.8): between two drive states with the same
  // target, (p2 - target) = (p1 - target) exp(-dt / tau): tau = 0.8 s in the
  // window (0.04 x 20), 0.04 s after it while Z catches up.
  {
    std::vector<double> in, after;
    const mao_msg_SubreflectorState* prev = nullptr;
    for (const auto& s : bus.states) {
      if (prev != nullptr && s.target_m[0] == prev->target_m[0]) {
        const double t = scenario_t(s.source_time_ns);
        const double a = prev->p_m[0] - prev->target_m[0], b = s.p_m[0] - s.target_m[0];
        const double dt = static_cast<double>(s.source_time_ns - prev->source_time_ns) * 1e-9;
        if (std::abs(a) > 1e-3 && std::abs(b) > 1e-3 && a * b > 0 && b != a && dt > 2e-4) {
          const double tau = -dt / std::log(b / a);
          if (t > 1.52 && t < 1.78) in.push_back(tau);
          if (t > 1.81 && t < 1.9) after.push_back(tau);
        }
      }
      prev = &s;
    }
    const auto median = [](std::vector<double> v) {
      if (v.empty()) return std::nan("");
      std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
      return v[v.size() / 2];
    };
    // The states' stamps are taken after the drive steps, within the tick's jitter: 25 %.
    EXPECT_NEAR(median(in), 0.8, 0.2) << in.size() << " pairs";
    EXPECT_NEAR(median(after), 0.04, 0.01) << after.size() << " pairs";
  }
  // drive-fault on [4.1, 4.4): no axis moves.
  {
    const mao_msg_SubreflectorState* first = nullptr;
    for (const auto& s : bus.states) {
      const double t = scenario_t(s.source_time_ns);
      if (t < 4.12 || t >= 4.39) continue;
      if (first == nullptr) first = &s;
      EXPECT_EQ(s.p_m[0], first->p_m[0]);
      EXPECT_EQ(s.p_m[1], first->p_m[1]);
    }
    EXPECT_NE(first, nullptr);
  }
  // timestamp-skew +0.5 s on [3.7, 3.8) and the +1000 s jump at 3.95: the
  // controller refuses each as from the future (10 + 1) and goes on.
  const auto* c = bus.latest_status("controller");
  ASSERT_NE(c, nullptr);
  const std::string cdetail(c->detail);
  const long long future = after_key(cdetail.substr(cdetail.find("epl_refused=")), "future=");
  EXPECT_GE(future, 10) << cdetail;
  EXPECT_LE(future, 12) << cdetail;
  EXPECT_GE(commands_in(3.97, 4.05), 6) << "the loop goes on after the jump";
  // commands-lost (all) on [4.5, 4.65): 15 commands received and lost.
  const auto* a = bus.latest_status("actuator");
  ASSERT_NE(a, nullptr);
  const long long lost = after_key(a->detail, "commands_lost=");
  EXPECT_GE(lost, 13) << a->detail;
  EXPECT_LE(lost, 17) << a->detail;
  // sequence-reset at 4.8: a new writer incarnation, sequence from 1, and
  // the controller follows it once the old one has been silent for its
  // --epl-takeover (0.1 s), holding meanwhile.
  {
    const auto *before = last_before(4.8), *after = first_from(4.8);
    ASSERT_TRUE(before && after);
    EXPECT_NE(after->incarnation, before->incarnation);
    EXPECT_EQ(after->sequence, 1U);
    EXPECT_GE(commands_in(4.95, 5.15), 20) << "the controller should accept the new writer after its take-over time";
  }
  std::cout << "ten kinds: " << nan_samples << " NaN samples with " << commands_nan << " commands, future refused "
            << future << ", commands lost " << lost << ", Z within " << z_worst << " (before " << z_before << ")\n";
}

// mao-cosmos-emulator follows mao_fault (--faults-domain) and applies the
// cosmos-* faults at the scenario's time: a pushsub refused in the refuse
// window (pullwte still answered), replies 0.3 s late in the late window,
// normal before and after.
TEST(FaultsThroughTheServices, TheCosmosEmulatorAppliesTheScenariosCosmosFaults) {
  use_loopback_dds();
  const int domain = 102;
  const auto logs = log_dir("faults-cosmos");
  const fs::path scenario_file = logs / "cosmos-faults.toml";
  std::ofstream(scenario_file) << R"(
name = "cosmos-faults"
length_unit = "arbitrary"
duration_s = 4.0
radiator_count = 5

[elevation]
constant_deg = 45.0

[[fault]]
kind = "cosmos-refuse"
start_s = 1.0
end_s = 2.0

[[fault]]
kind = "cosmos-late"
start_s = 2.5
end_s = 3.5
delay_s = 0.3
)";
  CosmosEmulatorProcess emulator(logs / "cosmos-emulator.log", {"--faults-domain", std::to_string(domain)});
  TestBus bus(domain);
  ServiceProcess player("mao-scenario-player",
                        plus(common_args(domain), {"--scenario", scenario_file.string(), "--start-delay", "0.5"}),
                        logs / "scenario-player.log");
  const auto at = [&](double t) {
    return bus.poll_until([&] { return !bus.disturbances.empty() && bus.disturbances.back().scenario_time_s > t; }, 15.0);
  };
  ASSERT_TRUE(at(0.3)) << "the player did not start; logs in " << logs;
  EXPECT_EQ(emulator.control("pushsub x 0.1000").rfind("pushsub: set x 0.1000", 0), 0u);
  ASSERT_TRUE(at(1.3));
  EXPECT_EQ(emulator.control("pushsub x 0.2000"), "error: pushsub refused (scenario fault)");
  EXPECT_EQ(emulator.control("pullwte").rfind("wte: ", 0), 0u);
  ASSERT_TRUE(at(2.2));
  EXPECT_EQ(emulator.control("pushsub x 0.2000").rfind("pushsub: set x 0.2000", 0), 0u);
  const auto timed = [&] {
    const auto t0 = std::chrono::steady_clock::now();
    const std::string reply = emulator.control("pullwte");
    EXPECT_EQ(reply.rfind("wte: ", 0), 0u) << reply;
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const double before = timed();
  ASSERT_TRUE(at(2.8));
  const double late = timed();
  EXPECT_LT(before, 0.2);
  EXPECT_GE(late, 0.3);
  EXPECT_LT(late, 1.0);
  EXPECT_TRUE(emulator.log_contains("fault f")) << "the emulator did not report the faults";
  EXPECT_TRUE(emulator.log_contains("fault refuse at request"));
  std::cout << "COSMOS faults: pullwte " << before << " s before, " << late << " s in the late window\n";
}

}  // namespace
}  // namespace mao::testing
