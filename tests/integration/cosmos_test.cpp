// CosmosClient and CosmosDrive against the mao-cosmos-emulator executable,
// run as a child process on 127.0.0.1 (a free port it picks and prints), each
// bounded by timeout(1) and its own --lifetime, and stopped by the test. What
// arrived at "COSMOS" is read back from the emulator's log.
//
// Expected values are worked out by hand in the comments. Offsets travel with
// 4 decimals, so confirmed values compare exactly with the 4-decimal number;
// times within the stated tolerance.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <boost/asio/io_context.hpp>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "config/loader.hpp"
#include "cosmos_net/cosmos_client.hpp"
#include "cosmos_emulator_process.hpp"
#include "service_process.hpp"
#include "services/mao_actuator/cosmos_backend.hpp"
#include "services/mao_actuator/cosmos_offsets_file.hpp"

namespace mao::testing {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using cosmos_net::CosmosClient;
using cosmos_net::LinkState;
using Clock = std::chrono::steady_clock;

fs::path log_path(const std::string& name) {
  const fs::path dir = fs::path(MAO_BINARY_DIR) / "test-logs" / "cosmos";
  fs::create_directories(dir);
  return dir / (name + ".log");
}

// The emulator as a child process: at most 60 s.
struct Emulator : CosmosEmulatorProcess {
  explicit Emulator(const std::string& name, std::vector<std::string> args = {})
      : CosmosEmulatorProcess(log_path(name), std::move(args), 0, 60) {}
};

template <class Pred>
bool run_until(boost::asio::io_context& io, Pred pred, std::chrono::milliseconds timeout) {
  const auto end = Clock::now() + timeout;
  while (!pred()) {
    if (Clock::now() > end) return false;
    io.restart();
    io.run_for(5ms);
  }
  return true;
}

void run_for(boost::asio::io_context& io, std::chrono::milliseconds d) {
  run_until(io, [] { return false; }, d);
}

cosmos_net::ClientOptions client_options(std::uint16_t port) {
  cosmos_net::ClientOptions o;
  o.port = port;
  o.connect_timeout = 1000ms;
  o.exchange_timeout = 1000ms;
  o.backoff_initial = 100ms;
  o.backoff_max = 400ms;
  return o;
}

template <class Result>
struct Awaited {
  std::optional<Result> result;
  auto callback() {
    return [this](const Result& r) { result = r; };
  }
};

cosmos_net::OffsetsResult send(boost::asio::io_context& io, CosmosClient& c, std::optional<double> x,
                               std::optional<double> z) {
  Awaited<cosmos_net::OffsetsResult> a;
  c.send_offsets(x, z, a.callback());
  if (!run_until(io, [&] { return a.result.has_value(); }, 5000ms)) throw std::runtime_error("no offsets callback");
  return *a.result;
}

cosmos_net::WeatherResult weather(boost::asio::io_context& io, CosmosClient& c) {
  Awaited<cosmos_net::WeatherResult> a;
  c.poll_weather(a.callback());
  if (!run_until(io, [&] { return a.result.has_value(); }, 5000ms)) throw std::runtime_error("no weather callback");
  return *a.result;
}

bool connected(boost::asio::io_context& io, CosmosClient& c, std::chrono::milliseconds within = 5000ms) {
  return run_until(io, [&] { return c.status().state == LinkState::kConnected; }, within);
}

std::int64_t now_utc_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// ---- the client ----

TEST(CosmosClient, ExchangesSucceed) {
  const auto started = Clock::now();
  Emulator emu("exchanges", {"--el-start", "30", "--el-rate", "0.5", "--wind", "2.5", "--temperature", "4"});
  boost::asio::io_context io;
  CosmosClient sut(io, client_options(emu.port));
  EXPECT_EQ(sut.status().state, LinkState::kDisconnected);
  sut.start();
  ASSERT_TRUE(connected(io, sut));

  const auto r = send(io, sut, 0.3, -0.25);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(*r.x_mm, 0.3);
  EXPECT_EQ(*r.z_mm, -0.25);

  const auto w = weather(io, sut);
  ASSERT_TRUE(w.weather) << w.error;
  EXPECT_EQ(w.weather->wind_m_per_s, 2.5);
  EXPECT_EQ(w.weather->temperature_c, 4.0);
  // el = 30 + 0.5 t, t between 0 and the time since before the emulator started.
  const double t_max = std::chrono::duration<double>(Clock::now() - started).count();
  EXPECT_GE(w.weather->elevation_deg, 30.0);
  EXPECT_LE(w.weather->elevation_deg, 30.0 + 0.5 * t_max + 1e-3);
  // COSMOS time is JST on the wire; converted, it is this machine's UTC within 2 s
  // (a wrong 9 h offset would be 32400 s off).
  EXPECT_NEAR(static_cast<double>(w.weather->time_utc_ns - now_utc_ns()) * 1e-9, 0.0, 2.0);

  const auto s = sut.status();
  EXPECT_EQ(s.state, LinkState::kConnected);
  EXPECT_EQ(s.counters.exchanges, 3u);
  EXPECT_EQ(s.counters.timeouts, 0u);
  EXPECT_EQ(s.counters.parse_errors, 0u);
  EXPECT_EQ(s.counters.connects, 1u);
  EXPECT_EQ(s.counters.reconnects, 0u);
  EXPECT_EQ(s.last_error, "");
  EXPECT_EQ(emu.received(), (std::vector<std::string>{"pushsub x 0.3000", "pushsub z -0.2500", "pullwte"}));
}

TEST(CosmosClient, RefusesWhenBusyOrBeyondHardLimitsSendingNothing) {
  Emulator emu("refuses");
  boost::asio::io_context io;
  CosmosClient sut(io, client_options(emu.port));
  sut.start();
  ASSERT_TRUE(connected(io, sut));
  Awaited<cosmos_net::OffsetsResult> first, second;
  sut.send_offsets(0.1, std::nullopt, first.callback());
  EXPECT_FALSE(sut.idle());
  sut.send_offsets(0.2, std::nullopt, second.callback());  // one exchange in flight: refused
  ASSERT_TRUE(run_until(io, [&] { return first.result && second.result; }, 5000ms));
  EXPECT_TRUE(first.result->ok) << first.result->error;
  EXPECT_FALSE(second.result->ok);
  EXPECT_NE(second.result->error.find("busy"), std::string::npos) << second.result->error;

  const auto beyond = send(io, sut, 48.0001, std::nullopt);  // |X| <= 48 mm
  EXPECT_FALSE(beyond.ok);
  EXPECT_NE(beyond.error.find("|X| <= 48 mm"), std::string::npos) << beyond.error;
  const auto nan = send(io, sut, std::nullopt, std::nan(""));
  EXPECT_FALSE(nan.ok);
  EXPECT_NE(nan.error.find("not finite"), std::string::npos) << nan.error;
  EXPECT_EQ(sut.status().counters.refused, 3u);
  run_for(io, 100ms);
  EXPECT_EQ(emu.received(), (std::vector<std::string>{"pushsub x 0.1000"}));
}

TEST(CosmosClient, DropReconnectsWithBackoffAndReportsLinkState) {
  // Every 3rd request is answered by closing the connection.
  Emulator emu("drop", {"--drop-every", "3"});
  boost::asio::io_context io;
  CosmosClient sut(io, client_options(emu.port));
  sut.start();
  ASSERT_TRUE(connected(io, sut));
  ASSERT_TRUE(weather(io, sut).weather);  // request 1
  ASSERT_TRUE(weather(io, sut).weather);  // request 2
  const auto dropped = weather(io, sut);  // request 3: dropped
  const auto dropped_at = Clock::now();
  EXPECT_FALSE(dropped.weather);
  EXPECT_EQ(dropped.error, "COSMOS closed the connection");
  auto s = sut.status();
  EXPECT_EQ(s.state, LinkState::kBackingOff);
  EXPECT_EQ(s.next_backoff, 100ms);  // backoff_initial
  EXPECT_EQ(s.last_error, "COSMOS closed the connection");
  EXPECT_EQ(s.counters.connection_losses, 1u);
  // While backing off, requests are refused with the link state in the reason.
  const auto refused = weather(io, sut);
  EXPECT_NE(refused.error.find("not connected to COSMOS 127.0.0.1:" + std::to_string(emu.port) + " (backing-off"),
            std::string::npos)
      << refused.error;
  ASSERT_TRUE(connected(io, sut));
  // Reconnected no sooner than the backoff (5 ms of timer slack).
  EXPECT_GE(Clock::now() - dropped_at, 95ms);
  s = sut.status();
  EXPECT_EQ(s.counters.reconnects, 1u);
  EXPECT_EQ(s.counters.connects, 2u);
  EXPECT_EQ(s.next_backoff, 0ms);
  ASSERT_TRUE(weather(io, sut).weather);  // request 4
  ASSERT_TRUE(weather(io, sut).weather);  // request 5
  EXPECT_FALSE(weather(io, sut).weather);  // request 6: dropped again, backoff reset to the initial 100 ms
  EXPECT_EQ(sut.status().next_backoff, 100ms);
  ASSERT_TRUE(connected(io, sut));
  EXPECT_EQ(sut.status().counters.reconnects, 2u);
  EXPECT_TRUE(emu.log_contains("fault drop conn 1 at request 3"));
  EXPECT_TRUE(emu.log_contains("fault drop conn 2 at request 6"));
}

TEST(CosmosClient, BackoffDoublesUpToTheBound) {
  // A port nobody listens on: bind one, note it, close it.
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  socklen_t len = sizeof addr;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  ::close(fd);
  boost::asio::io_context io;
  CosmosClient sut(io, client_options(ntohs(addr.sin_port)));
  sut.start();
  // Attempts at 0, 100, 300, 700, 1100 ms: the waits are 100, 200, 400, 400 (bound) ms.
  std::vector<std::chrono::milliseconds> waits;
  std::uint64_t seen = 0;
  run_until(io,
            [&] {
              const auto s = sut.status();
              if (s.counters.connect_failures > seen) {
                seen = s.counters.connect_failures;
                waits.push_back(s.next_backoff);
              }
              return waits.size() >= 5;
            },
            4000ms);
  ASSERT_GE(waits.size(), 5u);
  EXPECT_EQ(waits[0], 100ms);
  EXPECT_EQ(waits[1], 200ms);
  EXPECT_EQ(waits[2], 400ms);
  EXPECT_EQ(waits[3], 400ms);
  EXPECT_EQ(waits[4], 400ms);
  EXPECT_NE(sut.status().last_error.find("Connection refused"), std::string::npos) << sut.status().last_error;
  EXPECT_EQ(sut.status().counters.connects, 0u);
}

TEST(CosmosClient, LateReplyTimesOutAndIsNeverTakenForTheNext) {
  Emulator emu("late");
  boost::asio::io_context io;
  auto options = client_options(emu.port);
  options.exchange_timeout = 300ms;
  CosmosClient sut(io, options);
  sut.start();
  ASSERT_TRUE(connected(io, sut));
  ASSERT_EQ(emu.control("emu delay 800"), "emu ok delay 800");
  const auto t0 = Clock::now();
  const auto late = send(io, sut, 0.1, std::nullopt);
  EXPECT_FALSE(late.ok);
  EXPECT_EQ(late.error, "no reply to 'pushsub x 0.1000' within 300 ms");
  EXPECT_FALSE(late.x_mm);
  EXPECT_EQ(sut.status().counters.timeouts, 1u);
  EXPECT_EQ(sut.status().counters.connection_losses, 1u);
  ASSERT_EQ(emu.control("emu delay 0"), "emu ok delay 0");
  ASSERT_TRUE(connected(io, sut));
  // The late "set x 0.1000" is still 800 ms away on the old connection; this
  // exchange must get its own reply, 0.2.
  ASSERT_LT(Clock::now() - t0, 700ms);
  const auto next = send(io, sut, 0.2, std::nullopt);
  ASSERT_TRUE(next.ok) << next.error;
  EXPECT_EQ(*next.x_mm, 0.2);
  // After the late reply was written to the closed connection: still clean.
  run_for(io, 700ms);
  const auto after = send(io, sut, 0.3, std::nullopt);
  ASSERT_TRUE(after.ok) << after.error;
  EXPECT_EQ(*after.x_mm, 0.3);
  EXPECT_EQ(sut.status().counters.reconnects, 1u);
  EXPECT_EQ(sut.status().state, LinkState::kConnected);
}

TEST(CosmosClient, GarbageIsAnErrorQuotingTheReplyNoValueGuessed) {
  // Every 2nd request gets "#~%@ set x ?\x01? gar\x7fbled".
  Emulator emu("garbage", {"--garbage-every", "2"});
  boost::asio::io_context io;
  CosmosClient sut(io, client_options(emu.port));
  sut.start();
  ASSERT_TRUE(connected(io, sut));
  const auto r = send(io, sut, 0.3, 0.2);  // x: request 1, fine; z: request 2, garbage
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(*r.x_mm, 0.3);
  EXPECT_FALSE(r.z_mm);
  EXPECT_EQ(r.error,
            "reply to 'pushsub z 0.2000': COSMOS reply \"#~%@ set x ?\\x01? gar\\x7fbled\": expected \"set z <value>\" "
            "but the reply is for axis x");
  ASSERT_TRUE(weather(io, sut).weather);  // request 3
  const auto w = weather(io, sut);        // request 4: garbage
  EXPECT_FALSE(w.weather);
  EXPECT_NE(w.error.find("\"#~%@ set x ?\\x01? gar\\x7fbled\": no \"wind: <value>\""), std::string::npos) << w.error;
  const auto s = sut.status();
  EXPECT_EQ(s.counters.parse_errors, 2u);
  EXPECT_EQ(s.counters.exchanges, 4u);
  EXPECT_EQ(s.counters.reconnects, 0u);  // a whole line was read: the link stays
  EXPECT_EQ(s.state, LinkState::kConnected);
  EXPECT_EQ(s.last_error, w.error);
}

TEST(CosmosEmulator, UnknownCommandsAnsweredWithAnErrorLine) {
  Emulator emu("unknown");
  EXPECT_EQ(emu.control("hello world"), "error: unknown command 'hello'");
  EXPECT_EQ(emu.control("pushsub y 1"), "error: usage: pushsub x|z <mm>");
  EXPECT_EQ(emu.control("pushsub x 1,5"), "error: pushsub x: bad value '1,5'");
  EXPECT_EQ(emu.control("pushsub z 24.5"), "error: pushsub z 24.5: beyond the hard limit 24 mm");
  EXPECT_TRUE(emu.log_contains("limit-violation pushsub z 24.5000"));
}

// ---- the drive ----

// A fresh directory for a drive's state file.
fs::path state_dir(const std::string& name) {
  const fs::path dir = fs::path(MAO_BINARY_DIR) / "test-logs" / "cosmos" / ("state-" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

struct DriveFixture {
  // assume_zero: the emulator starts at 0, 0 (default); else the offsets
  // come from the state file in state_dir(name) as the test left it.
  explicit DriveFixture(std::uint16_t port, bool dry_run = false, double weather_s = 0.0, bool assume_zero = true,
                        const std::string& name = "drive")
      : profile(config::load_profile("nobeyama45m-2024")), state_file(fs::path(MAO_BINARY_DIR) / "test-logs" /
                                                                      "cosmos" / ("state-" + name) / "offsets") {
    if (assume_zero) state_dir(name);
    services::CosmosDriveOptions o;
    o.client = client_options(port);
    o.dry_run = dry_run;
    o.weather_interval_s = weather_s;
    o.state_file = state_file.string();
    o.assume_zero = assume_zero;
    sut = std::make_unique<services::CosmosDrive>(io, profile, config::metres_per_unit(profile.length_unit), o);
  }
  // The profile orders the axes Z, X.
  void target(double z_mm, double x_mm) {
    Eigen::VectorXd t(2);
    t << z_mm, x_mm;
    sut->set_target(t);
  }
  bool until(const std::function<bool()>& pred, std::chrono::milliseconds timeout = 5000ms) {
    return run_until(io, [&] {
      sut->advance(0.0);
      return pred();
    }, timeout);
  }
  boost::asio::io_context io;
  control::TelescopeProfile profile;
  fs::path state_file;
  std::unique_ptr<services::CosmosDrive> sut;
};

TEST(CosmosDrive, LimitsEnforcedBeforeSending) {
  Emulator emu("drive-limits");
  DriveFixture f(emu.port);
  ASSERT_TRUE(f.until([&] { return f.sut->status().link.state == LinkState::kConnected; }));
  // Target Z = 10, X = -50 mm: X is clamped to -48 (travel), then each
  // command moves at most one step: X by -0.375, Z by +0.300.
  for (std::uint64_t k = 1; k <= 4; ++k) {
    f.target(10.0, -50.0);
    ASSERT_TRUE(f.until([&] { return f.sut->status().commands_confirmed == k; })) << f.sut->detail();
  }
  EXPECT_DOUBLE_EQ(f.sut->target()(0), 1.2);   // Z = 4 x 0.3 mm (profile unit mm)
  EXPECT_DOUBLE_EQ(f.sut->target()(1), -1.5);  // X = 4 x -0.375 mm
  // X -1.5 -> -1.52: a 0.02 mm step < 0.05 is not made; Z unchanged: nothing to send.
  f.target(1.2, -1.52);
  f.target(std::nan(""), 0.0);  // refused
  run_for(f.io, 200ms);
  auto s = f.sut->status();
  EXPECT_EQ(s.commands_sent, 4u);
  EXPECT_EQ(s.x_limits.travel_clamped, 4u);
  EXPECT_EQ(s.x_limits.step_clamped, 4u);
  EXPECT_EQ(s.z_limits.step_clamped, 4u);
  EXPECT_EQ(s.x_limits.below_step_min, 1u);
  EXPECT_EQ(s.targets_refused, 1u);
  EXPECT_NE(s.last_error.find("target refused"), std::string::npos);
  EXPECT_EQ(emu.received_pushsub(),
            (std::vector<std::string>{"pushsub x -0.3750", "pushsub z 0.3000", "pushsub x -0.7500", "pushsub z 0.6000",
                                      "pushsub x -1.1250", "pushsub z 0.9000", "pushsub x -1.5000",
                                      "pushsub z 1.2000"}));
  EXPECT_FALSE(emu.log_contains("limit-violation"));
}

TEST(CosmosDrive, TravelLimitHoldsAtTheEdge) {
  Emulator emu("drive-travel");
  DriveFixture f(emu.port, false, 0.2);
  ASSERT_TRUE(f.until([&] { return f.sut->status().link.state == LinkState::kConnected; }));
  // Z towards 30 mm: 24 / 0.3 = 80 commands of +0.3 reach the 24 mm limit exactly.
  for (int k = 0; k < 90 && f.sut->status().confirmed_z_mm < 24.0; ++k) {
    const auto before = f.sut->status().commands_confirmed;
    f.target(30.0, 0.0);
    ASSERT_TRUE(f.until([&] { return f.sut->status().commands_confirmed > before; })) << f.sut->detail();
  }
  auto s = f.sut->status();
  EXPECT_EQ(s.confirmed_z_mm, 24.0);
  EXPECT_EQ(s.commands_confirmed, 80u);
  f.target(30.0, 0.0);  // at the edge: nothing more is sent
  ASSERT_TRUE(f.until([&] { return f.sut->weather().has_value(); }));  // pullwte polled meanwhile (0.2 s)
  s = f.sut->status();
  EXPECT_EQ(s.commands_sent, 80u);
  EXPECT_EQ(s.z_limits.travel_clamped, 81u);
  // Steps 1..79 are clamped (24 - 0.3 k > 0.3); the 80th, 23.7 -> 24, is exactly 0.3.
  EXPECT_EQ(s.z_limits.step_clamped, 79u);
  EXPECT_NEAR(f.sut->weather()->weather.elevation_deg, 45.0, 1e-9);  // the emulator's default, rate 0
  const auto sent = emu.received_pushsub();
  ASSERT_EQ(sent.size(), 80u);
  EXPECT_EQ(sent.back(), "pushsub z 24.0000");
  EXPECT_FALSE(emu.log_contains("limit-violation"));
}

TEST(CosmosDrive, DryRunSendsNothing) {
  Emulator emu("drive-dry-run");
  DriveFixture f(emu.port, true);
  EXPECT_STREQ(f.sut->kind(), "COSMOS pushsub (dry run: nothing sent)");
  ASSERT_TRUE(f.until([&] { return f.sut->status().link.state == LinkState::kConnected; }));
  // Three targets, each one step away: Z 0.3, 0.6, 0.9 would be sent.
  for (int k = 0; k < 3; ++k) f.target(5.0, 0.0);
  run_for(f.io, 300ms);
  auto s = f.sut->status();
  EXPECT_EQ(s.dry_run_commands, 3u);
  EXPECT_EQ(s.commands_sent, 0u);
  EXPECT_EQ(f.sut->target()(0), 0.0);  // nothing confirmed
  EXPECT_TRUE(emu.received().empty());
  // Dry run off: the step counts from what COSMOS confirmed (0), not from 0.9.
  f.sut->set_dry_run(false);
  f.target(5.0, 0.0);
  ASSERT_TRUE(f.until([&] { return f.sut->status().commands_confirmed == 1; }));
  EXPECT_DOUBLE_EQ(f.sut->target()(0), 0.3);
  EXPECT_EQ(emu.received_pushsub(), (std::vector<std::string>{"pushsub z 0.3000"}));
}

TEST(CosmosDrive, DropIsReportedAndTheNextTargetGoesOut) {
  Emulator emu("drive-drop", {"--drop-after", "1"});
  DriveFixture f(emu.port);
  ASSERT_TRUE(f.until([&] { return f.sut->status().link.state == LinkState::kConnected; }));
  f.target(0.3, 0.0);  // request 1: confirmed
  ASSERT_TRUE(f.until([&] { return f.sut->status().commands_confirmed == 1; }));
  f.target(0.6, 0.0);  // request 2: dropped
  ASSERT_TRUE(f.until([&] { return f.sut->status().commands_failed == 1; }));
  auto s = f.sut->status();
  EXPECT_EQ(s.link.state, LinkState::kBackingOff);
  EXPECT_EQ(s.last_error, "command failed: COSMOS closed the connection");
  EXPECT_DOUBLE_EQ(f.sut->target()(0), 0.3);  // what COSMOS confirmed
  EXPECT_NE(f.sut->detail().find("cosmos=backing-off"), std::string::npos) << f.sut->detail();
  // Connected again, nothing asked yet: still trouble (an accepted
  // connection is not an answer; the campaign's cosmos-disconnect).
  ASSERT_TRUE(f.until([&] { return f.sut->status().link.state == LinkState::kConnected; }));
  EXPECT_EQ(f.sut->trouble(), "COSMOS reconnected, no reply yet (last error: COSMOS closed the connection)");
  f.target(0.6, 0.0);  // waits for the link, then goes out
  ASSERT_TRUE(f.until([&] { return f.sut->status().commands_confirmed == 2; }));
  EXPECT_DOUBLE_EQ(f.sut->target()(0), 0.6);
  EXPECT_EQ(f.sut->status().link.counters.reconnects, 1u);
  EXPECT_EQ(f.sut->trouble(), "") << "well again once COSMOS answered";
  EXPECT_EQ(emu.received_pushsub(),
            (std::vector<std::string>{"pushsub z 0.3000", "pushsub z 0.6000", "pushsub z 0.6000"}));
}

// A reply slower than late_reply_s (0.2 s by default) is trouble while it is
// awaited, before the exchange times out (1 s here): the actuator's status
// says COSMOS is late instead of "ok" (the campaign's cosmos-late). Replies
// come 600 ms late: "late" from 200 ms, confirmed at 600 ms, well again.
TEST(CosmosDrive, AReplyAwaitedLongerThanTheLateBoundIsTroubleUntilItComes) {
  Emulator emu("drive-late", {"--delay-ms", "600"});
  DriveFixture f(emu.port);
  ASSERT_TRUE(f.until([&] { return f.sut->status().link.state == LinkState::kConnected; }));
  EXPECT_EQ(f.sut->trouble(), "");
  const auto sent = std::chrono::steady_clock::now();
  f.target(0.3, 0.0);
  ASSERT_TRUE(f.until([&] { return !f.sut->trouble().empty(); }, 2000ms));
  const double late_after = std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count();
  EXPECT_EQ(f.sut->trouble().rfind("COSMOS reply late: pushsub unanswered for ", 0), 0u) << f.sut->trouble();
  EXPECT_GE(late_after, 0.2);
  EXPECT_LT(late_after, 0.55) << "shown before the reply came";
  ASSERT_TRUE(f.until([&] { return f.sut->status().commands_confirmed == 1; }, 2000ms));
  EXPECT_EQ(f.sut->trouble(), "");
  EXPECT_EQ(f.sut->status().link.counters.timeouts, 0u);
}

TEST(CosmosDrive, PositionIsTheFirstOrderModelOfTheConfirmedOffsets) {
  Emulator emu("drive-model");
  DriveFixture f(emu.port);
  ASSERT_TRUE(f.until([&] { return f.sut->status().link.state == LinkState::kConnected; }));
  f.target(0.3, -0.2);
  ASSERT_TRUE(f.until([&] { return f.sut->status().commands_confirmed == 1; }));
  // Nothing integrated yet (advance(0) only): the model is still at 0, the target is what COSMOS confirmed.
  EXPECT_EQ(f.sut->position()(0), 0.0);
  EXPECT_DOUBLE_EQ(f.sut->target()(0), 0.3);
  EXPECT_DOUBLE_EQ(f.sut->target()(1), -0.2);
  // T = 0.2 s (profile): after 0.2 s p = target (1 - e^-1), after 0.2 s more target (1 - e^-2).
  f.sut->advance(0.2);
  EXPECT_NEAR(f.sut->position()(0), 0.3 * (1.0 - std::exp(-1.0)), 1e-12);
  EXPECT_NEAR(f.sut->position()(1), -0.2 * (1.0 - std::exp(-1.0)), 1e-12);
  f.sut->advance(0.2);
  EXPECT_NEAR(f.sut->position()(0), 0.3 * (1.0 - std::exp(-2.0)), 1e-12);
  // Holding keeps the offsets last sent.
  EXPECT_DOUBLE_EQ(f.sut->hold_point()(0), 0.3);
  EXPECT_DOUBLE_EQ(f.sut->hold_point()(1), -0.2);
  EXPECT_EQ(f.sut->trouble(), "");
}

// A restart: COSMOS holds x 12.75, z -10.2 from a previous run, whose
// confirmations are in the state file. The first target (the restarted
// controller's, near zero) moves from there by one step per axis.
TEST(CosmosDrive, RestoresTheStateFileAndMovesFromThereWithinTheStepLimits) {
  Emulator emu("drive-restore", {"--x-start", "12.75", "--z-start", "-10.2"});
  const fs::path dir = state_dir("restore");
  ASSERT_EQ(services::write_cosmos_offsets((dir / "offsets").string(), "nobeyama45m", {12.75, -10.2}), "");
  DriveFixture f(emu.port, false, 0.0, false, "restore");
  EXPECT_TRUE(f.sut->offsets_known());
  EXPECT_DOUBLE_EQ(f.sut->target()(1), 12.75);   // X, mm
  EXPECT_DOUBLE_EQ(f.sut->target()(0), -10.2);   // Z
  EXPECT_DOUBLE_EQ(f.sut->position()(1), 12.75);  // the model starts there too
  ASSERT_TRUE(f.until([&] { return f.sut->status().link.state == LinkState::kConnected; }));
  EXPECT_EQ(f.sut->trouble(), "");
  f.target(-0.3, 0.375);
  ASSERT_TRUE(f.until([&] { return f.sut->status().commands_confirmed == 1; })) << f.sut->detail();
  // 12.75 - 0.375 and -10.2 + 0.3.
  EXPECT_EQ(emu.received_pushsub(), (std::vector<std::string>{"pushsub x 12.3750", "pushsub z -9.9000"}));
  EXPECT_FALSE(emu.log_contains("limit-violation"));
  // The confirmation is in the file.
  const auto r = services::read_cosmos_offsets(f.state_file.string(), "nobeyama45m");
  ASSERT_TRUE(r.offsets.has_value()) << r.problem;
  EXPECT_DOUBLE_EQ(r.offsets->x_mm, 12.375);
  EXPECT_DOUBLE_EQ(r.offsets->z_mm, -9.9);
}

// No state file: the offsets are unknown, nothing is sent (not even in
// steps from an assumed zero) until confirm_offsets.
TEST(CosmosDrive, UnknownOffsetsSendNothingUntilConfirmed) {
  Emulator emu("drive-unknown", {"--x-start", "12.75", "--z-start", "-10.2"});
  state_dir("unknown");
  DriveFixture f(emu.port, false, 0.0, false, "unknown");
  EXPECT_FALSE(f.sut->offsets_known());
  EXPECT_TRUE(std::isnan(f.sut->target()(0)) && std::isnan(f.sut->position()(1)));
  ASSERT_TRUE(f.until([&] { return f.sut->status().link.state == LinkState::kConnected; }));
  EXPECT_EQ(f.sut->trouble(), "COSMOS offsets unknown: confirm with `maoctl confirm-offsets actuator --offsets Z=<m>,X=<m>`");
  EXPECT_NE(f.sut->detail().find("offsets=UNKNOWN"), std::string::npos) << f.sut->detail();
  EXPECT_NE(f.sut->detail().find("no state file " + f.state_file.string()), std::string::npos) << f.sut->detail();
  for (int k = 0; k < 3; ++k) f.target(-0.3, 0.375);
  run_for(f.io, 300ms);
  EXPECT_EQ(f.sut->status().held_unknown, 3u);
  EXPECT_EQ(f.sut->status().commands_sent, 0u);
  // Refused: beyond COSMOS's travel (X 48 mm); nothing changes.
  EXPECT_NE(f.sut->confirm_offsets((Eigen::VectorXd(2) << -10.2, 50.0).finished()).find("beyond"), std::string::npos);
  EXPECT_FALSE(f.sut->offsets_known());
  // Confirmed: written to the file, and the next target moves from there.
  EXPECT_EQ(f.sut->confirm_offsets((Eigen::VectorXd(2) << -10.2, 12.75).finished()), "");
  EXPECT_TRUE(f.sut->offsets_known());
  EXPECT_EQ(f.sut->trouble(), "");
  EXPECT_DOUBLE_EQ(f.sut->hold_point()(1), 12.75);
  const auto r = services::read_cosmos_offsets(f.state_file.string(), "nobeyama45m");
  ASSERT_TRUE(r.offsets.has_value()) << r.problem;
  EXPECT_DOUBLE_EQ(r.offsets->x_mm, 12.75);
  f.target(-0.3, 0.375);
  ASSERT_TRUE(f.until([&] { return f.sut->status().commands_confirmed == 1; })) << f.sut->detail();
  EXPECT_EQ(emu.received_pushsub(), (std::vector<std::string>{"pushsub x 12.3750", "pushsub z -9.9000"}));
  EXPECT_FALSE(emu.log_contains("limit-violation"));
}

// A confirmation that cannot be saved stops the drive: the file would lag COSMOS.
TEST(CosmosDrive, AConfirmationThatCannotBeSavedStopsSending) {
  Emulator emu("drive-unsaved");
  DriveFixture f(emu.port, false, 0.0, true, "unsaved");
  ASSERT_TRUE(f.until([&] { return f.sut->status().link.state == LinkState::kConnected; }));
  // The state file's place becomes a directory: the rename fails.
  fs::remove(f.state_file);
  fs::create_directories(f.state_file / "blocker");
  f.target(0.3, 0.0);
  ASSERT_TRUE(f.until([&] { return f.sut->status().commands_confirmed == 1; })) << f.sut->detail();
  EXPECT_EQ(f.sut->status().state_write_errors, 1u);
  EXPECT_EQ(f.sut->trouble().rfind("COSMOS offsets not saved: state file not written: rename", 0), 0u)
      << f.sut->trouble();
  f.target(0.6, 0.0);  // not sent (the retry within 1 s is not due yet)
  run_for(f.io, 200ms);
  EXPECT_EQ(f.sut->status().commands_sent, 1u);
  EXPECT_EQ(emu.received_pushsub(), (std::vector<std::string>{"pushsub z 0.3000"}));
  // Writable again: after the 1 s retry interval the next target saves first, then goes out.
  fs::remove_all(f.state_file);
  run_for(f.io, 1100ms);
  f.target(0.6, 0.0);
  ASSERT_TRUE(f.until([&] { return f.sut->status().commands_confirmed == 2; })) << f.sut->detail();
  EXPECT_EQ(f.sut->trouble(), "");
  EXPECT_DOUBLE_EQ(services::read_cosmos_offsets(f.state_file.string(), "nobeyama45m").offsets->z_mm, 0.6);
}

TEST(CosmosDrive, RefusesAProfileWithoutXAndZ) {
  boost::asio::io_context io;
  auto profile = config::load_profile("nobeyama45m-2024");
  profile.axis_names = {"Z", "Y"};
  services::CosmosDriveOptions o;
  try {
    services::CosmosDrive sut(io, profile, 1.0, o);
    ADD_FAILURE() << "accepted axes that are not X and Z";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("COSMOS moves exactly the axes X and Z"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mao::testing
