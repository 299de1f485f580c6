// The composition host (services/mao_services): the loop's four services
// in one process, each its own participant, by Cyclone's local delivery
// (domains 221-222). Judged as the separate-process loop is judged
// (paper_fast_checks.hpp: the paper's claims and the batch simulator), plus
// what composing must keep: the four are one process; the one-live-instance
// rule still holds against a controller started elsewhere; SIGTERM stops
// every service cleanly (exit 0, each one's last status SHUTDOWN).

#include <gtest/gtest.h>

#include <memory>
#include <set>
#include <string>

#include "../unit/tool_run.hpp"
#include "loop_helpers.hpp"
#include "paper_fast_checks.hpp"
#include "service/service_shell.hpp"
#include "service_process.hpp"
#include "test_bus.hpp"

namespace mao::testing {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> common_args(int domain) {
  return {"--domain", std::to_string(domain), "--profile", "nobeyama45m-paper-fast", "--sample-interval", "0.01",
          "--enable", "--heartbeat", "0.2"};
}

// The latest status of `component` written by process `pid`, or null.
const mao_msg_ComponentStatus* status_of(const TestBus& bus, const std::string& component, std::int64_t pid) {
  for (auto it = bus.statuses.rbegin(); it != bus.statuses.rend(); ++it) {
    if (text(it->service, sizeof it->service) == component && it->pid == pid) return &*it;
  }
  return nullptr;
}

TEST(CompositionHost, PaperFastLoopInOneProcessMatchesTheBatchSimulatorAndStopsCleanly) {
  use_loopback_dds();
  const int domain = 221;
  const auto logs = log_dir("composed-paper-fast");
  TestBus bus(domain);
  ServiceProcess host("mao-services",
                      plus({"--run", "homology,actuator,controller,sensor-bridge"},
                           plus(common_args(domain), {"--actuator", "--drive-rate 1000 --state-rate 1000"})),
                      logs / "services.log");
  ASSERT_TRUE(loop_services_reported(bus, 20.0)) << "services did not report within 20 s; logs in " << logs;
  // One process: the four statuses carry one pid, the host's.
  const std::int64_t pid = host.service_pid();
  ASSERT_GT(pid, 0);
  for (const char* c : {"homology", "actuator", "controller", "sensor-bridge"}) {
    const auto* s = status_of(bus, c, pid);
    ASSERT_NE(s, nullptr) << c << " not reported by the host (pid " << pid << "); logs in " << logs;
    EXPECT_EQ(s->state, mao_msg_STATE_ENABLED) << c;
  }

  ServiceProcess player("mao-scenario-player", plus(common_args(domain), {"--scenario", "paper-fast", "--start-delay", "0.5"}),
                        logs / "scenario-player.log");
  bus.poll_until([&] { return !player.running(); }, 40.0);
  bus.poll_for(0.3);
  expect_paper_fast_run(bus, logs);

  // A second controller, elsewhere, started later: FAULT naming the live one.
  ServiceProcess second("mao-controller", common_args(domain), logs / "second-controller.log");
  const mao_msg_ComponentStatus* refused = nullptr;
  EXPECT_TRUE(bus.poll_until(
      [&] {
        const pid_t p = second.service_pid();
        refused = p > 0 ? status_of(bus, "controller", p) : nullptr;
        return refused != nullptr && refused->state == mao_msg_STATE_FAULT;
      },
      10.0))
      << "logs in " << logs;
  if (refused != nullptr) {
    const std::string reason = text(refused->reason, sizeof refused->reason);
    EXPECT_NE(reason.find("another controller"), std::string::npos) << reason;
    EXPECT_NE(reason.find(std::to_string(pid)), std::string::npos) << "names the host's pid: " << reason;
  }
  const auto* senior = status_of(bus, "controller", pid);
  ASSERT_NE(senior, nullptr);
  EXPECT_EQ(senior->state, mao_msg_STATE_ENABLED) << "the composed controller keeps acting";
  EXPECT_EQ(second.stop(), service::kExitFault);

  // SIGTERM: every service stops cleanly.
  EXPECT_EQ(host.stop(), 0) << "logs in " << logs;
  bus.poll_for(0.5);
  for (const char* c : {"homology", "actuator", "controller", "sensor-bridge"}) {
    const auto* s = status_of(bus, c, pid);
    ASSERT_NE(s, nullptr) << c;
    EXPECT_EQ(s->state, mao_msg_STATE_SHUTDOWN) << c << "'s last status; logs in " << logs;
  }
}

TEST(CompositionHost, ABadCompositionIsRefusedByName) {
  const auto dir = fresh_dir("mao-compose", "bad");
  auto r = run_tool("mao-services", "--run controller,controller --domain 222", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("controller named twice"), std::string::npos) << r.output;
  r = run_tool("mao-services", "--run controler --domain 222", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("unknown service 'controler'"), std::string::npos) << r.output;
  r = run_tool("mao-services", "--run controller --actuator \"--drive-rate 100\" --domain 222", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--actuator: actuator is not in --run"), std::string::npos) << r.output;
  // A service's own bad option stops the host with that service's code and message.
  r = run_tool("mao-services", "--run homology,controller --controller \"--epl-deadline=-1\" --domain 222", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("mao-controller: --epl-deadline -1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("controller exited with code 2: stopping the others"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace mao::testing
