// mao-actuator --backend cosmos against mao-cosmos-emulator, both real
// processes: the emulator on 127.0.0.1 (a free port it picks and prints on
// its first line), the actuator and this test's own participant on the
// loopback-only DDS configuration, domain 41. Every process is bounded by
// timeout(1) and its own lifetime and stopped by the test.
//
// The test profile is nobeyama45m-2024 (mm, axes Z then X; steps
// 0.05 .. 0.300 mm Z, 0.05 .. 0.375 mm X) with the travel limits tightened
// to |Z| <= 0.5 mm and |X| <= 0.6 mm (u_bar likewise), so that both travel and step limits act
// within two commands, and the slew limit raised to 1000 mm/s so that
// commands a few ms apart are limited per command only. The restart,
// confirm-offsets and slew tests use nobeyama45m-2024 itself (slew 0.6 / 0.75
// mm/s) or with only the slew raised. Every actuator keeps COSMOS's offsets
// in a state file in the test's log directory; a fresh emulator (at 0, 0) is
// started with --cosmos-assume-zero unless the test says otherwise. Expected values are worked out by hand in the
// comments; offsets travel with 4 decimals, so the wire text compares exactly
// and confirmed values within 1e-12 m (rounding of mm -> m only).

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dds_layer/clock.hpp"
#include "dds_layer/endpoints.hpp"
#include "dds_layer/topics.hpp"
#include "service/service_shell.hpp"
#include "../unit/tool_run.hpp"
#include "cosmos_emulator_process.hpp"
#include "service_process.hpp"
#include "test_bus.hpp"

namespace mao::testing {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr int kDomain = 41;

fs::path log_dir(const std::string& test) {
  const fs::path dir = fs::path(MAO_BINARY_DIR) / "test-logs" / "actuator_cosmos" / test;
  fs::create_directories(dir);
  return dir;
}

// The 2024 profile with travel |Z| <= 0.5 mm, |X| <= 0.6 mm (tighter than
// COSMOS's 24 / 48 mm, as the limiters require).
fs::path tight_profile(const fs::path& dir) {
  std::ifstream in(fs::path(MAO_SOURCE_DIR) / "deploy/profiles/nobeyama45m-2024.toml");
  std::stringstream text;
  text << in.rdbuf();
  std::string t = text.str();
  const auto replace = [&t](const std::string& from, const std::string& to) {
    const auto at = t.find(from);
    if (at == std::string::npos) throw std::runtime_error("profile template lacks: " + from);
    t.replace(at, from.size(), to);
  };
  replace("name = \"nobeyama45m-2024\"", "name = \"nobeyama45m-2024-tight-travel\"");
  replace("travel_limit = 24.0", "travel_limit = 0.5");
  replace("travel_limit = 48.0", "travel_limit = 0.6");
  replace("saturation_limit = 19.0", "saturation_limit = 0.5");  // u_bar <= travel (the loader's rule)
  replace("saturation_limit = 38.0", "saturation_limit = 0.6");
  replace("slew_limit_per_s = 0.600", "slew_limit_per_s = 1000");
  replace("slew_limit_per_s = 0.750", "slew_limit_per_s = 1000");
  const fs::path p = dir / "tight-travel.toml";
  std::ofstream(p) << t;
  return p;
}

// The 2024 profile with the slew limit raised to 1000 mm/s (per-command steps only).
fs::path fast_profile(const fs::path& dir) {
  std::ifstream in(fs::path(MAO_SOURCE_DIR) / "deploy/profiles/nobeyama45m-2024.toml");
  std::stringstream text;
  text << in.rdbuf();
  std::string t = text.str();
  for (const char* from : {"slew_limit_per_s = 0.600", "slew_limit_per_s = 0.750"}) {
    const auto at = t.find(from);
    if (at == std::string::npos) throw std::runtime_error(std::string("profile template lacks: ") + from);
    t.replace(at, std::strlen(from), "slew_limit_per_s = 1000");
  }
  const fs::path p = dir / "fast-slew.toml";
  std::ofstream(p) << t;
  return p;
}

// mao-cosmos-emulator: at most 90 s; port 0: a free one.
struct Emulator : CosmosEmulatorProcess {
  Emulator(const fs::path& dir, std::vector<std::string> args = {}, std::uint16_t at = 0,
           const std::string& name = "emulator")
      : CosmosEmulatorProcess(dir / (name + ".log"), std::move(args), at, 90) {}
};

// The test's participant: TestBus (status, state, acks, operator commands)
// plus a command writer and elevation / weather readers.
struct Bus {
  // command_deadline: offered by the command writer; the actuator must request at least as long.
  explicit Bus(std::chrono::nanoseconds command_deadline = std::chrono::seconds(10))
      : bus(kDomain),
        // Offers 10 s by default: within the actuator's requested 30 s (--command-deadline).
        command_writer(bus.participant(), dds_layer::topic_qos<mao_msg_SubreflectorCommand>(command_deadline)),
        elevation_reader(bus.participant(), deep()),
        weather_reader(bus.participant(), deep()) {}

  static dds_layer::QosPtr deep() {
    auto q = dds_layer::make_qos(dds_layer::QosProfile::kSensorStream);
    dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1000);
    return q;
  }
  // u in metres, profile order (Z, X).
  void command(double z_m, double x_m) {
    mao_msg_SubreflectorCommand c{};
    service::copy_name(c.telescope_id, std::string("nobeyama45m"));
    c.writer_incarnation = dds_layer::process_incarnation();
    c.sequence_number = ++sequence;
    c.source_time_ns = service::now_ns();
    c.epl_sequence = sequence;
    c.axis_count = 2;
    c.u_m[0] = c.u_tilde_m[0] = z_m;
    c.u_m[1] = c.u_tilde_m[1] = x_m;
    ASSERT_GE(command_writer.write(c), 0);
  }
  bool poll_until(const std::function<bool()>& done, double timeout_s) {
    return bus.poll_until(
        [&] {
          elevation_reader.take_each([this](const auto& s) { elevations.push_back(s); });
          weather_reader.take_each([this](const auto& s) { weathers.push_back(s); });
          return done();
        },
        timeout_s);
  }
  // An operator command with the given id (TestBus::send numbers its own):
  // for re-sending one, as maoctl's retries do.
  void operator_command(std::uint64_t id, mao_msg_OperatorCommandKind kind, const std::vector<double>& values) {
    if (!operator_writer) {
      operator_writer.emplace(bus.participant());
      bus.poll_for(1.0);  // discovery
    }
    mao_msg_OperatorCommand c{};
    service::copy_name(c.telescope_id, std::string("nobeyama45m"));
    service::copy_name(c.service, std::string("actuator"));
    service::copy_name(c.issuer, std::string("test"));
    c.command_id = id;
    c.kind = kind;
    c.value_count = static_cast<std::uint16_t>(values.size());
    for (std::size_t i = 0; i < values.size(); ++i) c.values[i] = values[i];
    ASSERT_GE(operator_writer->write(c), 0);
  }
  // Readers the command writer has matched so far (cumulative): a restarted
  // actuator's reader shows as an increase.
  std::uint32_t command_matches() const {
    dds_publication_matched_status_t st{};
    dds_get_publication_matched_status(command_writer.get(), &st);
    return st.total_count;
  }
  const mao_msg_ComponentStatus* actuator() const { return bus.latest_status("actuator"); }
  std::string detail() const {
    const auto* s = actuator();
    return s ? text(s->detail, sizeof s->detail) : std::string("(no status)");
  }
  std::string reason() const {
    const auto* s = actuator();
    return s ? text(s->reason, sizeof s->reason) : std::string("(no status)");
  }
  bool detail_has(const std::string& what) const { return detail().find(what) != std::string::npos; }
  // The newest state whose command_sequence is `seq`, or nullptr.
  const mao_msg_SubreflectorState* state_for(std::uint64_t seq) const {
    for (auto it = bus.states.rbegin(); it != bus.states.rend(); ++it) {
      if (it->command_sequence == seq) return &*it;
    }
    return nullptr;
  }

