// The correlator-fed sensor bridge after a host stall (domain 210, loopback
// DDS): mao-vdif emulate sends 200 spectra/s (5 ms integrations, 12800
// datagrams/s) to mao-sensor-bridge --source correlator; the bridge is
// stopped (SIGSTOP) for 1 s and continued. Its socket buffer then holds up to
// its size of datagrams 0.5-1 s old, every one of a period already stale
// (> max(2 T, 0.2 s) = 0.2 s old). Seen on a loaded host before the fix: the
// bridge worked through that backlog at full cost and judged every later
// period stale until the end of the run. What the bridge promises, judged
// here (not the host's speed):
//  - resume: an EPL with every feed valid, of a period that ended after
//    SIGCONT, ending within kResumeBound after SIGCONT (so published by
//    1.2 s: none is published more than 0.2 s after its end). Expected: the
//    backlog drained, one period withheld after the drop, one whole period,
//    its close; 1 s is 10 T, room for a loaded host, and a bridge stuck
//    behind never passes it;
//  - no stale EPL: every period ending after SIGSTOP was completed after
//    SIGCONT (the bridge was stopped), so none may end before SIGCONT - 0.2 s;
//  - the drop is counted (backlog=N in the status detail, at least one
//    spectrum's 64 datagrams) and said while it happens (a status with
//    input_late and "VDIF backlog dropped ...");
//  - it stays caught up: in the 2 s after the resume at least half of the
//    20 periods are published.
// Its premise is the emulator's real-time rate: ctest label `rate`, SERIAL.

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <cstring>
#include <regex>
#include <string>
#include <thread>

#include "dds_layer/clock.hpp"
#include "dds_layer/endpoints.hpp"
#include "free_port.hpp"
#include "loop_helpers.hpp"
#include "service_process.hpp"
#include "test_bus.hpp"

namespace mao::testing {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kT = 100 * kMs;             // nobeyama45m-paper-mm: T = 0.1 s, the EPL period
constexpr std::int64_t kStaleBound = 200 * kMs;    // max(2 T, 0.2 s)
constexpr std::int64_t kResumeBound = 1000 * kMs;  // see the top
constexpr int kFeeds = 5;

bool all_valid(const mao_msg_EplMeasurement& e) {
  if (e.radiator_count != kFeeds) return false;
  for (int i = 0; i < kFeeds; ++i) {
    if (!e.valid[i]) return false;
  }
  return true;
}

// The bridge takes each feed's calibration elevation from mao_elevation: the
// test plays the antenna (45 deg, every 0.1 s) while it polls.
class ElevationPlayer {
 public:
  explicit ElevationPlayer(TestBus& bus) : bus_(bus), writer_(bus.participant()) {}
  bool poll_until(const std::function<bool()>& done, double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (true) {
      const auto now = std::chrono::steady_clock::now();
      if (now >= next_) {
        mao_msg_Elevation e{};
        std::strncpy(e.telescope_id, "nobeyama45m", sizeof e.telescope_id - 1);
        e.sequence_number = ++sequence_;
        e.writer_incarnation = 0x2100;
        e.source_time_ns = dds_layer::now_ns();
        e.elevation_deg = 45.0;
        writer_.write(e);
        next_ = now + std::chrono::milliseconds(100);
      }
      if (bus_.poll_until(done, 0.01)) return true;
      if (now >= end) return false;
    }
  }

