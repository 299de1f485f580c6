// Faults through the distributed system (README, "Faults in scenario files"):
// the scenario player publishes a scenario's faults on mao_fault, the
// simulated EPL source and the simulated drive apply them, the production
// services (controller, homology) report seeing them without applying them,
// and the batch simulator, given the same file, predicts the run: the
// controller holds through a silent sensor exactly where mao-sim holds, and
// a stalled axis stalls in both. Five services as processes, loopback DDS,
// domains 101-102.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "config/loader.hpp"
#include "cosmos_emulator_process.hpp"
#include "dds_layer/entity.hpp"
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

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The paper-fast scenario cut to its first segment (10 w1 on [2, 4) s, T =
// 0.01 s) with three faults: X stalled while w steps, the EPL stream silent
// once the loop has settled, feed r2 invalid at constant w.
std::string faulty_scenario() {
  std::string text = read_file(std::string(MAO_SOURCE_DIR) + "/deploy/scenarios/paper-fast.toml");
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
  ServiceProcess homology("mao-homology", args, logs / "homology.log");
  ServiceProcess actuator("mao-actuator", plus(args, {"--drive-rate", "1000", "--state-rate", "1000"}), logs / "actuator.log");
  ServiceProcess controller("mao-controller", args, logs / "controller.log");
  ServiceProcess bridge("mao-sensor-bridge", args, logs / "sensor-bridge.log");
  ASSERT_TRUE(bus.poll_until(
      [&] {
        for (const char* c : {"homology", "actuator", "controller", "sensor-bridge"}) {
          if (bus.latest_status(c) == nullptr) return false;
        }
        return true;
      },
      20.0))
      << "services did not report; logs in " << logs;
  ServiceProcess player("mao-scenario-player",
                        plus(args, {"--scenario", scenario_file.string(), "--start-delay", "0.5"}),
                        logs / "scenario-player.log");
  // A late joiner on mao_fault (transient-local) sees every fault of the scenario.
  dds_layer::Topic fault_topic(bus.participant(), mao_msg_Fault_desc, dds_layer::kTopicFault);
  ASSERT_TRUE(bus.poll_until([&] { return !bus.disturbances.empty() && bus.disturbances.back().scenario_time_s > 2.95; }, 30.0));
  dds_layer::Reader<mao_msg_Fault> late(bus.participant(), fault_topic, service::fault_qos().get());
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