  TestBus bus;
  dds_layer::Writer<mao_msg_SubreflectorCommand> command_writer;
  dds_layer::Reader<mao_msg_Elevation, 64> elevation_reader;
  dds_layer::Reader<mao_msg_Weather, 64> weather_reader;
  std::vector<mao_msg_Elevation> elevations;
  std::vector<mao_msg_Weather> weathers;
  std::uint64_t sequence = 0;
  std::optional<dds_layer::Writer<mao_msg_OperatorCommand>> operator_writer;
};

bool has(const std::vector<std::string>& args, const std::string& option) {
  return std::find(args.begin(), args.end(), option) != args.end();
}

// mao-actuator --backend cosmos, enabled, at most 90 s. Unless `extra` says:
// the tight profile, the state file dir/cosmos-offsets and --cosmos-assume-zero.
std::unique_ptr<ServiceProcess> start_actuator(const fs::path& dir, std::uint16_t port,
                                               std::vector<std::string> extra = {}) {
  std::vector<std::string> a{"--domain",        std::to_string(kDomain),
                             "--backend",       "cosmos",
                             "--cosmos-port",   std::to_string(port),
                             "--weather-interval", "0.2",
                             "--heartbeat",     "0.2",
                             "--enable"};
  if (!has(extra, "--profile")) a.insert(a.end(), {"--profile", tight_profile(dir).string()});
  if (!has(extra, "--cosmos-state-file")) {
    fs::remove(dir / "cosmos-offsets");
    a.insert(a.end(), {"--cosmos-state-file", (dir / "cosmos-offsets").string(), "--cosmos-assume-zero"});
  }
  // No command lateness unless a test asks for it (30 s; the writer offers 10 s).
  if (std::find(extra.begin(), extra.end(), "--command-deadline") == extra.end()) {
    a.insert(a.end(), {"--command-deadline", "30"});
  }
  a.insert(a.end(), extra.begin(), extra.end());
  return std::make_unique<ServiceProcess>("mao-actuator", a, dir / "actuator.log", 90);
}

class ActuatorCosmos : public ::testing::Test {
 protected:
  void SetUp() override { use_loopback_dds(); }
};