 private:
  TestBus& bus_;
  dds_layer::Writer<mao_msg_Elevation> writer_;
  std::uint64_t sequence_ = 0;
  std::chrono::steady_clock::time_point next_{};
};

std::uint64_t backlog_count(const std::string& detail) {
  std::smatch m;
  static const std::regex re(" backlog=([0-9]+)");
  return std::regex_search(detail, m, re) ? std::stoull(m[1].str()) : 0;
}

TEST(CorrelatorBacklog, AfterAStallTheBridgeDropsItsStaleBacklogAndResumesOnFreshSpectra) {
  use_loopback_dds();
  const int domain = 210;
  const auto logs = log_dir("correlator_backlog_test");
  TestBus bus(domain);
  ElevationPlayer antenna(bus);
  const int port = free_udp_port();
  ServiceProcess bridge("mao-sensor-bridge",
                        {"--domain", std::to_string(domain), "--profile", "nobeyama45m-paper-mm", "--enable",
                         "--heartbeat", "0.2", "--source", "correlator", "--vdif-listen",
                         "127.0.0.1:" + std::to_string(port), "--counters-log-interval", "1"},
                        logs / "sensor-bridge.log", 60);
  ASSERT_TRUE(antenna.poll_until([&] { return bus.latest_status("sensor-bridge") != nullptr; }, 20.0))
      << "no status from the bridge; log in " << logs;
  ServiceProcess emulator("mao-vdif",
                          {"emulate", "--to", "127.0.0.1:" + std::to_string(port), "--integration-ms", "5",
                           "--duration", "20"},
                          logs / "vdif.log", 40);
  // Steady: valid EPL flowing (the first period is each feed's calibration).
  std::size_t valid_before = 0;
  ASSERT_TRUE(antenna.poll_until(
      [&] {
        valid_before = 0;
        for (const auto& e : bus.epls) valid_before += all_valid(e) ? 1 : 0;
        return valid_before >= 10;
      },
      15.0))
      << "fewer than 10 valid EPL before the stall; logs in " << logs;
  const pid_t pid = bridge.service_pid();
  ASSERT_GT(pid, 0);
  // (A loaded host may already have made the bridge drop some: counted from here.)
  const auto* before = bus.latest_status("sensor-bridge");
  const std::uint64_t dropped_before = backlog_count(text(before->detail, sizeof before->detail));

  // The stall.
  const std::size_t seen_before_stop = bus.epls.size();
  const std::int64_t t_stop = dds_layer::now_ns();
  ASSERT_EQ(::kill(pid, SIGSTOP), 0);
  antenna.poll_until([] { return false; }, 1.0);
  const std::int64_t t_cont = dds_layer::now_ns();
  ASSERT_EQ(::kill(pid, SIGCONT), 0);
  antenna.poll_until([] { return false; }, 3.5);

  // Resume, and no stale EPL.
  std::int64_t resumed_at = 0;  // end of the first valid period after SIGCONT
  int stale = 0;
  std::int64_t worst_stale_ns = 0;
  for (std::size_t i = seen_before_stop; i < bus.epls.size(); ++i) {
    const auto& e = bus.epls[i];
    if (e.source_time_ns > t_stop && e.source_time_ns < t_cont - kStaleBound) {
      ++stale;
      worst_stale_ns = std::max(worst_stale_ns, t_cont - e.source_time_ns);
    }
    if (resumed_at == 0 && e.source_time_ns > t_cont && all_valid(e)) resumed_at = e.source_time_ns;
  }
  EXPECT_EQ(stale, 0) << "EPL of periods ending during the stall, up to " << static_cast<double>(worst_stale_ns) * 1e-9
                      << " s before SIGCONT (bound 0.2 s); logs in " << logs;
  ASSERT_GT(resumed_at, 0) << "no valid EPL after SIGCONT; logs in " << logs;
  EXPECT_LE(resumed_at - t_cont, kResumeBound) << "valid EPL resumed " << static_cast<double>(resumed_at - t_cont) * 1e-9
                                               << " s after SIGCONT; logs in " << logs;
  // Caught up for good: periods ending in [resume, resume + 2 s) published.
  int after = 0;
  for (const auto& e : bus.epls) {
    if (e.source_time_ns > resumed_at && e.source_time_ns <= resumed_at + 20 * kT) ++after;
  }
  EXPECT_GE(after, 10) << "of the 20 periods after the resume; logs in " << logs;

  // Counted and said.
  const auto* last = bus.latest_status("sensor-bridge");
  ASSERT_NE(last, nullptr);
  const std::string detail = text(last->detail, sizeof last->detail);
  const std::uint64_t dropped = backlog_count(detail) - dropped_before;
  EXPECT_GE(dropped, 64U) << detail;
  // At most what was sent while the bridge was stopped, and the bound's worth after it: 12800/s.
  EXPECT_LE(dropped, static_cast<std::uint64_t>(12800.0 * (static_cast<double>(t_cont - t_stop) * 1e-9 + 0.2))) << detail;
  bool said = false;
  for (const auto& s : bus.statuses) {
    if (text(s.service, sizeof s.service) != "sensor-bridge" || !s.input_late) continue;
    const std::string reason = text(s.reason, sizeof s.reason);
    if (reason.rfind("VDIF backlog dropped (", 0) == 0 && reason.find("stale bound 0.200 s") != std::string::npos &&
        text(s.detail, sizeof s.detail).find("vdif=dropping") != std::string::npos) {
      said = true;
    }
  }
  EXPECT_TRUE(said) << "no status said the backlog was being dropped; logs in " << logs;
  emulator.stop();
  EXPECT_EQ(bridge.stop(), 0) << "logs in " << logs;
}

}  // namespace
}  // namespace mao::testing
