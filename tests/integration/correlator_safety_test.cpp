// The sensor bridge's correlator source through the real processes (domain
// 93, loopback DDS): mao-vdif emulate sends a real-time VDIF stream to
// mao-sensor-bridge --source correlator, with one extra spectrum stamped
// +1000 s after 2 s (the fault seen on main: from then on nothing was
// published, while the status said vdif=ok, input_late=no). Expected: the
// bridge reports the refusal in its status (input_late with the reason,
// detail vdif=refusing future=1) and keeps publishing EPL for the rest of
// the stream; its last period is published when the stream ends.

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <string>
#include <vector>
#include <memory>

#include "dds_layer/clock.hpp"
#include "loop_helpers.hpp"
#include "free_port.hpp"
#include "../unit/tool_run.hpp"
#include "service_process.hpp"
#include "test_bus.hpp"

namespace mao::testing {
namespace {


// mao-sensor-bridge's arguments on `domain`: the 2024 profile (T = 0.5 s, 10
// ms integrations, 10 spectra per feed per period), correlator source on
// loopback `port`, then `extra`.
std::vector<std::string> bridge_args(int domain, int port, std::vector<std::string> extra) {
  std::vector<std::string> args{"--domain", std::to_string(domain), "--profile", "nobeyama45m-2024", "--enable",
                                "--heartbeat", "0.2", "--source", "correlator", "--vdif-listen",
                                "127.0.0.1:" + std::to_string(port)};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

TEST(CorrelatorSafety, ASpectrumStampedAheadIsRefusedShownAndPublishingContinues) {
  use_loopback_dds();
  const int domain = 93;
  const auto logs = log_dir("correlator_safety_test");
  TestBus bus(domain);
  const int port = free_udp_port();
  // The 2024 profile: T = 0.5 s, 10 ms integrations, 10 spectra per feed per
  // period. --vdif-max-skew 10: a busy machine can leave the bridge more than
  // the default 1 s behind the stream (its periods would then be stale, not
  // what this test is about); +1000 s is far beyond either bound.
  ServiceProcess bridge("mao-sensor-bridge",
                        bridge_args(domain, port, {"--counters-log-interval", "1", "--vdif-max-skew", "10"}),
                        logs / "sensor-bridge.log", 60);
  ASSERT_TRUE(bus.poll_until([&] { return bus.latest_status("sensor-bridge") != nullptr; }, 20.0))
      << "no status from the bridge; log in " << logs;
  ServiceProcess emulator("mao-vdif",
                          {"emulate", "--to", "127.0.0.1:" + std::to_string(port), "--integration-ms", "10",
                           "--duration", "5", "--glitch-at", "2", "--glitch-ahead", "1000"},
                          logs / "vdif.log", 30);
  // The refusal is shown: a status with input_late, the reason and the detail.
  bool shown = false;
  bus.poll_until(
      [&] {
        for (const auto& s : bus.statuses) {
          if (text(s.service, sizeof s.service) != "sensor-bridge" || !s.input_late) continue;
          const std::string reason = text(s.reason, sizeof s.reason), detail = text(s.detail, sizeof s.detail);
          if (reason.find("VDIF time refused (1): ") == 0 && reason.find(" s ahead of the receiver's clock, bound --vdif-max-skew 10.000 s") != std::string::npos &&
              detail.find("vdif=refusing") != std::string::npos && detail.find("future=1") != std::string::npos) {
            shown = true;
          }
        }
        return shown;
      },
      15.0);
  EXPECT_TRUE(shown) << "latest: " << (bus.latest_status("sensor-bridge") ? text(bus.latest_status("sensor-bridge")->detail, 512) : "none");
  // The stream goes on for 3 s after the glitch: EPL keeps coming, and the
  // last period is published at the stream's end. 5 s of stream from an
  // integration boundary: the periods of 0.5 s it reaches the end of are 10
  // (the first is the calibration), ending at first, first + 0.5 s, ...; the
  // glitch came at most 2 s after the first ended, so those ending more than
  // 3 s after it (>= 3: first + 3.5, 4, 4.5 s) came > 1 s after the glitch.
  // On main: none after the glitch.
  bus.poll_until([&] { return !emulator.running(); }, 20.0);
  bus.poll_for(1.5);
  std::vector<std::int64_t> times;
  for (const auto& e : bus.epls) times.push_back(e.source_time_ns);
  ASSERT_FALSE(times.empty());
  std::sort(times.begin(), times.end());
  const std::int64_t first = times.front();
  const auto after_glitch = std::count_if(times.begin(), times.end(), [&](std::int64_t t) { return t > first + 3'000'000'000; });
  EXPECT_GE(times.size(), 9U) << "EPL samples published";
  EXPECT_GE(after_glitch, 3) << "EPL samples more than 1 s after the glitch";
  const auto* last = bus.latest_status("sensor-bridge");
  ASSERT_NE(last, nullptr);
  const std::string detail = text(last->detail, sizeof last->detail);
  EXPECT_NE(detail.find("future=1 "), std::string::npos) << detail;
  EXPECT_NE(detail.find("late=0 "), std::string::npos) << detail;
}

// Issue 24 item 14, through the real bridge and mao-vdif: a stream that
// stops for good part way through a period. Seen on main: the silence flag
// 1.28-2.21 s after the last datagram (the README says within two periods,
// 1.0 s here), its reason understating the silence, and the unfinished
// period counted nowhere (cut=0). Expected: the bridge says vdif=silent,
// input_late "no VDIF spectra since <UTC> on <endpoint>", in a status
// stamped within 2 periods of the stream's last spectrum (+ 0.25 s for a
// busy host's timers; the check runs every quarter period); the period the
// stream stopped in is counted cut=1; and it never says "accepted again"
// after the stream stopped.
TEST(CorrelatorSafety, AStreamThatStopsIsSilentWithinTwoPeriodsAndItsUnfinishedPeriodIsCut) {
  use_loopback_dds();
  const int domain = 93;
  const auto logs = log_dir("correlator_safety_test-stop");
  TestBus bus(domain);
  const int port = free_udp_port();
  ServiceProcess bridge("mao-sensor-bridge", bridge_args(domain, port, {"--counters-log-interval", "1"}),
                        logs / "sensor-bridge.log", 60);
  ASSERT_TRUE(bus.poll_until([&] { return bus.latest_status("sensor-bridge") != nullptr; }, 20.0))
      << "no status from the bridge; log in " << logs;
  // 2.25 s of stream: it stops a quarter of the way into a period (T = 0.5 s).
  ServiceProcess emulator("mao-vdif",
                          {"emulate", "--to", "127.0.0.1:" + std::to_string(port), "--integration-ms", "10",
                           "--duration", "2.25"},
                          logs / "vdif.log", 30);
  bus.poll_until([&] { return !emulator.running(); }, 20.0);
  const mao_msg_ComponentStatus* silent = nullptr;
  bus.poll_until(
      [&] {
        for (const auto& st : bus.statuses) {
          if (text(st.service, sizeof st.service) == "sensor-bridge" && st.input_late &&
              text(st.detail, sizeof st.detail).find("vdif=silent") != std::string::npos) {
            silent = &st;
            return true;
          }
        }
        return false;
      },
      10.0);
  ASSERT_NE(silent, nullptr) << "the bridge never said the stream was silent; log in " << logs;
  const std::string reason = text(silent->reason, sizeof silent->reason);
  EXPECT_EQ(reason.find("no VDIF spectra since 20"), 0U) << reason;
  EXPECT_NE(reason.find(" on 127.0.0.1:" + std::to_string(port)), std::string::npos) << reason;
  // The stream's last spectrum: the newest EPL period end is at most one
  // period before it (the stream reached 2 periods past it at most).
  std::int64_t newest_epl = 0;
  for (const auto& e : bus.epls) newest_epl = std::max(newest_epl, e.source_time_ns);
  ASSERT_GT(newest_epl, 0) << "no EPL was published before the stop";
  const std::int64_t last_spectrum_bound = newest_epl + 500'000'000;  // the unfinished period's end
  EXPECT_LE(silent->source_time_ns, last_spectrum_bound + 2 * 500'000'000 + 250'000'000)
      << "silent said " << static_cast<double>(silent->source_time_ns - newest_epl) * 1e-9
      << " s after the newest published period's end";
  // Then the period the stream stopped in is counted as cut, once it can no
  // longer be completed in time (its end more than the stale bound, the
  // default skew of max(2 periods, 0.2 s) = 1 s, ago). The emulator starts on
  // a 10 ms boundary of the clock: if its 225 spectra happen to end on a
  // period's end, there is no unfinished period, and cut stays 0.
  const std::string vdif_log = slurp(logs / "vdif.log");
  const auto from = vdif_log.find("emulating 225 spectra from ");
  ASSERT_NE(from, std::string::npos) << vdif_log;
  const std::int64_t start_ns = std::stoll(vdif_log.substr(from + 27));
  const bool unfinished = (start_ns + 225 * 10'000'000LL) % 500'000'000LL != 0;
  const std::string expected_cut = unfinished ? " cut=1 " : " cut=0 ";
  std::string detail;
  bus.poll_until(
      [&] {
        const auto* st = bus.latest_status("sensor-bridge");
        if (st != nullptr) detail = text(st->detail, sizeof st->detail);
        return detail.find(expected_cut) != std::string::npos;
      },
      5.0);
  EXPECT_NE(detail.find(expected_cut), std::string::npos) << detail << " (the stream ended "
                                                           << (unfinished ? "part way through" : "at the end of")
                                                           << " a period)";
  EXPECT_NE(detail.find("vdif=silent"), std::string::npos) << detail;
  EXPECT_EQ(bridge.stop(), 0);
  const std::string log = slurp(logs / "sensor-bridge.log");
  const auto stop_at = log.find("VDIF silent");
  ASSERT_NE(stop_at, std::string::npos) << log;
  EXPECT_EQ(log.find("accepted again", stop_at), std::string::npos) << "'accepted again' after the stream stopped";
}

// Issue 24 item 14: datagrams that all arrive and none of which can be used
// (on main "no VDIF spectra yet" and nothing more, while 640,000 datagrams
// of 1 ms integrations were counted foreign). Here the bridge takes thread
// 3 only and the stream is thread 0: the reason says what arrived and why
// none of it was used.
TEST(CorrelatorSafety, ADatagramStreamNoneOfWhichIsUsableIsSaidWithWhatArrived) {
  use_loopback_dds();
  const int domain = 93;
  const auto logs = log_dir("correlator_safety_test-foreign");
  TestBus bus(domain);
  const int port = free_udp_port();
  ServiceProcess bridge("mao-sensor-bridge", bridge_args(domain, port, {"--thread-id", "3"}),
                        logs / "sensor-bridge.log", 60);
  ASSERT_TRUE(bus.poll_until([&] { return bus.latest_status("sensor-bridge") != nullptr; }, 20.0))
      << "no status from the bridge; log in " << logs;
  ServiceProcess emulator("mao-vdif",
                          {"emulate", "--to", "127.0.0.1:" + std::to_string(port), "--integration-ms", "10",
                           "--duration", "4", "--thread-id", "0"},
                          logs / "vdif.log", 30);
  std::string reason;
  bus.poll_until(
      [&] {
        const auto* st = bus.latest_status("sensor-bridge");
        if (st == nullptr || !st->input_late) return false;
        reason = text(st->reason, sizeof st->reason);
        return reason.find(" datagrams received, none usable") != std::string::npos;
      },
      15.0);
  EXPECT_EQ(reason.find("no VDIF spectra yet on 127.0.0.1:" + std::to_string(port) + ": "), 0U) << reason;
  EXPECT_NE(reason.find(" of thread 0 (--thread-id 3)"), std::string::npos) << reason;
  emulator.stop();
  EXPECT_EQ(bridge.stop(), 0);
}

}  // namespace
}  // namespace mao::testing