TEST_F(ActuatorCosmos, LimitedOffsetsReachCosmosAndTheStateFollows) {
  const fs::path dir = log_dir("limits");
  Emulator emu(dir, {"--el-start", "30", "--wind", "3.5", "--temperature", "-2"});
  Bus bus;
  auto sut = start_actuator(dir, emu.port);
  ASSERT_TRUE(bus.poll_until([&] { return bus.detail_has("cosmos=connected") && bus.actuator()->input_late == 0; },
                             20.0))
      << "actuator not connected to COSMOS: " << bus.detail() << " / " << bus.reason() << "; logs in " << dir;

  // Command 1: Z 1.0 mm, X -1.0 mm. Travel: Z -> 0.5, X -> -0.6; step from 0:
  // Z 0.5 > 0.300 -> 0.300, X -0.6 beyond -0.375 -> -0.375. X is sent before Z.
  bus.command(1.0e-3, -1.0e-3);
  ASSERT_TRUE(bus.poll_until(
      [&] {
        const auto* s = bus.state_for(1);
        return s && std::abs(s->target_m[0] - 0.3e-3) < 1e-12 && std::abs(s->target_m[1] + 0.375e-3) < 1e-12;
      },
      5.0))
      << bus.detail();
  // Command 2, the same request: Z 0.3 -> 0.5 (step 0.2, travel), X -0.375 -> -0.6 (step 0.225, travel).
  bus.command(1.0e-3, -1.0e-3);
  ASSERT_TRUE(bus.poll_until(
      [&] {
        const auto* s = bus.state_for(2);
        return s && std::abs(s->target_m[0] - 0.5e-3) < 1e-12 && std::abs(s->target_m[1] + 0.6e-3) < 1e-12;
      },
      5.0))
      << bus.detail();
  // Command 3, the same again: at the travel limits, step 0 < step_min: nothing sent.
  bus.command(1.0e-3, -1.0e-3);
  ASSERT_TRUE(bus.poll_until([&] { return bus.state_for(3) != nullptr; }, 5.0));
  const auto confirmed_at = Clock::now();

  // p_m is modelled: T dp/dt + p = target, T = 0.2 s. 2.5 s after the last
  // confirmation |p - target| <= 0.6 mm x exp(-12.5) = 2.2e-9 m: within 1e-8 m.
  bus.poll_until([&] { return Clock::now() - confirmed_at > 2500ms; }, 5.0);
  const auto& last = bus.bus.states.back();
  EXPECT_NEAR(last.p_m[0], 0.5e-3, 1e-8);
  EXPECT_NEAR(last.p_m[1], -0.6e-3, 1e-8);
  EXPECT_NEAR(last.target_m[0], 0.5e-3, 1e-12);
  EXPECT_NEAR(last.target_m[1], -0.6e-3, 1e-12);
  // ...and it moves continuously: some state had Z strictly between the first
  // confirmed offset's start (0) and the final target.
  bool between = false;
  for (const auto& s : bus.bus.states) between |= s.p_m[0] > 1e-6 && s.p_m[0] < 0.5e-3 - 1e-6;
  EXPECT_TRUE(between) << "p_m jumped instead of following the first-order model";

  EXPECT_EQ(emu.received_pushsub(), (std::vector<std::string>{"pushsub x -0.3750", "pushsub z 0.3000",
                                                              "pushsub x -0.6000", "pushsub z 0.5000"}));
  EXPECT_FALSE(emu.log_contains("limit-violation"));

  // Elevation and weather from pullwte (every 0.2 s): the emulator's values
  // exactly as configured (rate 0), COSMOS's time stamp converted from JST to
  // UTC: within 5 s of this machine's clock (same clock; the bound covers
  // scheduling under the sanitizers).
  ASSERT_TRUE(bus.poll_until([&] { return bus.elevations.size() >= 3 && bus.weathers.size() >= 3; }, 5.0))
      << bus.elevations.size() << " elevation, " << bus.weathers.size() << " weather samples";
  const std::int64_t now = service::now_ns();
  for (const auto& e : bus.elevations) {
    EXPECT_NEAR(e.elevation_deg, 30.0, 1e-9);
    EXPECT_LT(std::llabs(e.source_time_ns - now), 5'000'000'000LL);
    EXPECT_EQ(text(e.telescope_id, sizeof e.telescope_id), "nobeyama45m");
  }
  for (std::size_t i = 0; i < bus.weathers.size(); ++i) {
    const auto& w = bus.weathers[i];
    EXPECT_NEAR(w.wind_m_per_s, 3.5, 1e-9);
    EXPECT_NEAR(w.temperature_c, -2.0, 1e-9);
    EXPECT_NEAR(w.elevation_deg, 30.0, 1e-9);
    EXPECT_EQ(text(w.source, sizeof w.source), "cosmos");
    EXPECT_LT(std::llabs(w.source_time_ns - now), 5'000'000'000LL);
    if (i > 0) {
      EXPECT_GT(w.sequence_number, bus.weathers[i - 1].sequence_number);
    }
  }
  EXPECT_EQ(sut->stop(), 0) << "actuator did not exit cleanly; log " << dir / "actuator.log";
}

TEST_F(ActuatorCosmos, DryRunSendsNothingUntilTurnedOff) {
  const fs::path dir = log_dir("dry-run");
  Emulator emu(dir);
  Bus bus;
  auto sut = start_actuator(dir, emu.port, {"--dry-run"});
  ASSERT_TRUE(bus.poll_until([&] { return bus.detail_has("cosmos=connected"); }, 20.0)) << bus.detail();
  EXPECT_TRUE(bus.detail_has("dry_run=1")) << bus.detail();

  // Three commands, each would move Z by a step: limited, counted, not sent.
  for (int k = 0; k < 3; ++k) {
    bus.command(0.2e-3, 0.0);
    bus.poll_until([] { return false; }, 0.2);
  }
  ASSERT_TRUE(bus.poll_until([&] { return bus.detail_has("dry_run_commands=1"); }, 5.0)) << bus.detail();
  // The weather is still polled (read-only), so the link was used meanwhile.
  ASSERT_TRUE(bus.poll_until([&] { return !bus.weathers.empty(); }, 5.0));
  const auto* s = bus.state_for(3);
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->target_m[0], 0.0);  // nothing confirmed
  EXPECT_TRUE(emu.received_pushsub().empty());

  // The operator turns dry run off (SET_DRY_RUN 0): the next command goes out,
  // its step counted from what COSMOS holds (0): Z 0.2 mm (0.05 <= 0.2 <= 0.3).
  const auto id = bus.bus.send("actuator", mao_msg_CMD_SET_DRY_RUN, {0.0});
  const auto* ack = bus.bus.final_ack(id);
  ASSERT_NE(ack, nullptr);
  EXPECT_EQ(ack->result, mao_msg_ACK_COMPLETED) << text(ack->reason, sizeof ack->reason);
  EXPECT_TRUE(bus.bus.accepted(id));
  // A malformed one is refused with the reason.
  const auto bad = bus.bus.send("actuator", mao_msg_CMD_SET_DRY_RUN, {2.0});
  const auto* bad_ack = bus.bus.final_ack(bad);
  ASSERT_NE(bad_ack, nullptr);
  EXPECT_EQ(bad_ack->result, mao_msg_ACK_REJECTED);
  EXPECT_NE(text(bad_ack->reason, sizeof bad_ack->reason).find("1 (dry run) or 0"), std::string::npos);

  bus.command(0.2e-3, 0.0);
  ASSERT_TRUE(bus.poll_until(
      [&] {
        const auto* st = bus.state_for(4);
        return st && std::abs(st->target_m[0] - 0.2e-3) < 1e-12;
      },
      5.0))
      << bus.detail();
  EXPECT_EQ(emu.received_pushsub(), (std::vector<std::string>{"pushsub z 0.2000"}));
  EXPECT_TRUE(bus.detail_has("dry_run=0")) << bus.detail();
  EXPECT_EQ(sut->stop(), 0);
}

// The index of the first actuator status at or after `from` that matches, or -1.
long find_status(const Bus& bus, std::size_t from, const std::function<bool(const mao_msg_ComponentStatus&)>& pred) {
  for (std::size_t i = from; i < bus.bus.statuses.size(); ++i) {
    const auto& s = bus.bus.statuses[i];
    if (text(s.service, sizeof s.service) == "actuator" && pred(s)) return static_cast<long>(i);
  }
  return -1;
}

TEST_F(ActuatorCosmos, FaultsShowInTheStatusAndTheActuatorRecovers) {
  const fs::path dir = log_dir("faults");
  Emulator emu(dir);
  Bus bus;
  // Replies later than 0.3 s drop the link; pullwte every 0.2 s probes it.
  auto sut = start_actuator(dir, emu.port, {"--cosmos-timeout", "0.3"});
  ASSERT_TRUE(bus.poll_until([&] { return bus.detail_has("cosmos=connected") && bus.actuator()->input_late == 0; },
                             20.0))
      << bus.detail() << " / " << bus.reason();

  struct Fault {
    const char* name;
    const char* emulator_line;  // switches the fault on
    const char* reason;         // in the actuator's status reason while it lasts
  };
  const Fault faults[] = {
      // The second request from now (a pullwte) is answered by closing the connection.
      {"drop", "emu drop-after 1", "closed the connection"},
      // Every reply 600 ms late > 300 ms: timeout, the link is dropped, reconnects, times out again.
      {"late", "emu delay 600", "within 300 ms"},
      // Every reply is garbage: the exchange fails, the connection stays.
      {"garbage", "emu garbage-every 1", "pullwte failed"},
  };
  for (const Fault& f : faults) {
    const std::size_t from = bus.bus.statuses.size();
    ASSERT_EQ(emu.control(f.emulator_line).rfind("emu ok", 0), 0u) << f.name;
    long trouble = -1;
    ASSERT_TRUE(bus.poll_until(
        [&] {
          trouble = find_status(bus, from, [&](const mao_msg_ComponentStatus& s) {
            return s.input_late && text(s.reason, sizeof s.reason).find(f.reason) != std::string::npos;
          });
          return trouble >= 0;
        },
        10.0))
        << f.name << ": no status with input trouble \"" << f.reason << "\"; latest reason \"" << bus.reason()
        << "\", detail " << bus.detail();
    ASSERT_EQ(emu.control("emu reset").rfind("emu ok", 0), 0u) << f.name;
    // Recovers by itself: reconnect after the backoff (0.25 s doubling, at
    // most 8 s) and a pullwte that parses; bound 20 s.
    ASSERT_TRUE(bus.poll_until(
        [&] {
          return find_status(bus, static_cast<std::size_t>(trouble) + 1,
                             [](const mao_msg_ComponentStatus& s) { return !s.input_late; }) >= 0;
        },
        20.0))
        << f.name << ": did not recover; latest reason \"" << bus.reason() << "\", detail " << bus.detail();
  }
  // The counters say what happened: at least the drop and the timeouts reconnected, one timeout, one parse error.
  ASSERT_TRUE(bus.poll_until([&] { return bus.detail_has("cosmos=connected"); }, 5.0));
  const std::string d = bus.detail();
  const auto counter = [&d](const std::string& key) {
    const auto at = d.find(" " + key + "=");
    return at == std::string::npos ? -1L : std::stol(d.substr(at + key.size() + 2));
  };
  EXPECT_GE(counter("reconnects"), 2) << d;
  EXPECT_GE(counter("timeouts"), 1) << d;
  EXPECT_GE(counter("parse_errors"), 1) << d;
  // Nothing cut (the detail once held 127 characters): the last COSMOS counter
  // and the actuator's own field after it arrive whole.
  EXPECT_GE(counter("travel_clamped"), 0) << d;
  EXPECT_GE(counter("holding"), 0) << d;
  EXPECT_GT(d.size(), 127u) << d;
  EXPECT_EQ(bus.actuator()->state, mao_msg_STATE_ENABLED);
  EXPECT_EQ(sut->stop(), 0);
}

// A second actuator of the telescope goes to FAULT (one live instance per
// role) and must leave COSMOS alone: it never connects to its COSMOS (an
// emulator of its own, so its connections are told apart) and polls nothing,
// not while it listens at start nor in FAULT. Once the first is gone and it
// is recovered, it connects.
TEST_F(ActuatorCosmos, AnActuatorInFaultNeitherConnectsToCosmosNorPollsIt) {
  const fs::path dir = log_dir("fault-no-cosmos");
  fs::create_directories(dir / "first");
  fs::create_directories(dir / "second");
  Emulator emu_first(dir / "first"), emu_second(dir / "second");
  Bus bus;
  auto first = start_actuator(dir / "first", emu_first.port);
  ASSERT_TRUE(bus.poll_until([&] { return bus.detail_has("cosmos=connected"); }, 20.0)) << bus.detail();
  auto second = start_actuator(dir / "second", emu_second.port);
  pid_t second_pid = 0;
  for (int i = 0; i < 200 && (second_pid = second->service_pid()) == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const auto of_second = [&](const std::function<bool(const mao_msg_ComponentStatus&)>& pred) {
    return find_status(bus, 0, [&](const mao_msg_ComponentStatus& st) { return st.pid == second_pid && pred(st); }) >= 0;
  };
  ASSERT_TRUE(bus.poll_until([&] { return of_second([](const auto& st) { return st.state == mao_msg_STATE_FAULT; }); }, 20.0))
      << "the second actuator did not go to FAULT; log " << second->log();
  // In FAULT for 2 s: 10 pullwte periods (--weather-interval 0.2).
  bus.poll_until([] { return false; }, 2.0);
  // (Checked before the test's own control connection, which is accepted too.)
  EXPECT_FALSE(emu_second.log_contains("accepted")) << "the actuator in FAULT connected to COSMOS; see " << emu_second.log;
  const std::string status = emu_second.control("emu status");
  EXPECT_EQ(status.rfind("emu ok requests 0 ", 0), 0u) << "the actuator in FAULT sent requests to COSMOS: " << status;
  const auto accepted = [&] {
    std::size_t n = 0;
    for (const auto& l : read_lines(emu_second.log)) n += l.find("accepted") != std::string::npos ? 1 : 0;
    return n;
  };
  const std::size_t accepted_in_fault = accepted();  // the control connection
  EXPECT_TRUE(emu_first.log_contains("accepted")) << "the live actuator's COSMOS link (the positive control)";
  // The first gone, RECOVER (FAULT -> STANDBY): now it may talk to COSMOS, and does.
  EXPECT_EQ(first->stop(), 0);
  bus.poll_until([] { return false; }, 1.0);
  bus.operator_command(900, mao_msg_CMD_RECOVER, {});
  ASSERT_TRUE(bus.poll_until([&] { return of_second([](const auto& st) { return st.state == mao_msg_STATE_STANDBY; }); }, 10.0))
      << "not recovered; log " << second->log();
  EXPECT_TRUE(bus.poll_until([&] { return accepted() > accepted_in_fault; }, 10.0))
      << "the recovered actuator did not connect to COSMOS; log " << second->log();
  EXPECT_EQ(second->stop(), 0);
}

// A simulation beside the emulator: the scenario player with --no-elevation
// leaves COSMOS's elevation (52.5 deg here; wind-2024 would give 30 .. 70) the
// only one on mao_elevation, while its disturbance still flows.
TEST_F(ActuatorCosmos, ScenarioPlayerWithNoElevationLeavesCosmosTheOnlyElevation) {
  const fs::path dir = log_dir("no-elevation");
  Emulator emu(dir, {"--el-start", "52.5"});
  Bus bus;
  auto sut = start_actuator(dir, emu.port);
  ServiceProcess player("mao-scenario-player",
                        {"--domain", std::to_string(kDomain), "--profile", "nobeyama45m-2024", "--scenario", "wind-2024",
                         "--rate", "50", "--no-elevation", "--enable"},
                        dir / "scenario-player.log", 60);
  ASSERT_TRUE(bus.poll_until([&] { return bus.bus.disturbances.size() >= 50 && bus.elevations.size() >= 5; }, 20.0))
      << bus.bus.disturbances.size() << " disturbance, " << bus.elevations.size() << " elevation samples; logs in "
      << dir;
  for (const auto& e : bus.elevations) EXPECT_NEAR(e.elevation_deg, 52.5, 1e-9);
  EXPECT_EQ(player.stop(), 0);
  EXPECT_EQ(sut->stop(), 0);
}

// Monitoring sees the weather: mao-record writes mao_weather.csv with its
// columns, mao-monitor shows the topic with the emulator's values.
TEST_F(ActuatorCosmos, RecorderAndMonitorSeeTheWeather) {
  const fs::path dir = log_dir("monitoring");
  fs::remove_all(dir / "record");
  Emulator emu(dir, {"--wind", "7.25", "--temperature", "12.5", "--el-start", "41"});
  Bus bus;
  auto sut = start_actuator(dir, emu.port);
  ASSERT_TRUE(bus.poll_until([&] { return bus.weathers.size() >= 2; }, 20.0)) << "no weather; logs in " << dir;
  // Both tools stop by themselves after 3 s (weather every 0.2 s: about 15 samples).
  ServiceProcess recorder("mao-record", {"--domain", std::to_string(kDomain), "--out", (dir / "record").string(),
                                         "--duration", "3"},
                          dir / "record.log", 30);
  ServiceProcess monitor("mao-monitor", {"--domain", std::to_string(kDomain), "--interval", "1", "--duration", "3"},
                         dir / "monitor.log", 30);
  for (const auto end = Clock::now() + 20s; (recorder.running() || monitor.running()) && Clock::now() < end;) {
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_FALSE(recorder.running());
  EXPECT_FALSE(monitor.running());
  const auto csv = read_lines(dir / "record" / "mao_weather.csv");
  ASSERT_GE(csv.size(), 4u) << "expected a header and >= 3 rows in " << dir / "record";
  EXPECT_EQ(csv[0],
            "receive_time_ns,telescope_id,sequence_number,source_time_ns,wind_m_per_s,temperature_c,elevation_deg,source,"
            "writer_incarnation");
  EXPECT_NE(csv[1].find(",nobeyama45m,"), std::string::npos) << csv[1];
  EXPECT_NE(csv[1].find(",7.25,12.5,41,cosmos"), std::string::npos) << csv[1];
  bool shown = false;
  for (const auto& l : read_lines(dir / "monitor.log")) {
    shown |= l.rfind("mao_weather", 0) == 0 && l.find("wind_m_per_s 7.25 tmp_c 12.5 el_deg 41 src cosmos") != std::string::npos;
  }
  EXPECT_TRUE(shown) << "mao-monitor did not show mao_weather; see " << dir / "monitor.log";
  EXPECT_EQ(sut->stop(), 0);
}

// Commands stop: the actuator holds and sends COSMOS nothing new; the next
// command continues from the offset held.
TEST_F(ActuatorCosmos, LateCommandsHoldWithoutMovingCosmos) {
  const fs::path dir = log_dir("hold");
  Emulator emu(dir);
  Bus bus(std::chrono::milliseconds(500));  // offered 0.5 s <= requested 1 s
  auto sut = start_actuator(dir, emu.port, {"--command-deadline", "1"});
  ASSERT_TRUE(bus.poll_until([&] { return bus.detail_has("cosmos=connected"); }, 20.0)) << bus.detail();
  bus.command(0.3e-3, 0.0);  // Z 0 -> 0.3 (one full step)
  ASSERT_TRUE(bus.poll_until(
      [&] {
        const auto* s = bus.state_for(1);
        return s && std::abs(s->target_m[0] - 0.3e-3) < 1e-12 && !s->holding;
      },
      5.0))
      << bus.detail();
  // No command for > 1 s: holding, input trouble "commands late".
  ASSERT_TRUE(bus.poll_until(
      [&] {
        const auto* s = bus.actuator();
        return s && s->input_late && bus.reason().find("commands late") != std::string::npos &&
               bus.bus.states.back().holding;
      },
      5.0))
      << bus.reason();
  bus.poll_until([] { return false; }, 0.5);
  EXPECT_EQ(emu.received_pushsub(), (std::vector<std::string>{"pushsub z 0.3000"}));
  EXPECT_NEAR(bus.bus.states.back().target_m[0], 0.3e-3, 1e-12);
  // Resume: Z 0.3 -> 0.5 (a 0.2 mm step from the held offset, at the test profile's travel limit).
  bus.command(0.5e-3, 0.0);
  ASSERT_TRUE(bus.poll_until(
      [&] {
        const auto* s = bus.state_for(2);
        return s && std::abs(s->target_m[0] - 0.5e-3) < 1e-12 && !s->holding && !bus.actuator()->input_late;
      },
      5.0))
      << bus.detail() << " / " << bus.reason();
  EXPECT_EQ(emu.received_pushsub(), (std::vector<std::string>{"pushsub z 0.3000", "pushsub z 0.5000"}));
  EXPECT_EQ(sut->stop(), 0);
}

// COSMOS gone (the emulator stopped): the status says the link is down with
// the error; COSMOS back on the same port: the actuator reconnects by itself
// and the next command goes out.
TEST_F(ActuatorCosmos, CosmosGoneIsReportedAndItsReturnIsFoundWithoutHelp) {
  const fs::path dir = log_dir("gone");
  auto emu = std::make_unique<Emulator>(dir);
  const std::uint16_t port = emu->port;
  Bus bus;
  auto sut = start_actuator(dir, port);
  ASSERT_TRUE(bus.poll_until([&] { return bus.detail_has("cosmos=connected") && !bus.actuator()->input_late; }, 20.0))
      << bus.detail();
  emu.reset();  // SIGTERM; the link breaks, reconnects are refused
  ASSERT_TRUE(bus.poll_until(
      [&] {
        const auto* s = bus.actuator();
        return s && s->input_late && bus.reason().find("COSMOS 127.0.0.1:" + std::to_string(port)) == 0 &&
               bus.reason().find("refused") != std::string::npos;
      },
      10.0))
      << bus.reason();
  bus.command(0.1e-3, 0.0);  // waits for the link
  bus.poll_until([] { return false; }, 0.5);
  emu = std::make_unique<Emulator>(dir, std::vector<std::string>{}, port, "emulator-2");
  // Backoff 0.25 s doubling to at most 8 s: back within 8 s + the connect; bound 20 s.
  ASSERT_TRUE(bus.poll_until(
      [&] {
        const auto* s = bus.state_for(1);
        return s && std::abs(s->target_m[0] - 0.1e-3) < 1e-12 && !bus.actuator()->input_late;
      },
      20.0))
      << bus.detail() << " / " << bus.reason();
  EXPECT_EQ(emu->received_pushsub(), (std::vector<std::string>{"pushsub z 0.1000"}));
  EXPECT_EQ(sut->stop(), 0);
}

// ---- restart: COSMOS's offsets are never assumed ----

// The emulator's "emu status" fields target_x / target_z (mm, 4 decimals).
std::pair<std::string, std::string> emulator_targets(const CosmosEmulatorProcess& emu) {
  const std::string st = emu.control("emu status");
  std::smatch m;
  if (!std::regex_search(st, m, std::regex(R"(target_x (\S+) target_z (\S+))"))) return {"?", "?"};
  return {m[1], m[2]};
}

std::string file_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The exact case of issue 9: a previous actuator run left COSMOS at
// x 12.75, z -10.2; the actuator restarts (and so does the controller, whose
// first commands are near zero). Before: it assumed zero offsets and sent
// "pushsub x 0.3750" right after "x 12.7500" (a 12.4 mm step). Now it
// restores the offsets from its state file and steps from there.
TEST_F(ActuatorCosmos, RestartedActuatorContinuesFromTheOffsetsCosmosHolds) {
  const fs::path dir = log_dir("restart");
  Emulator emu(dir);
  Bus bus;
  const fs::path state = dir / "cosmos-offsets";
  fs::remove(state);
  // Run 1: from a fresh emulator (assumed 0, 0) to x 12.75 = 34 x 0.375,
  // z -10.2 = 34 x -0.3, one step per command (slew raised: commands 20 ms apart).
  {
    auto run1 = start_actuator(dir, emu.port,
                               {"--profile", fast_profile(dir).string(), "--cosmos-state-file", state.string(),
                                "--cosmos-assume-zero"});
    ASSERT_TRUE(bus.poll_until([&] { return bus.detail_has("cosmos=connected") && !bus.actuator()->input_late; },
                               20.0))
        << bus.detail() << " / " << bus.reason();
    const auto reached = [&] { return emulator_targets(emu) == std::make_pair(std::string("12.7500"), std::string("-10.2000")); };
    for (const auto end = Clock::now() + 30s; !reached() && Clock::now() < end;) {
      bus.command(-10.2e-3, 12.75e-3);
      bus.poll_until([] { return false; }, 0.02);
    }
    ASSERT_TRUE(reached()) << emu.control("emu status");
    bus.poll_until([] { return false; }, 0.3);  // the last confirmation is saved
    EXPECT_EQ(run1->stop(), 0);
  }
  EXPECT_NE(file_text(state).find("\nx_mm = 12.7500\nz_mm = -10.2000\n"), std::string::npos) << file_text(state);
  const std::size_t sent_by_run1 = emu.received_pushsub().size();
  EXPECT_EQ(sent_by_run1, 68u);  // 34 per axis

  // Run 2: the shipped profile, no --cosmos-assume-zero: restored from the file.
  const std::uint32_t matches = bus.command_matches();
  auto run2 = start_actuator(dir, emu.port,
                             {"--profile", "nobeyama45m-2024", "--cosmos-state-file", state.string()});
  const std::size_t from = bus.bus.statuses.size();
  ASSERT_TRUE(bus.poll_until(
      [&] {
        return find_status(bus, from, [](const mao_msg_ComponentStatus& st) {
                 const std::string d = text(st.detail, sizeof st.detail);
                 return st.state == mao_msg_STATE_ENABLED && !st.input_late &&
                        d.find("cosmos=connected offsets=known") != std::string::npos;
               }) >= 0;
      },
      20.0))
      << bus.detail() << " / " << bus.reason();
  ASSERT_TRUE(bus.poll_until([&] { return bus.command_matches() > matches; }, 10.0)) << "run 2 never read commands";
  // The restarted controller asks for Z -0.3, X 0.375 mm (what was sent before).
  bus.command(-0.3e-3, 0.375e-3);
  const std::uint64_t seq = bus.sequence;
  ASSERT_TRUE(bus.poll_until(
      [&] {
        const auto* st = bus.state_for(seq);
        return st && std::abs(st->target_m[1] - 12.375e-3) < 1e-12 && std::abs(st->target_m[0] + 9.9e-3) < 1e-12;
      },
      5.0))
      << bus.detail();
  const auto sent = emu.received_pushsub();
  ASSERT_EQ(sent.size(), sent_by_run1 + 2) << emu.log;
  // One step_max from 12.75 and from -10.2, not 12.4 / 9.9 mm.
  EXPECT_EQ(sent[sent_by_run1], "pushsub x 12.3750");
  EXPECT_EQ(sent[sent_by_run1 + 1], "pushsub z -9.9000");
  EXPECT_FALSE(emu.log_contains("limit-violation"));
  EXPECT_EQ(run2->stop(), 0);
}

// The actuator on the shipped 2024 profile with `state` removed: COSMOS's
// offsets unknown to it.
std::unique_ptr<ServiceProcess> start_without_state_file(const fs::path& dir, const Emulator& emu,
                                                         const fs::path& state) {
  fs::remove(state);
  return start_actuator(dir, emu.port, {"--profile", "nobeyama45m-2024", "--cosmos-state-file", state.string()});
}

// No state file: the actuator refuses to move (and says how to go on) until
// the operator confirms the offsets COSMOS holds; then it moves from them
// within the limits.
TEST_F(ActuatorCosmos, WithoutAStateFileNothingMovesUntilTheOperatorConfirmsTheOffsets) {
  const fs::path dir = log_dir("confirm");
  Emulator emu(dir, {"--x-start", "12.75", "--z-start", "-10.2"});
  Bus bus;
  const fs::path state = dir / "cosmos-offsets";
  auto sut = start_without_state_file(dir, emu, state);
  const std::string unknown =
      "COSMOS offsets unknown: confirm with `maoctl confirm-offsets actuator --offsets Z=<m>,X=<m>`";
  ASSERT_TRUE(bus.poll_until(
      [&] { return bus.detail_has("cosmos=connected") && bus.actuator()->input_late && bus.reason() == unknown; },
      20.0))
      << bus.detail() << " / " << bus.reason();
  EXPECT_TRUE(bus.detail_has("offsets=UNKNOWN")) << bus.detail();
  EXPECT_TRUE(bus.detail_has("no state file " + state.string())) << bus.detail();
  // Commands meanwhile: nothing reaches COSMOS; the state says the offsets are not known (NaN).
  for (int k = 0; k < 5; ++k) {
    bus.command(-0.3e-3, 0.375e-3);
    bus.poll_until([] { return false; }, 0.1);
  }
  ASSERT_TRUE(bus.poll_until([&] { return bus.state_for(5) != nullptr; }, 5.0));
  EXPECT_TRUE(std::isnan(bus.state_for(5)->target_m[1]));
  EXPECT_TRUE(emu.received_pushsub().empty());
  EXPECT_TRUE(bus.detail_has("held_unknown=")) << bus.detail();

  // Malformed confirmations are refused with the reason (values: m, axes Z, X).
  struct Bad {
    std::vector<double> values;
    const char* reason;
  };
  const Bad bad[] = {
      {{0.01275}, "expected 2 values (the offsets in m, axes Z, X), then optionally 1 (force), got 1"},
      {{-0.0102, 0.01275, 2.0}, "the force flag after the offsets must be 0 or 1, got 2"},
      {{-0.0102, 0.05}, "axis X offset 0.05 m: beyond the travel limit 0.048 m"},
      {{std::nan(""), 0.01275}, "axis Z offset nan m: not finite"},
  };
  for (const Bad& b : bad) {
    const auto id = bus.bus.send("actuator", mao_msg_CMD_CONFIRM_OFFSETS, b.values);
    const auto* ack = bus.bus.final_ack(id);
    ASSERT_NE(ack, nullptr) << b.reason;
    EXPECT_EQ(ack->result, mao_msg_ACK_REJECTED) << b.reason;
    EXPECT_NE(text(ack->reason, sizeof ack->reason).find(b.reason), std::string::npos)
        << text(ack->reason, sizeof ack->reason);
  }
  EXPECT_FALSE(fs::exists(state));
  // The operator confirms: Z -10.2 mm, X 12.75 mm.
  const auto id = bus.bus.send("actuator", mao_msg_CMD_CONFIRM_OFFSETS, {-10.2e-3, 12.75e-3});
  const auto* ack = bus.bus.final_ack(id);
  ASSERT_NE(ack, nullptr);
  EXPECT_EQ(ack->result, mao_msg_ACK_COMPLETED) << text(ack->reason, sizeof ack->reason);
  // What was applied, per axis by name, in mm and m.
  const std::string confirmed = text(ack->reason, sizeof ack->reason);
  EXPECT_EQ(confirmed, "offsets confirmed: Z -10.2000 mm (-0.0102 m), X 12.7500 mm (0.01275 m)");
  EXPECT_NE(file_text(state).find("\nx_mm = 12.7500\nz_mm = -10.2000\n"), std::string::npos) << file_text(state);
  ASSERT_TRUE(bus.poll_until([&] { return !bus.actuator()->input_late && bus.detail_has("offsets=known"); }, 5.0))
      << bus.detail() << " / " << bus.reason();
  EXPECT_TRUE(emu.received_pushsub().empty());  // confirming moves nothing
  // The slew allowance counts from the last change of the limited target
  // (the refused commands above). One step after 0.6 s > step_max / slew = 0.5 s: the target it reaches.
  const auto step_and_expect = [&](double z_m, double x_m) {
    bus.poll_until([] { return false; }, 0.6);
    bus.command(-0.3e-3, 0.375e-3);
    const std::uint64_t seq = bus.sequence;
    return bus.poll_until(
        [&] {
          const auto* st = bus.state_for(seq);
          return st && std::abs(st->target_m[1] - x_m) < 1e-12 && std::abs(st->target_m[0] - z_m) < 1e-12;
        },
        5.0);
  };
  ASSERT_TRUE(step_and_expect(-9.9e-3, 12.375e-3)) << bus.detail();
  EXPECT_EQ(emu.received_pushsub(), (std::vector<std::string>{"pushsub x 12.3750", "pushsub z -9.9000"}));
  // The confirmation re-sent (same issuer and id, as a retry would be) is
  // done once: the steps still count from 12.375 / -9.9, where COSMOS is.
  bus.operator_command(id, mao_msg_CMD_CONFIRM_OFFSETS, {-10.2e-3, 12.75e-3});
  ASSERT_TRUE(bus.bus.poll_until(
      [&] {
        int completed = 0;
        for (const auto& a : bus.bus.acks) completed += a.command_id == id && a.result == mao_msg_ACK_COMPLETED;
        return completed >= 2;
      },
      5.0));
  // Answered as the first time (its issuer sent it once, it was done once).
  EXPECT_EQ(text(bus.bus.acks.back().reason, sizeof bus.bus.acks.back().reason), confirmed);
  ASSERT_TRUE(step_and_expect(-9.6e-3, 12.0e-3)) << bus.detail();
  EXPECT_EQ(emu.received_pushsub(), (std::vector<std::string>{"pushsub x 12.3750", "pushsub z -9.9000",
                                                              "pushsub x 12.0000", "pushsub z -9.6000"}));
  EXPECT_FALSE(emu.log_contains("limit-violation"));
  EXPECT_EQ(sut->stop(), 0);
}

// Issue 24 item 1, the reproduction: COSMOS holds x 12.75, z -10.2 mm and
// there is no state file. An operator confirmed `0.01275,-0.0102` as the
// help said (x, z); the actuator took it as Z, X, and the next pushsubs
// were x -9.8250, z 12.4500: steps of -22.6 and +22.7 mm (60 x step_max).
// Now maoctl takes values by axis name only (the names from the actuator's
// status), the ack names what was applied per axis in mm and m, and a
// confirmation beyond step_max from the held offsets needs --force, in
// maoctl and in the actuator. The shipped profile: step_max Z 0.300 mm,
// X 0.375 mm, slew 0.6 / 0.75 mm/s.
TEST_F(ActuatorCosmos, ConfirmingOffsetsByAxisNameMovesNoPushsubBeyondStepMax) {
  const fs::path dir = log_dir("confirm-named");
  Emulator emu(dir, {"--x-start", "12.75", "--z-start", "-10.2"});
  Bus bus;
  const fs::path state = dir / "cosmos-offsets";
  auto sut = start_without_state_file(dir, emu, state);
  ASSERT_TRUE(bus.poll_until(
      [&] { return bus.detail_has("cosmos=connected") && bus.detail_has("offsets=UNKNOWN"); }, 20.0))
      << bus.detail() << " / " << bus.reason();
  EXPECT_TRUE(bus.detail_has("axes=Z,X step_max_m=0.0003,0.000375 ")) << bus.detail();
  const auto maoctl = [&](const std::string& args, const std::string& name) {
    return run_tool_logged("maoctl", "--domain " + std::to_string(kDomain) + " confirm-offsets actuator " + args +
                                         " --timeout 10",
                           dir / ("maoctl-" + name + ".log"), 60);
  };
  const auto has = [](const Outcome& r, const std::string& what) { return r.output.find(what) != std::string::npos; };

  // The form the help used to give, x then z by position: refused, naming the form.
  auto r = maoctl("--offsets 0.01275,-0.0102", "positional");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(has(r, "--offsets: \"0.01275\" has no name: values are never taken by position; give NAME=VALUE "
                     "for each, e.g. --offsets Z=-0.0102,X=0.01275"))
      << r.output;
  // Unknown, repeated and missing axes: refused by name.
  r = maoctl("--offsets Z=-0.0102,x=0.01275", "unknown");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(has(r, "--offsets: unknown axis \"x\": the actuator's axes are Z, X")) << r.output;
  r = maoctl("--offsets Z=-0.0102,Z=0.01275", "repeated");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(has(r, "--offsets: Z is given twice")) << r.output;
  r = maoctl("--offsets Z=-0.0102", "missing");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(has(r, "--offsets: axis X missing: the actuator's axes are Z, X; give each once")) << r.output;
  EXPECT_FALSE(fs::exists(state));
  EXPECT_TRUE(emu.received_pushsub().empty());

  // By name (in any order): what COSMOS holds, confirmed.
  r = maoctl("--offsets X=0.01275,Z=-0.0102", "named");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(has(r, "Z: -10.2000 mm (-0.0102 m); held: unknown")) << r.output;
  EXPECT_TRUE(has(r, "actuator: COMPLETED: offsets confirmed: Z -10.2000 mm (-0.0102 m), X 12.7500 mm (0.01275 m)"))
      << r.output;
  EXPECT_NE(file_text(state).find("\nx_mm = 12.7500\nz_mm = -10.2000\n"), std::string::npos) << file_text(state);

  // The loop asks for Z -0.3, X 0.375 mm (far from what COSMOS holds): four
  // commands 0.6 s apart (> step_max / slew = 0.5 s), each one step_max.
  for (int k = 0; k < 4; ++k) {
    bus.poll_until([] { return false; }, 0.6);
    bus.command(-0.3e-3, 0.375e-3);
  }
  // By hand: x 12.75 - 4 x 0.375 = 11.25, z -10.2 + 4 x 0.3 = -9.0.
  ASSERT_TRUE(bus.poll_until(
      [&] {
        const auto* st = bus.state_for(bus.sequence);
        return st && std::abs(st->target_m[1] - 11.25e-3) < 1e-12 && std::abs(st->target_m[0] + 9.0e-3) < 1e-12;
      },
      10.0))
      << bus.detail();
  const auto sent = emu.received_pushsub();
  ASSERT_EQ(sent.size(), 8u) << emu.log;
  EXPECT_EQ(sent[0], "pushsub x 12.3750");  // not x -9.8250
  EXPECT_EQ(sent[1], "pushsub z -9.9000");  // not z 12.4500
  // No pushsub moves COSMOS by more than step_max from where it was (1e-9 mm: the wire's 4 decimals).
  double x = 12.75, z = -10.2;
  for (const auto& line : sent) {
    std::istringstream in(line);
    std::string word, axis;
    double to = 0.0;
    in >> word >> axis >> to;
    double& at = axis == "x" ? x : z;
    EXPECT_LE(std::abs(to - at), (axis == "x" ? 0.375 : 0.300) + 1e-9) << line << " from " << at;
    at = to;
  }
  EXPECT_FALSE(emu.log_contains("limit-violation"));

  // Confirming the old offsets again (stale by four steps): maoctl shows the
  // difference per axis and sends nothing without --force.
  r = maoctl("--offsets Z=-0.0102,X=0.01275", "stale");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(has(r, "Z: -10.2000 mm (-0.0102 m); held -9.0000 mm: differs by -1.2000 mm (step_max 0.3000 mm)"))
      << r.output;
  EXPECT_TRUE(has(r, "differs from the offsets it holds beyond step_max: Z by -1.2000 mm (step_max 0.3000 mm), X by "
                     "+1.5000 mm (step_max 0.3750 mm); nothing sent"))
      << r.output;
  EXPECT_TRUE(has(r, "--force")) << r.output;
  EXPECT_NE(file_text(state).find("\nx_mm = 11.2500\nz_mm = -9.0000\n"), std::string::npos) << file_text(state);
  // The actuator refuses it too without the force flag (a writer other than maoctl).
  const auto id = bus.bus.send("actuator", mao_msg_CMD_CONFIRM_OFFSETS, {-10.2e-3, 12.75e-3});
  const auto* refused = bus.bus.final_ack(id);
  ASSERT_NE(refused, nullptr);
  EXPECT_EQ(refused->result, mao_msg_ACK_REJECTED);
  EXPECT_EQ(text(refused->reason, sizeof refused->reason),
            "CONFIRM_OFFSETS: beyond step_max from the held offsets: Z -1.2000 mm (max 0.3000), X +1.5000 mm (max "
            "0.3750); needs force");
  EXPECT_NE(file_text(state).find("\nx_mm = 11.2500\nz_mm = -9.0000\n"), std::string::npos) << file_text(state);
  // With --force it is taken, and the ack says so.
  r = maoctl("--offsets Z=-0.0102,X=0.01275 --force", "forced");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(has(r, "offsets confirmed (forced): Z -10.2000 mm (-0.0102 m), X 12.7500 mm (0.01275 m)")) << r.output;
  EXPECT_EQ(emu.received_pushsub().size(), 8u);  // confirming moves nothing
  EXPECT_EQ(sut->stop(), 0);
}

// A corrupt state file is refused naming the file and what is wrong, never read as zero.
TEST_F(ActuatorCosmos, ACorruptStateFileIsRefusedNamingTheFile) {
  const fs::path dir = log_dir("corrupt");
  Emulator emu(dir, {"--x-start", "12.75"});
  Bus bus;
  const fs::path state = dir / "cosmos-offsets";
  std::ofstream(state, std::ios::trunc) << "telescope = nobeyama45m\nx_mm = 12.7.5\nz_mm = 0\n";
  auto sut = start_actuator(dir, emu.port, {"--profile", "nobeyama45m-2024", "--cosmos-state-file", state.string()});
  const std::string why = "last_error=\"state file " + state.string() + " is corrupt: line 2";
  ASSERT_TRUE(bus.poll_until(
      [&] {
        return bus.detail_has("cosmos=connected") && bus.actuator()->input_late &&
               bus.reason().rfind("COSMOS offsets unknown", 0) == 0 && bus.detail_has(why);
      },
      20.0))
      << bus.detail() << " / " << bus.reason();
  bus.command(0.0, 12.5e-3);
  ASSERT_TRUE(bus.poll_until([&] { return bus.state_for(1) != nullptr; }, 5.0));
  bus.poll_until([] { return false; }, 0.3);
  EXPECT_TRUE(emu.received_pushsub().empty());
  bool logged = false;
  for (const auto& l : read_lines(dir / "actuator.log")) {
    logged |= l.find(state.string() + " is corrupt: line 2: x_mm \"12.7.5\" is not a finite number") != std::string::npos;
  }
  EXPECT_TRUE(logged) << "see " << dir / "actuator.log";
  EXPECT_EQ(sut->stop(), 0);
}

// ---- the slew limit in time (issue 9: 300 commands at 100 Hz moved X 0 -> 48 mm in 1.33 s) ----

// 300 commands at 100 Hz asking X 48 mm, Z -24 mm. Every state's target
// (and every offset COSMOS received) is within step_max + slew x (time since
// the first command) of 0: X 0.375 + 0.75 t, Z 0.300 + 0.6 t mm, with t
// measured from just before the first command was written (so at least the
// actuator's own interval); tolerance 1e-9 m. And the limit does not stop the
// drive: after 3 s of commands the target is past the first step.
void expect_flood_bounded(Bus& bus, const std::function<void(std::int64_t, double, double)>& check_wire) {
  const std::int64_t start_ns = service::now_ns();
  for (int k = 0; k < 300; ++k) {
    bus.command(-24.0e-3, 48.0e-3);
    bus.poll_until([] { return false; }, 0.01);
  }
  ASSERT_TRUE(bus.poll_until([&] { return bus.state_for(bus.sequence) != nullptr; }, 5.0));
  std::size_t checked = 0;
  double last_x = 0.0, last_z = 0.0;
  for (const auto& st : bus.bus.states) {
    if (st.command_sequence == 0 || st.source_time_ns < start_ns) continue;
    const double t = static_cast<double>(st.source_time_ns - start_ns) * 1e-9;
    EXPECT_LE(st.target_m[1], (0.375 + 0.75 * t) * 1e-3 + 1e-9) << "X at t = " << t << " s";
    EXPECT_GE(st.target_m[0], -(0.300 + 0.6 * t) * 1e-3 - 1e-9) << "Z at t = " << t << " s";
    last_x = st.target_m[1];
    last_z = st.target_m[0];
    ++checked;
  }
  EXPECT_GT(checked, 100u);
  EXPECT_GT(last_x, 0.375e-3 + 1e-9) << "X did not move past the first step";
  EXPECT_LT(last_z, -0.300e-3 - 1e-9) << "Z did not move past the first step";
  check_wire(start_ns, last_x, last_z);
  ASSERT_TRUE(bus.poll_until([&] { return !bus.detail_has("slew_clamped=0"); }, 5.0)) << bus.detail();
}

TEST_F(ActuatorCosmos, AFloodOfCommandsMovesTheSimulatedDriveNoFasterThanTheSlewLimit) {
  const fs::path dir = log_dir("slew-simulated");
  Bus bus;
  ServiceProcess sut("mao-actuator",
                     {"--domain", std::to_string(kDomain), "--profile", "nobeyama45m-2024", "--heartbeat", "0.2",
                      "--command-deadline", "30", "--enable"},
                     dir / "actuator.log", 90);
  ASSERT_TRUE(bus.poll_until([&] { return bus.actuator() != nullptr && bus.actuator()->state == mao_msg_STATE_ENABLED; },
                             20.0));
  expect_flood_bounded(bus, [](std::int64_t, double, double) {});
  EXPECT_EQ(sut.stop(), 0);
}

TEST_F(ActuatorCosmos, AFloodOfCommandsMovesCosmosNoFasterThanTheSlewLimit) {
  const fs::path dir = log_dir("slew-cosmos");
  Emulator emu(dir);
  Bus bus;
  auto sut = start_actuator(dir, emu.port, {"--profile", "nobeyama45m-2024", "--cosmos-state-file",
                                            (dir / "offsets").string(), "--cosmos-assume-zero"});
  ASSERT_TRUE(bus.poll_until([&] { return bus.detail_has("cosmos=connected") && !bus.actuator()->input_late; }, 20.0))
      << bus.detail();
  expect_flood_bounded(bus, [&](std::int64_t, double, double) {
    // On the wire: every step within COSMOS's limits, and the last offsets
    // sent within the bound at the end (3 s of commands + 5 s to settle:
    // X 0.375 + 0.75 x 8 = 6.375 mm, far from the 48 mm seen before).
    EXPECT_FALSE(emu.log_contains("limit-violation"));
    const auto [x, z] = emulator_targets(emu);
    EXPECT_LT(std::stod(x), 6.375) << x;
    EXPECT_GT(std::stod(z), -5.1) << z;
  });
  EXPECT_EQ(sut->stop(), 0);
}

// Bad options end the process at once (exit 2) with a message naming what was wrong.
TEST_F(ActuatorCosmos, BadOptionsAreNamed) {
  const fs::path dir = log_dir("bad-options");
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const Case cases[] = {
      {{"--dry-run"}, "--dry-run: only with --backend cosmos"},
      {{"--backend", "cosmos"}, "length_unit \"arbitrary\""},
      {{"--backend", "cosmos", "--profile", "nobeyama45m-2024", "--cosmos-timeout", "0"}, "--cosmos-timeout: 0 is out of range"},
      {{"--backend", "cosmos", "--profile", "nobeyama45m-2024", "--weather-interval", "-1"}, "--weather-interval: -1 is out of range"},
      {{"--backend", "cosmos", "--publish-elevation", "--no-publish-elevation"}, "excludes"},
      {{"--cosmos-assume-zero"}, "--cosmos-assume-zero: only with --backend cosmos"},
      {{"--cosmos-state-file", "x"}, "--cosmos-state-file: only with --backend cosmos"},
      {{"--backend", "cosmos", "--profile", "nobeyama45m-2024", "--cosmos-assume-zero", "--cosmos-state-file",
        "/nonexistent-mao-dir/offsets"},
       "--cosmos-assume-zero: state file not written: cannot create /nonexistent-mao-dir/offsets.tmp"},
  };
  int k = 0;
  for (const Case& c : cases) {
    std::vector<std::string> a{"--domain", std::to_string(kDomain)};
    a.insert(a.end(), c.args.begin(), c.args.end());
    const fs::path log = dir / ("case" + std::to_string(++k) + ".log");
    ServiceProcess p("mao-actuator", a, log, 30);
    for (const auto end = Clock::now() + 20s; p.running() && Clock::now() < end;) std::this_thread::sleep_for(20ms);
    EXPECT_FALSE(p.running()) << c.message << ": still running";
    bool found = false;
    for (const auto& l : read_lines(log)) found |= l.find(c.message) != std::string::npos;
    EXPECT_TRUE(found) << "no \"" << c.message << "\" in " << log;
  }
}

}  // namespace
}  // namespace mao::testing
