// The correlator emulator applies the scenario's correlator-path faults
// (README, "Faults in scenario files"): the scenario player publishes them on
// mao_fault, mao-correlator-emulator follows them in the VDIF it sends, and
// the datagrams this test receives show each fault in its window.
//
// A `rate` test (tests/CMakeLists.txt): its premise is the emulator sending
// 200 spectra/s on the scenario's clock, so that each fault's window is
// where the arrivals say; a build too slow for that rate (ThreadSanitizer)
// does not run it. Services as processes, loopback DDS, domain 103.

#include <gtest/gtest.h>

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
#include "dds_layer/clock.hpp"
#include "loop_helpers.hpp"
#include "service_process.hpp"
#include "test_bus.hpp"

namespace mao::testing {
namespace {

namespace fs = std::filesystem;

// mao-correlator-emulator follows mao_fault and applies the correlator-path
// faults to the VDIF datagrams it sends: none in a stream gap, every one cut
// to 100 bytes in a truncation window, every one twice in a duplicate
// window. Received here on a UDP socket of the test's own (1312-byte frames).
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
    std::int64_t wall_ns;
    std::size_t size;
  };
  std::vector<Arrival> arrivals;
  std::atomic<bool> stop{false};
  std::thread receiver([&] {
    std::vector<char> data(2048);
    while (!stop) {
      const ssize_t n = ::recv(fd, data.data(), data.size(), 0);
      if (n > 0) arrivals.push_back({dds_layer::now_ns(), static_cast<std::size_t>(n)});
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
    const auto count = [&](double from, double to, std::size_t size) {
      std::size_t n = 0;
      for (const auto& r : arrivals) {
        const double t = (static_cast<double>(r.wall_ns) - offset_ns) * 1e-9;
        if (t >= from && t < to && (size == 0 || r.size == size)) ++n;
      }
      return n;
    };
    // 200 spectra/s x 64 datagrams of 1312 bytes.
    const double before = static_cast<double>(count(0.5, 0.95, 0)) / 0.45;
    EXPECT_GT(before, 0.5 * 12800) << "datagrams per second before the faults; logs in " << logs;
    EXPECT_EQ(count(1.05, 1.45, 0), 0u) << "datagrams in the stream gap";
    const std::size_t in_truncation = count(2.05, 2.45, 0);
    EXPECT_GT(in_truncation, 1000u);
    EXPECT_EQ(count(2.05, 2.45, 100), in_truncation) << "every datagram of the window cut to 100 bytes";
    EXPECT_EQ(count(0.5, 1.95, 100) + count(2.55, 3.9, 100), 0u) << "truncated outside the window";
    const double duplicated = static_cast<double>(count(3.05, 3.25, 0)) / 0.2;
    EXPECT_GT(duplicated / before, 1.6) << "datagrams per second while duplicated vs before";
    std::cout << "correlator faults: " << before << " datagrams/s before, " << duplicated << " while duplicated, "
              << in_truncation << " truncated, " << count(1.05, 1.45, 0) << " in the gap\n";
  }
  EXPECT_NE(read_file((logs / "correlator-emulator.log").string()).find("fault "), std::string::npos);
}

}  // namespace
}  // namespace mao::testing
