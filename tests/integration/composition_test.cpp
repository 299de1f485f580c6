// The composition host (services/mao_services): the loop's four services
// in one process, each its own participant, by Cyclone's local delivery
// (domains 221-222). Judged as the separate-process loop is judged
// (paper_fast_checks.hpp: the paper's claims and the batch simulator), plus
// what composing must keep: the four are one process; the one-live-instance
// rule still holds against a controller started elsewhere; SIGTERM stops
// every service cleanly (exit 0, each one's last status SHUTDOWN). The loop
// is composed as a site file asks for (compose = true): from the unit
// mao-site writes, started as systemd would start it.

#include <gtest/gtest.h>

#include <memory>
#include <set>
#include <string>

#include "../unit/tool_run.hpp"
#include "instance_env.hpp"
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

constexpr const char* kLoopServices[] = {"homology", "actuator", "controller", "sensor-bridge"};

// The loop's four services run by `host` (one process: their statuses carry
// its pid, all ENABLED), then the paper-fast scenario played by a separate
// scenario player, judged as the separate-process loop is.
void expect_composed_loop_runs_paper_fast(TestBus& bus, const ServiceProcess& host, int domain,
                                          const fs::path& logs) {
  ASSERT_TRUE(loop_services_reported(bus, 20.0)) << "services did not report within 20 s; logs in " << logs;
  const std::int64_t pid = host.service_pid();
  ASSERT_GT(pid, 0);
  for (const char* c : kLoopServices) {
    const auto* s = status_of(bus, c, pid);
    ASSERT_NE(s, nullptr) << c << " not reported by the host (pid " << pid << "); logs in " << logs;
    EXPECT_EQ(s->state, mao_msg_STATE_ENABLED) << c;
  }
  ServiceProcess player("mao-scenario-player", plus(common_args(domain), {"--scenario", "paper-fast", "--start-delay", "0.5"}),
                        logs / "scenario-player.log");
  bus.poll_until([&] { return !player.running(); }, 40.0);
  bus.poll_for(0.3);
  expect_paper_fast_run(bus, logs);
}

// SIGTERM: every service of `host` (pid) stops cleanly, its last status SHUTDOWN.
void expect_clean_stop(TestBus& bus, ServiceProcess& host, std::int64_t pid, const fs::path& logs) {
  EXPECT_EQ(host.stop(), 0) << "logs in " << logs;
  bus.poll_for(0.5);
  for (const char* c : kLoopServices) {
    const auto* s = status_of(bus, c, pid);
    ASSERT_NE(s, nullptr) << c;
    EXPECT_EQ(s->state, mao_msg_STATE_SHUTDOWN) << c << "'s last status; logs in " << logs;
  }
}

// The loop's four services on a site host with compose = true: mao-site
// writes one unit, mao-services@localhost-services, started here as systemd
// would (its environment file: MAO_BINARY, CYCLONEDDS_URI - the site's
// configuration for lo, unicast to 127.0.0.1 - and MAO_ARGS split on blanks).
TEST(CompositionHost, PaperFastLoopInOneProcessMatchesTheBatchSimulatorAndStopsCleanly) {
  use_loopback_dds();
  const int domain = 221;
  const auto logs = log_dir("composed-paper-fast");
  std::ofstream(logs / "site.toml")
      << "site = \"composed\"\ntelescope = \"nobeyama45m\"\ndomain = " << domain
      << "\nprofile = \"nobeyama45m-paper-fast\"\n"
         "[[host]]\nname = \"localhost\"\ninterface = \"lo\"\naddress = \"127.0.0.1\"\ncompose = true\n";
  for (const char* kind : kLoopServices) {
    std::ofstream(logs / "site.toml", std::ios::app)
        << "[[instance]]\nkind = \"" << kind << "\"\nhost = \"localhost\"\nargs = [\"--enable\", \"--heartbeat\", \"0.2\", "
        << "\"--sample-interval\", \"0.01\"" << (std::string(kind) == "actuator" ? ", \"--drive-rate\", \"1000\", \"--state-rate\", \"1000\"" : "")
        << "]\n";
  }
  const auto gen = run_tool_logged("mao-site", "generate " + (logs / "site.toml").string() + " --out " + (logs / "site").string() +
                                                   " --etc " + (logs / "site" / "{host}").string(),
                                   logs / "mao-site.log", 30);
  ASSERT_EQ(gen.exit_code, 0) << gen.output;
  EXPECT_EQ(slurp(logs / "site" / "localhost" / "units.txt"), "mao-services@localhost-services.service\n");
  const auto unit = read_instance_env(logs / "site" / "localhost" / "instances" / "localhost-services.env");
  ASSERT_EQ(unit.binary, "mao-services");
  TestBus bus(domain);
  ServiceProcess host(unit.binary, unit.args, logs / "services.log", 120, {"env", "CYCLONEDDS_URI=" + unit.uri});
  expect_composed_loop_runs_paper_fast(bus, host, domain, logs);
  const std::int64_t pid = host.service_pid();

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

  expect_clean_stop(bus, host, pid, logs);
}

TEST(CompositionHost, ABadCompositionIsRefusedByName) {
  const auto dir = fresh_dir("mao-compose", "bad");
  struct Case {
    std::string args;
    std::vector<std::string> says;  // each in the output; exit code 2
    std::string never = {};         // not in the output
  };
  const std::vector<Case> cases{
      {"--run controller,controller", {"controller named twice"}},
      {"--run controler", {"unknown service 'controler'"}},
      {"--run controller --actuator \"--drive-rate 100\"", {"--actuator: actuator is not in --run"}},
      {"--run controller --for controler --dry-run", {"--for: unknown service 'controler'"}},
      {"--run controller --for homology", {"--for homology: homology is not in --run"}},
      // After --for, every argument up to the next --for is that service's:
      // the bad option reaches the controller only.
      {"--run homology,controller --for controller --epl-deadline=-1 --for homology",
       {"mao-controller: --epl-deadline: -1 is out of range"}, "mao-homology: --epl-deadline"},
      // A service's own bad option stops the host with that service's code and message.
      {"--run homology,controller --controller \"--epl-deadline=-1\"",
       {"mao-controller: --epl-deadline: -1 is out of range", "controller exited with code 2: stopping the others"}},
  };
  for (const auto& c : cases) {
    // --domain first: after a --for everything is that service's.
    const auto r = run_tool("mao-services", "--domain 222 " + c.args, dir);
    EXPECT_EQ(r.exit_code, 2) << c.args;
    for (const auto& says : c.says) {
      EXPECT_NE(r.output.find(says), std::string::npos) << c.args << ": " << r.output;
    }
    if (!c.never.empty()) {
      EXPECT_EQ(r.output.find(c.never), std::string::npos) << c.args << ": " << r.output;
    }
  }
}

}  // namespace
}  // namespace mao::testing
