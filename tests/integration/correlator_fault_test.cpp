// The correlator emulator applies the scenario's correlator-path faults
// (README, "Faults in scenario files"): the scenario player publishes them on
// mao_fault, mao-correlator-emulator follows them in the VDIF it sends, and
// the datagrams this test receives show each fault in its window.
//
// Each datagram is judged by the spectrum it carries - the sample time in its
// own VDIF header (a truncated datagram keeps its 32-byte header), put on the
// scenario's clock - not by when it arrived: an emulator that falls behind on
// a loaded host sends a spectrum from before a window inside it, and that is
// not a fault of the injection. A `rate` test (tests/CMakeLists.txt): the
// rate check before the faults needs the emulator's 200 spectra/s, which a
// build as slow as ThreadSanitizer does not keep. Services as processes,
// loopback DDS, domain 103.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include "../unit/read_file.hpp"
#include "correlator/vdif.hpp"
#include "dds_layer/clock.hpp"
#include "loop_helpers.hpp"
#include "service_process.hpp"
#include "test_bus.hpp"

namespace mao::testing {
namespace {

namespace fs = std::filesystem;

// mao-correlator-emulator follows mao_fault and applies the correlator-path
// faults to the VDIF datagrams it sends: none of a spectrum in a stream gap,
// every one of a spectrum in a truncation window cut to 100 bytes, every one
// of a spectrum in a duplicate window twice. Received here on a UDP socket of
// the test's own (1312-byte frames).
TEST(CorrelatorEmulatorFaults, AppliesTheScenariosCorrelatorFaultsToItsVdif) {
  use_loopback_dds();
  const int domain = 103;
  const auto logs = log_dir("faults-correlator");
  const fs::path scenario_file = logs / "correlator-faults.toml";
  std::ofstream(scenario_file) << R"(
name = "correlator-faults"
length_unit = "mm"
duration_s = 4.0
radiator_count = 5

[elevation]
constant_deg = 45.0

[[fault]]
kind = "stream-gap"
start_s = 1.0
end_s = 1.5

[[fault]]
kind = "datagram-truncate"
start_s = 2.0
end_s = 2.5
fraction = 1.0
bytes = 100

[[fault]]
kind = "datagram-duplicate"
start_s = 3.0
end_s = 3.3
fraction = 1.0
)";
  // The test's receiver.
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  const int buffer = 8 << 20;
  ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof buffer);
  timeval tv{0, 20000};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len), 0);
  const int port = ntohs(a.sin_port);
  struct Arrival {
    std::int64_t wall_ns;    // when it arrived
    std::int64_t sample_ns;  // the spectrum's time, from its VDIF header
    std::size_t size;
  };
  std::vector<Arrival> arrivals;
  std::atomic<bool> stop{false};
  std::thread receiver([&] {
    std::vector<char> data(2048);
    while (!stop) {
      const ssize_t n = ::recv(fd, data.data(), data.size(), 0);
      if (n <= 0) continue;
      const auto size = static_cast<std::size_t>(n);
      const auto frame = correlator::decode_frame(reinterpret_cast<const std::uint8_t*>(data.data()), size);
      arrivals.push_back({dds_layer::now_ns(), frame.header.sample_time_ns(), size});
    }
  });
  {
    TestBus bus(domain);
    const std::vector<std::string> args{"--domain", std::to_string(domain), "--profile", "nobeyama45m-paper-mm",
                                        "--enable", "--heartbeat", "0.2"};
    ServiceProcess actuator("mao-actuator", args, logs / "actuator.log");
    ServiceProcess emulator("mao-correlator-emulator",
                            {"--domain", std::to_string(domain), "--profile", "nobeyama45m-paper-mm", "--to",
                             "127.0.0.1:" + std::to_string(port), "--integration-ms", "5", "--snr", "30",
                             "--report-interval", "1", "--duration", "8"},
                            logs / "correlator-emulator.log");
    ASSERT_TRUE(bus.poll_until([&] { return bus.latest_status("actuator") != nullptr; }, 20.0));
    ServiceProcess player("mao-scenario-player", plus(args, {"--scenario", scenario_file.string(), "--start-delay", "0.5"}),
                          logs / "scenario-player.log");
    bus.poll_until([&] { return !player.running(); }, 20.0);
    bus.poll_for(0.2);
    stop = true;
    receiver.join();
    ::close(fd);
    const double offset_ns = scenario_offset_ns(bus.disturbances);
    ASSERT_NE(offset_ns, 0.0) << "no disturbance with a scenario time heard; logs in " << logs;
    // Datagrams of spectra whose scenario time is in [from, to), of this size
    // (0: any). The fault windows' edges are kept 10 ms (two integrations)
    // clear: the offset is the player's, read from its disturbance stamps.
    const auto count = [&](double from, double to, std::size_t size) {
      std::size_t n = 0;
      for (const auto& r : arrivals) {
        const double t = (static_cast<double>(r.sample_ns) - offset_ns) * 1e-9;
        if (t >= from && t < to && (size == 0 || r.size == size)) ++n;
      }
      return n;
    };
    // The rate before the faults, by arrival: 200 spectra/s x 64 datagrams.
    std::size_t arrived_before = 0;
    for (const auto& r : arrivals) {
      const double t = (static_cast<double>(r.wall_ns) - offset_ns) * 1e-9;
      if (t >= 0.5 && t < 0.95) ++arrived_before;
    }
    const double before = static_cast<double>(arrived_before) / 0.45;
    EXPECT_GT(before, 0.5 * 12800) << "datagrams per second before the faults; logs in " << logs;
    // Per spectrum (90 in [0.5, 0.95)): 64 datagrams, none twice; up to a
    // tenth lost if this receiver falls behind (the kernel caps its buffer).
    const double per_spectrum_before = static_cast<double>(count(0.5, 0.95, 0)) / 90.0;
    EXPECT_GT(per_spectrum_before, 0.9 * 64.0) << "datagrams per spectrum before the faults";
    EXPECT_LE(per_spectrum_before, 64.0) << "datagrams per spectrum before the faults";
    EXPECT_EQ(count(1.01, 1.49, 0), 0u) << "datagrams of spectra in the stream gap";
    EXPECT_GT(count(1.51, 1.99, 0), 0u) << "the stream resumes after the gap";
    const std::size_t in_truncation = count(2.01, 2.49, 0);
    EXPECT_GT(in_truncation, 1000u);
    EXPECT_EQ(count(2.01, 2.49, 100), in_truncation) << "every datagram of the window's spectra cut to 100 bytes";
    EXPECT_EQ(count(0.5, 1.99, 100) + count(2.51, 3.9, 100), 0u) << "truncated outside the window";
    // Duplication: 56 spectra in [3.01, 3.29), each datagram twice (128 per
    // spectrum less what this receiver lost).
    const double per_spectrum_duplicated = static_cast<double>(count(3.01, 3.29, 0)) / 56.0;
    EXPECT_GT(per_spectrum_duplicated / per_spectrum_before, 1.6) << "datagrams per spectrum while duplicated vs before";
    EXPECT_LE(per_spectrum_duplicated, 128.0) << "datagrams per spectrum while duplicated";
    const std::size_t lag = [&] {
      std::int64_t worst = 0;
      for (const auto& r : arrivals) worst = std::max(worst, r.wall_ns - r.sample_ns);
      return static_cast<std::size_t>(worst / 1'000'000);
    }();
    std::cout << "correlator faults: " << before << " datagrams/s before, " << per_spectrum_duplicated
              << " datagrams per spectrum while duplicated, " << in_truncation << " truncated, "
              << count(1.01, 1.49, 0) << " in the gap; the emulator's worst send lag " << lag << " ms\n";
  }
  EXPECT_NE(read_file((logs / "correlator-emulator.log").string()).find("fault "), std::string::npos);
}

}  // namespace
}  // namespace mao::testing
