// The operator and monitoring tools: maoctl against a fake component
// (COMPLETED, REJECTED, no answer, no service, an answer from another
// component, the latched status table, argument errors), the recorder's
// run.csv join (pure, and end to end over DDS, through the library and the
// command line with --plot), and the monitor's latency / rate bookkeeping
// (pure, with numbers worked by hand).
//
// Every DDS entity here uses the loopback-only configuration
// (deploy/cyclonedds-loopback.xml through CYCLONEDDS_URI, set before any DDS
// call) and its own domain id (40 + test number), so tests running in
// parallel do not see each other. Fake components run on their own thread
// for a bounded time and are always joined.

#include <gtest/gtest.h>

#include "stats/latency.hpp"
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dds_layer/endpoints.hpp"
#include "dds_layer/qos.hpp"
#include "dds_layer/status_partition.hpp"
#include "dds_layer/topics.hpp"
#include "maoctl.hpp"
#include "service/expected.hpp"
#include "monitor.hpp"
#include "monitor_core.hpp"
#include "record_core.hpp"
#include "recorder.hpp"
#include "report/csv_writer.hpp"
#include "report/gnuplot.hpp"
#include "service/endpoint_tag.hpp"

namespace {

namespace fs = std::filesystem;
namespace dl = mao::dds_layer;
using namespace std::chrono_literals;

// Loopback only, before any DDS call of any test.
class LoopbackEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    ::setenv("CYCLONEDDS_URI", "file://" MAO_SOURCE_DIR "/deploy/cyclonedds-loopback.xml", 1);
  }
};
[[maybe_unused]] const auto* const kLoopback =
    ::testing::AddGlobalTestEnvironment(new LoopbackEnvironment);

constexpr const char* kTelescope = "nobeyama45m";

template <std::size_t N>
void set_name(char (&field)[N], const std::string& value) {
  std::memset(field, 0, N);
  std::memcpy(field, value.data(), std::min(value.size(), N - 1));
}

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("mao-tools-dds-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<std::string> read_lines(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<double> numbers(const std::string& line) {
  std::vector<double> out;
  std::stringstream s(line);
  for (std::string cell; std::getline(s, cell, ',');) out.push_back(std::stod(cell));
  return out;
}

// Polls until `writer` matches a reader; false after `limit`.
bool wait_matched(dds_entity_t writer, std::chrono::milliseconds limit) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    dds_publication_matched_status_t s{};
    if (dds_get_publication_matched_status(writer, &s) == DDS_RETCODE_OK && s.current_count > 0) {
      return true;
    }
    std::this_thread::sleep_for(5ms);
  }
  return false;
}

// ---------------------------------------------------------------------------
// A fake service for maoctl: publishes its ComponentStatus (latched) at
// construction and answers OperatorCommands addressed to it, on its own
// thread for at most `max_run`.

enum class FakeMode {
  kComplete,        // ACCEPTED, then COMPLETED "done"
  kDropFirst,       // the first copy of each command is not answered (lost), then as kComplete
  kReject,          // REJECTED "k_i must be > 0"
  kSilent,          // reads commands, never answers
  kOtherComponent,  // answers COMPLETED but names itself "actuator"
};

class FakeComponent {
 public:
  // detail: what its status says before the shell's keys (axes=, radiators=, ...).
  FakeComponent(dds_domainid_t domain, std::string component, FakeMode mode,
                std::chrono::milliseconds max_run = 8000ms, const std::string& detail = "mode=closed_loop")
      : component_(std::move(component)),
        mode_(mode),
        participant_(domain, kTelescope),
        status_writer_(participant_, component_),
        ack_writer_(participant_, tagged(component_)) {
    command_reader_ = std::make_unique<dl::Reader<mao_msg_OperatorCommand>>(participant_, tagged(component_));
    mao_msg_ComponentStatus status{};
    set_name(status.telescope_id, kTelescope);
    set_name(status.service, component_);
    status.sequence_number = 7;
    status.source_time_ns = now_ns();
    status.state = mao_msg_STATE_ENABLED;
    set_name(status.reason, "enabled by operator");
    status.input_late = true;
    status.deadline_misses = 3;
    status.samples_in = 1200;
    status.samples_out = 1199;
    status.rejected = 2;
    // The shell's keys: a 5 s heartbeat, so this one status stays live (not
    // LOST) for the 15 s of any test here.
    set_name(status.detail, detail + " heartbeat_s=5 started_ns=1");
    EXPECT_EQ(status_writer_.write(status), DDS_RETCODE_OK);
    thread_ = std::thread([this, max_run] { run(max_run); });
  }
  ~FakeComponent() {
    stop_ = true;
    thread_.join();
  }
  std::vector<mao_msg_OperatorCommand> received() {
    std::lock_guard lock(mutex_);
    return received_;
  }

 private:
  void run(std::chrono::milliseconds max_run) {
    const auto end = std::chrono::steady_clock::now() + max_run;
    while (!stop_ && std::chrono::steady_clock::now() < end) {
      command_reader_->take_each([this](const mao_msg_OperatorCommand& c) { answer(c); });
      std::this_thread::sleep_for(2ms);
    }
  }
  void answer(const mao_msg_OperatorCommand& c) {
    if (std::strcmp(c.service, component_.c_str()) != 0 && std::strcmp(c.service, "*") != 0) {
      return;
    }
    {
      std::lock_guard lock(mutex_);
      received_.push_back(c);
    }
    auto ack = [&](mao_msg_AckResult result, const char* reason, const std::string& who) {
      mao_msg_OperatorAck a{};
      set_name(a.telescope_id, kTelescope);
      set_name(a.service, who);
      a.command_id = c.command_id;
      std::memcpy(a.issuer, c.issuer, sizeof a.issuer);
      a.result = result;
      set_name(a.reason, reason);
      EXPECT_EQ(ack_writer_.write(a), DDS_RETCODE_OK);
    };
    if (mode_ == FakeMode::kDropFirst) {
      std::lock_guard lock(mutex_);
      if (dropped_.insert(c.command_id).second) return;  // lost on the way
    }
    switch (mode_) {
      case FakeMode::kDropFirst:
      case FakeMode::kComplete:
        ack(mao_msg_ACK_ACCEPTED, "", component_);
        ack(mao_msg_ACK_COMPLETED, "done", component_);
        break;
      case FakeMode::kReject: ack(mao_msg_ACK_REJECTED, "k_i must be > 0", component_); break;
      case FakeMode::kSilent: break;
      case FakeMode::kOtherComponent: ack(mao_msg_ACK_COMPLETED, "done", "actuator"); break;
    }
  }

  // The operator QoS with the shell's endpoint tag, as a real service has it.
  static dl::QosPtr tagged(const std::string& component) {
    auto q = dl::make_qos(dl::QosProfile::kOperatorCommand);
    const std::string tag = mao::service::endpoint_tag(kTelescope, component);
    dds_qset_userdata(q.get(), tag.data(), tag.size());
    return q;
  }

  std::string component_;
  FakeMode mode_;
  std::set<std::uint64_t> dropped_;
  dl::Participant participant_;
  dl::StatusWriter status_writer_;  // in the component's status partition
  dl::Writer<mao_msg_OperatorAck> ack_writer_;
  std::unique_ptr<dl::Reader<mao_msg_OperatorCommand>> command_reader_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::vector<mao_msg_OperatorCommand> received_;
  std::thread thread_;
};

using mao::maoctl::CommandOutcome;
using mao::maoctl::CommandRequest;
using mao::maoctl::Connection;

TEST(MaoctlDds, EnableIsAcceptedThenCompleted) {
  FakeComponent fake(41, "controller", FakeMode::kComplete);
  CommandRequest request;
  request.service = "controller";
  request.kind = mao_msg_CMD_ENABLE;
  request.timeout = 5000ms;
  std::vector<std::string> printed;

  const auto result = mao::maoctl::send_command(
      Connection{41, kTelescope}, request,
      [&](const mao_msg_OperatorAck& a) { printed.push_back(mao::maoctl::format_ack(a)); });

  EXPECT_EQ(result.outcome, CommandOutcome::kCompleted);
  EXPECT_EQ(mao::maoctl::exit_code(result.outcome), 0);
  EXPECT_TRUE(result.sent);
  ASSERT_EQ(printed.size(), 2u);
  EXPECT_EQ(printed[0], "controller: ACCEPTED");
  EXPECT_EQ(printed[1], "controller: COMPLETED: done");
  const auto received = fake.received();
  ASSERT_EQ(received.size(), 1u);
  EXPECT_EQ(received[0].kind, mao_msg_CMD_ENABLE);
  EXPECT_EQ(received[0].command_id, result.command_id);
  EXPECT_EQ(received[0].command_id >> 32, static_cast<std::uint64_t>(::getpid()));
  EXPECT_EQ(std::string(received[0].issuer).rfind("maoctl@", 0), 0u) << received[0].issuer;
  EXPECT_STREQ(received[0].telescope_id, kTelescope);
}

TEST(MaoctlDds, GainsRejectedWithTheServicesReason) {
  FakeComponent fake(42, "controller", FakeMode::kReject);
  CommandRequest request;
  request.service = "controller";
  request.kind = mao_msg_CMD_SET_GAINS;
  request.values = {0.5, 0.6, 1.5, 1.6};  // k_i (2 axes), then k_p
  request.timeout = 5000ms;

  const auto result = mao::maoctl::send_command(Connection{42, kTelescope}, request);

  EXPECT_EQ(result.outcome, CommandOutcome::kRejected);
  EXPECT_EQ(mao::maoctl::exit_code(result.outcome), 3);
  EXPECT_EQ(result.reason, "k_i must be > 0");
  const auto received = fake.received();
  ASSERT_EQ(received.size(), 1u);
  ASSERT_EQ(received[0].value_count, 4);
  EXPECT_EQ(received[0].values[0], 0.5);
  EXPECT_EQ(received[0].values[3], 1.6);
}

TEST(MaoctlDds, SilentServiceTimesOut) {
  FakeComponent fake(43, "controller", FakeMode::kSilent);
  CommandRequest request;
  request.service = "controller";
  request.kind = mao_msg_CMD_RESET;
  request.timeout = 1500ms;
  const auto start = std::chrono::steady_clock::now();

  const auto result = mao::maoctl::send_command(Connection{43, kTelescope}, request);

  const auto elapsed = std::chrono::steady_clock::now() - start;
  EXPECT_EQ(result.outcome, CommandOutcome::kTimeout);
  EXPECT_EQ(mao::maoctl::exit_code(result.outcome), 4);
  EXPECT_TRUE(result.sent);  // it was delivered, just not answered
  EXPECT_EQ(result.reason, "no acknowledgement from controller");
  EXPECT_GE(elapsed, 1500ms);
  EXPECT_LT(elapsed, 4000ms);
  // Re-sent every kResendInterval while unanswered, always with the same id.
  const auto received = fake.received();
  ASSERT_GE(received.size(), 2u);
  for (const auto& c : received) EXPECT_EQ(c.command_id, result.command_id);
  EXPECT_EQ(static_cast<int>(received.size()), result.resends + 1);
}

TEST(MaoctlDds, NoServiceTimesOutUnsent) {
  CommandRequest request;
  request.service = "controller";
  request.kind = mao_msg_CMD_ENABLE;
  request.timeout = 700ms;

  const auto result = mao::maoctl::send_command(Connection{44, kTelescope}, request);

  EXPECT_EQ(result.outcome, CommandOutcome::kTimeout);
  EXPECT_FALSE(result.sent);
  EXPECT_EQ(result.reason, "no mao_operator_command reader of controller matched");
}

TEST(MaoctlDds, AckFromAnotherComponentDoesNotCount) {
  FakeComponent fake(45, "controller", FakeMode::kOtherComponent);
  CommandRequest request;
  request.service = "controller";
  request.kind = mao_msg_CMD_DISABLE;
  request.timeout = 1500ms;

  const auto result = mao::maoctl::send_command(Connection{45, kTelescope}, request);

  EXPECT_EQ(result.outcome, CommandOutcome::kTimeout);
  EXPECT_TRUE(result.acks.empty());
  EXPECT_GE(fake.received().size(), 1u);
}

TEST(MaoctlDds, StatusTableFromTheLatchedStatus) {
  // The status is written before maoctl's reader exists: transient-local
  // delivers it on match.
  FakeComponent fake(46, "controller", FakeMode::kComplete);

  const auto statuses = mao::maoctl::read_status(Connection{46, kTelescope}, 1500ms);

  ASSERT_EQ(statuses.size(), 1u);
  const auto& s = statuses[0];
  EXPECT_STREQ(s.service, "controller");
  EXPECT_EQ(s.state, mao_msg_STATE_ENABLED);
  EXPECT_EQ(s.deadline_misses, 3u);
  std::ostringstream table;
  mao::maoctl::print_status_table(table, statuses, s.source_time_ns + 2'500'000'000);
  const std::string text = table.str();
  EXPECT_NE(text.find("component"), std::string::npos) << text;
  EXPECT_NE(text.find("deadline_misses"), std::string::npos) << text;
  for (const char* cell : {"controller", "ENABLED", "enabled by operator", "yes", "1200", "1199",
                           "mode=closed_loop", "2.5"}) {
    EXPECT_NE(text.find(cell), std::string::npos) << cell << " missing in\n" << text;
  }
  // Another telescope's status is not shown.
  EXPECT_TRUE(mao::maoctl::read_status(Connection{46, "other-telescope"}, 500ms).empty());
}

TEST(MaoctlDds, CommandLineResetCompletes) {
  FakeComponent fake(47, "controller", FakeMode::kComplete);
  const char* argv[] = {"maoctl", "--domain", "47", "reset", "controller", "--timeout", "5"};
  std::ostringstream out, err;

  const int code = mao::maoctl::run_maoctl(7, argv, out, err);

  EXPECT_EQ(code, 0) << err.str();
  EXPECT_NE(out.str().find("controller: COMPLETED: done"), std::string::npos) << out.str();
  ASSERT_EQ(fake.received().size(), 1u);
  EXPECT_EQ(fake.received()[0].kind, mao_msg_CMD_RESET);
}

// Issue 9 item 6: maoctl wrote as soon as ANY reader of mao_operator_command
// had matched (mao-record's, mao-monitor's, another service's); a target
// whose reader matched later never got the command. Here an untagged reader
// (as mao-record has) is there from the start and the controller only
// appears 400 ms after maoctl starts: the command must still arrive.
TEST(MaoctlDds, WaitsForTheTargetsOwnReaderNotAnyReader) {
  dl::Participant bystander(81, kTelescope);
  dl::Reader<mao_msg_OperatorCommand> recorder_like(bystander);
  FakeComponent other(81, "actuator", FakeMode::kComplete);  // another service's tagged reader too
  CommandRequest request;
  request.service = "controller";
  request.kind = mao_msg_CMD_SET_DRY_RUN;
  request.values = {1.0};
  request.timeout = 6000ms;
  mao::maoctl::CommandResult result;
  std::thread maoctl([&] { result = mao::maoctl::send_command(Connection{81, kTelescope}, request); });
  std::this_thread::sleep_for(400ms);
  {
    FakeComponent target(81, "controller", FakeMode::kComplete);
    maoctl.join();
    ASSERT_FALSE(target.received().empty()) << result.reason;
    EXPECT_EQ(target.received()[0].command_id, result.command_id);
  }
  EXPECT_EQ(result.outcome, CommandOutcome::kCompleted) << result.reason;
  EXPECT_TRUE(other.received().empty());  // addressed to the controller only
}

// A command (or its ack) lost on the way is re-sent with the same id until
// answered: the fake drops the first copy of every command.
TEST(MaoctlDds, ResendsALostCommandWithTheSameIdUntilAnswered) {
  FakeComponent fake(82, "controller", FakeMode::kDropFirst);
  CommandRequest request;
  request.service = "controller";
  request.kind = mao_msg_CMD_RESET;
  request.timeout = 5000ms;
  std::vector<std::string> printed;

  const auto result = mao::maoctl::send_command(
      Connection{82, kTelescope}, request,
      [&](const mao_msg_OperatorAck& a) { printed.push_back(mao::maoctl::format_ack(a)); });

  EXPECT_EQ(result.outcome, CommandOutcome::kCompleted) << result.reason;
  EXPECT_GE(result.resends, 1);
  const auto received = fake.received();
  ASSERT_GE(received.size(), 2u);
  for (const auto& c : received) EXPECT_EQ(c.command_id, result.command_id);
  // Each answer printed once, however often the command was sent.
  ASSERT_EQ(printed.size(), 2u);
  EXPECT_EQ(printed[0], "controller: ACCEPTED");
  EXPECT_EQ(printed[1], "controller: COMPLETED: done");
}

// "*" waits for every component in mao_status (each its own reader).
TEST(MaoctlDds, EveryoneWaitsForEachComponentInTheStatus) {
  FakeComponent controller(83, "controller", FakeMode::kComplete);
  FakeComponent actuator(83, "actuator", FakeMode::kComplete);
  CommandRequest request;
  request.service = "*";
  request.kind = mao_msg_CMD_STATUS;
  request.timeout = 5000ms;

  const auto start = std::chrono::steady_clock::now();
  const auto result = mao::maoctl::send_command(Connection{83, kTelescope}, request);

  EXPECT_EQ(result.outcome, CommandOutcome::kCompleted) << result.reason;
  std::set<std::string> completed;
  for (const auto& a : result.acks) {
    if (a.result == mao_msg_ACK_COMPLETED) completed.insert(a.service);
  }
  EXPECT_EQ(completed, (std::set<std::string>{"actuator", "controller"}));
  EXPECT_LT(std::chrono::steady_clock::now() - start, 4500ms);  // done when both answered, not at the timeout
}

// A writer that vanishes without a SHUTDOWN status while maoctl reads (as
// after kill -9, once its lease ends; here its participant is deleted): the
// instance turns NOT_ALIVE and the row is LOST, not dropped.
TEST(MaoctlDds, AWriterGoneWhileReadingIsLost) {
  std::set<std::string> not_alive;
  std::vector<mao_msg_ComponentStatus> statuses;
  {
    auto fake = std::make_unique<FakeComponent>(80, "controller", FakeMode::kSilent);
    std::thread reader([&] { statuses = mao::maoctl::read_status(Connection{80, kTelescope}, 2500ms, &not_alive); });
    std::this_thread::sleep_for(1000ms);
    fake.reset();
    reader.join();
  }
  ASSERT_EQ(statuses.size(), 1u);
  EXPECT_EQ(not_alive, (std::set<std::string>{"controller"}));
  const auto rows = mao::maoctl::status_rows(statuses, not_alive, statuses[0].source_time_ns);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_TRUE(rows[0].lost);
  EXPECT_EQ(rows[0].lost_why, "its writer is gone (liveliness lost)");
  // A clean stop (SHUTDOWN) whose writer then goes is not LOST.
  auto stopped = statuses;
  stopped[0].state = mao_msg_STATE_SHUTDOWN;
  EXPECT_FALSE(mao::maoctl::status_rows(stopped, not_alive, stopped[0].source_time_ns)[0].lost);
}

// LOST (pure): a status older than 3 of its heartbeat periods, a writer gone
// (NOT_ALIVE), and a component only a live peer still names (lost=) are
// rows with state LOST; none is dropped.
TEST(MaoctlStatus, LostRowsAreShownNeverDropped) {
  const std::int64_t now = 1'000'000'000'000;
  auto status = [&](const char* component, double age_s, const char* detail) {
    mao_msg_ComponentStatus s{};
    set_name(s.telescope_id, kTelescope);
    set_name(s.service, component);
    s.source_time_ns = now - static_cast<std::int64_t>(age_s * 1e9);
    s.state = mao_msg_STATE_ENABLED;
    set_name(s.reason, "enabled by operator");
    set_name(s.detail, detail);
    set_name(s.host, "obs1");
    s.pid = 4242;
    return s;
  };
  // heartbeat 0.2 s: LOST after 0.6 s. 0.5 s old: live; 0.7 s: LOST.
  const std::vector<mao_msg_ComponentStatus> statuses = {
      status("actuator", 0.5, "holding=0 heartbeat_s=0.2 started_ns=5"),
      status("controller", 0.7, "mode=closed-loop heartbeat_s=0.2 started_ns=5"),
      status("homology", 0.1, "model=x heartbeat_s=0.2 started_ns=5 lost=sensor-bridge@obs2:77"),
      status("scenario-player", 0.1, "heartbeat_s=0.2 started_ns=5"),
  };

  const auto rows = mao::maoctl::status_rows(statuses, {"scenario-player"}, now);

  ASSERT_EQ(rows.size(), 5u);
  std::map<std::string, const mao::maoctl::StatusRow*> by_name;
  for (const auto& r : rows) by_name[r.status.service] = &r;
  EXPECT_FALSE(by_name.at("actuator")->lost);
  EXPECT_FALSE(by_name.at("homology")->lost);
  EXPECT_TRUE(by_name.at("controller")->lost);
  EXPECT_EQ(by_name.at("controller")->lost_why, "no status for 0.7 s (heartbeat 0.2 s)");
  EXPECT_TRUE(by_name.at("scenario-player")->lost);
  EXPECT_EQ(by_name.at("scenario-player")->lost_why, "its writer is gone (liveliness lost)");
  ASSERT_TRUE(by_name.at("sensor-bridge")->lost);
  EXPECT_TRUE(by_name.at("sensor-bridge")->from_peer);
  EXPECT_STREQ(by_name.at("sensor-bridge")->status.host, "obs2");
  EXPECT_EQ(by_name.at("sensor-bridge")->status.pid, 77);
  std::ostringstream table;
  mao::maoctl::print_status_table(table, rows, now);
  const std::string text = table.str();
  EXPECT_NE(text.find("controller       LOST"), std::string::npos) << text;
  EXPECT_NE(text.find("was ENABLED: enabled by operator"), std::string::npos) << text;
  EXPECT_NE(text.find("reported lost by homology (obs2:77)"), std::string::npos) << text;
  EXPECT_NE(text.find("host=obs1 pid=4242"), std::string::npos) << text;
}

// Issue 24 item 4: a crashed service's status writer is gone, so a fresh
// maoctl heard nothing of it, left it out and exited 0. An expected
// component with no status, not even a peer's lost=, is MISSING.
TEST(MaoctlStatus, AnExpectedComponentNotHeardIsMissingAndOneReportedLostIsNot) {
  const std::int64_t now = 1'000'000'000'000;
  mao_msg_ComponentStatus homology{};
  set_name(homology.telescope_id, kTelescope);
  set_name(homology.service, "homology");
  homology.source_time_ns = now - 100'000'000;
  homology.state = mao_msg_STATE_ENABLED;
  set_name(homology.detail, "heartbeat_s=0.2 started_ns=5 lost=sensor-bridge@obs2:77");
  const auto rows = mao::maoctl::status_rows({homology}, {}, now, mao::service::default_expected_components());
  // homology (live), sensor-bridge (LOST from the peer), and the three never
  // heard: actuator, controller, scenario-player.
  ASSERT_EQ(rows.size(), 5u);
  std::map<std::string, const mao::maoctl::StatusRow*> by_name;
  for (const auto& r : rows) by_name[r.status.service] = &r;
  for (const char* name : {"actuator", "controller", "scenario-player"}) {
    ASSERT_EQ(by_name.count(name), 1u) << name;
    EXPECT_TRUE(by_name.at(name)->missing) << name;
  }
  EXPECT_FALSE(by_name.at("sensor-bridge")->missing);
  EXPECT_TRUE(by_name.at("sensor-bridge")->lost);
  EXPECT_FALSE(by_name.at("homology")->missing);
  EXPECT_FALSE(by_name.at("homology")->lost);
  std::ostringstream table;
  mao::maoctl::print_status_table(table, rows, now);
  EXPECT_NE(table.str().find("controller       MISSING  expected, but no status heard"), std::string::npos)
      << table.str();
  // Nothing expected: only what is heard (the rows before issue 24).
  EXPECT_EQ(mao::maoctl::status_rows({homology}, {}, now, {}).size(), 2u);
}

TEST(ExpectedComponents, ParsedByNameSortedAndEveryBadEntryRefusedNamingIt) {
  using mao::service::parse_expected_components;
  EXPECT_EQ(parse_expected_components("homology,controller"), (std::vector<std::string>{"controller", "homology"}));
  EXPECT_TRUE(parse_expected_components("none").empty());
  const std::pair<const char*, const char*> bad[] = {
      {"", "has an empty entry"},
      {"controller,", "has an empty entry"},
      {"controller,,homology", "entry 2 '' is empty"},
      {"Controller", "entry 1 'Controller' has a character other than a-z, 0-9 or '-'"},
      {"-x", "entry 1 '-x' starts with '-'"},
      {"controller,controller", "entry 2 'controller' is given twice"},
      {"a23456789012345678901234567890123", "is longer than 31 characters"},
  };
  for (const auto& [list, why] : bad) {
    try {
      parse_expected_components(list);
      ADD_FAILURE() << "accepted '" << list << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << list << ": " << e.what();
      EXPECT_EQ(std::string(e.what()).rfind("--expect: ", 0), 0u) << e.what();
    }
  }
  EXPECT_EQ(mao::service::missing_components({"a", "b", "c"}, {"b"}), (std::vector<std::string>{"a", "c"}));
}

TEST(MonitorCore, AnExpectedComponentNeverHeardIsMissing) {
  mao::monitor::MonitorState sut(kTelescope, false);
  sut.expect({"controller", "homology"});
  const std::int64_t t0 = 1'000'000'000'000;
  mao_msg_ComponentStatus s{};
  set_name(s.telescope_id, kTelescope);
  set_name(s.service, "homology");
  s.source_time_ns = t0;
  s.state = mao_msg_STATE_ENABLED;
  set_name(s.detail, "heartbeat_s=0.5 started_ns=1");
  sut.on_status(s, t0);
  const auto report = sut.take_report(1.0, t0 + 100'000'000);
  ASSERT_EQ(report.components.size(), 2u);
  EXPECT_EQ(report.components[0].service, "homology");
  EXPECT_EQ(report.components[0].state, "ENABLED");
  EXPECT_EQ(report.components[1].service, "controller");
  EXPECT_EQ(report.components[1].state, "MISSING");
  EXPECT_TRUE(report.components[1].lost);
  std::ostringstream out;
  mao::monitor::print_report(out, report);
  EXPECT_NE(out.str().find("component controller: MISSING (expected, but no status heard from it) age - s"),
            std::string::npos)
      << out.str();
}

TEST(MaoctlCli, GainsSendKiKpAndKaOnlyWhenGivenInTheControllersAxisOrder) {
  // k_i, k_p (k_p = 0 allowed: the controller keeps its k_a), then k_a if
  // given; each per axis by name, sent in the order the controller's status
  // names its axes (X before Z here), whatever order they are typed in.
  FakeComponent fake(92, "controller", FakeMode::kComplete, 8000ms, "axes=X,Z radiators=c,t,r mode=closed_loop");
  const char* with_ka[] = {"maoctl", "--domain", "92", "gains", "controller", "--ki", "Z=1.5,X=1.6", "--kp", "X=0.3,Z=0",
                           "--ka", "Z=4,X=5", "--timeout", "5"};
  const char* without[] = {"maoctl", "--domain", "92", "gains", "controller", "--ki", "X=1.6,Z=1.5", "--kp", "Z=0,X=0.3",
                           "--timeout", "5"};
  std::ostringstream out, err;
  ASSERT_EQ(mao::maoctl::run_maoctl(13, with_ka, out, err), 0) << err.str();
  ASSERT_EQ(mao::maoctl::run_maoctl(11, without, out, err), 0) << err.str();
  EXPECT_NE(out.str().find("controller: --ki by its axes X,Z (from its status)"), std::string::npos) << out.str();
  const auto received = fake.received();
  ASSERT_GE(received.size(), 2u);
  EXPECT_EQ(received.front().kind, mao_msg_CMD_SET_GAINS);
  ASSERT_EQ(received.front().value_count, 6);
  const double expected[] = {1.6, 1.5, 0.3, 0.0, 5.0, 4.0};  // k_i X, Z; k_p X, Z; k_a X, Z
  for (int i = 0; i < 6; ++i) EXPECT_EQ(received.front().values[i], expected[i]) << i;
  EXPECT_EQ(received.back().value_count, 4);
}

TEST(MaoctlCli, EplOffsetIsSentInTheControllersRadiatorOrder) {
  FakeComponent fake(94, "controller", FakeMode::kComplete, 8000ms, "axes=Z,X radiators=c,t,r mode=closed_loop");
  const char* argv[] = {"maoctl", "--domain", "94", "epl-offset", "controller", "r=3e-4,c=1e-4,t=2e-4", "--timeout", "5"};
  std::ostringstream out, err;
  ASSERT_EQ(mao::maoctl::run_maoctl(8, argv, out, err), 0) << err.str();
  const auto received = fake.received();
  ASSERT_FALSE(received.empty());
  ASSERT_EQ(received[0].value_count, 3);
  EXPECT_EQ(received[0].values[0], 1e-4);
  EXPECT_EQ(received[0].values[1], 2e-4);
  EXPECT_EQ(received[0].values[2], 3e-4);
  // A radiator the controller does not have, or one left out: refused by name, nothing sent.
  const char* unknown[] = {"maoctl", "--domain", "94", "epl-offset", "controller", "c=0,t=0,r=0,q=0", "--timeout", "5"};
  const char* missing[] = {"maoctl", "--domain", "94", "epl-offset", "controller", "c=0,r=0", "--timeout", "5"};
  std::ostringstream out2, err2;
  EXPECT_EQ(mao::maoctl::run_maoctl(8, unknown, out2, err2), 2);
  EXPECT_NE(err2.str().find("offsets: unknown radiator \"q\": the controller's radiators are c, t, r"),
            std::string::npos)
      << err2.str();
  EXPECT_EQ(mao::maoctl::run_maoctl(8, missing, out2, err2), 2);
  EXPECT_NE(err2.str().find("offsets: radiator t missing"), std::string::npos) << err2.str();
  EXPECT_EQ(fake.received().size(), received.size());
}

TEST(MaoctlCli, ConfirmOffsetsSendsOneValuePerAxisInMetresInTheActuatorsOrder) {
  // The actuator's status names its axes X, Z here: the values go in that order.
  FakeComponent fake(91, "actuator", FakeMode::kComplete, 8000ms, "axes=X,Z step_max_m=0.000375,0.0003 cosmos=connected");
  const char* argv[] = {"maoctl", "--domain", "91", "confirm-offsets", "actuator", "--offsets", "Z=-0.0003,X=0.00375",
                        "--timeout", "5"};
  std::ostringstream out, err;

  const int rc = mao::maoctl::run_maoctl(9, argv, out, err);

  EXPECT_EQ(rc, 0) << err.str();
  const auto received = fake.received();
  ASSERT_FALSE(received.empty());
  EXPECT_EQ(received[0].kind, mao_msg_CMD_CONFIRM_OFFSETS);
  ASSERT_EQ(received[0].value_count, 2);  // no force flag
  EXPECT_EQ(received[0].values[0], 0.00375);
  EXPECT_EQ(received[0].values[1], -0.0003);
  // No mao_state from this actuator: nothing to compare, said so.
  EXPECT_NE(out.str().find("X: 3.7500 mm (0.00375 m); held: unknown (no state from the actuator)"), std::string::npos)
      << out.str();
}

TEST(MaoctlCli, ArgumentErrorsExit2NamingTheArgument) {
  struct Case {
    std::vector<const char*> args;
    const char* expected;  // in the message
  };
  const Case cases[] = {
      {{"maoctl"}, "subcommand"},
      {{"maoctl", "enable"}, "component"},
      {{"maoctl", "gains", "controller", "--ki", "Z=0.5,X=x", "--kp", "Z=1,X=1"}, "--ki: \"X=x\": \"x\" is not a number"},
      {{"maoctl", "gains", "controller", "--ki", "0.5,0.5", "--kp", "Z=1,X=1"}, "--ki: \"0.5\" has no name"},
      {{"maoctl", "gains", "controller", "--ki", "Z=0.5,X=0.5", "--kp", "Z=1,Z=1"}, "--kp: Z is given twice"},
      {{"maoctl", "gains", "controller", "--ki", "Z=-0.5,X=0.5", "--kp", "Z=1,X=1"}, "--ki"},
      {{"maoctl", "gains", "controller", "--ki", "Z=0.5,X=0.5", "--kp", "Z=-1,X=1"}, "--kp"},
      {{"maoctl", "gains", "controller", "--ki", "Z=0.5,X=0.5", "--kp", "Z=1,X=1", "--ka", "3"}, "--ka: \"3\" has no name"},
      {{"maoctl", "gains", "controller", "--ki", "Z=0.5,X=0.5", "--kp", "Z=1,X=1", "--ka", "Z=3,X=nan"}, "--ka"},
      {{"maoctl", "gains", "*", "--ki", "Z=0.5,X=0.5", "--kp", "Z=1,X=1"}, "not \"*\""},
      {{"maoctl", "dry-run", "controller", "maybe"}, "mode"},
      {{"maoctl", "enable", "controller", "--timeout", "-1"}, "--timeout"},
      {{"maoctl", "--domain", "x", "status"}, "--domain"},
      {{"maoctl", "status", "--wait", "soon"}, "--wait"},
      {{"maoctl", "epl-offset", "controller", "0.001,0.002"}, "offsets: \"0.001\" has no name"},
      {{"maoctl", "epl-offset", "controller", "c=0.001,t=nan"}, "offsets: \"t=nan\": the value must be finite"},
      {{"maoctl", "confirm-offsets", "actuator"}, "--offsets"},
      {{"maoctl", "confirm-offsets", "actuator", "--offsets", "0.00375,-0.0003"},
       "--offsets: \"0.00375\" has no name: values are never taken by position"},
      {{"maoctl", "confirm-offsets", "actuator", "--offsets", "Z=0.001,X=inf"}, "--offsets"},
      {{"maoctl", "confirm-offsets", "actuator", "--offsets", "Z=0.001,X="}, "--offsets"},
      {{"maoctl", "confirm-offsets", "actuator", "--offsets", "=0.001"}, "--offsets: \"=0.001\" has no name"},
  };
  for (const auto& c : cases) {
    std::ostringstream out, err;
    const int code =
        mao::maoctl::run_maoctl(static_cast<int>(c.args.size()), c.args.data(), out, err);
    EXPECT_EQ(code, 2) << c.expected << ": " << err.str();
    EXPECT_NE(err.str().find(c.expected), std::string::npos) << err.str();
  }
}

// ---------------------------------------------------------------------------
// The recorder's join (no DDS).

mao_msg_EplMeasurement epl_sample(std::uint64_t sequence, std::int64_t time_ns, double scale) {
  mao_msg_EplMeasurement s{};
  set_name(s.telescope_id, kTelescope);
  s.sequence_number = sequence;
  s.source_time_ns = time_ns;
  s.integration_s = 0.5;
  s.radiator_count = 3;
  for (int i = 0; i < 3; ++i) {
    s.epl_m[i] = scale * (i + 1);
    s.valid[i] = true;
  }
  set_name(s.source, "simulated");
  return s;
}

mao_msg_ControllerTelemetry telemetry_sample(std::uint64_t epl_sequence, double scale) {
  mao_msg_ControllerTelemetry s{};
  set_name(s.telescope_id, kTelescope);
  s.sequence_number = epl_sequence + 1000;
  s.epl_sequence = epl_sequence;
  s.mode = mao_msg_MODE_CLOSED_LOOP;
  s.interval_s = 0.5;
  s.radiator_count = 3;
  s.axis_count = 2;
  for (int i = 0; i < 3; ++i) {
    s.g_m[i] = scale * 0.1 * (i + 1);
    s.q_hat_m[i] = scale * 0.9 * (i + 1);
  }
  for (int j = 0; j < 2; ++j) {
    s.xi_hat_m[j] = scale * (10 + j);
    s.v_m_times_s[j] = scale * (20 + j);
    s.u_tilde_m[j] = scale * (30 + j);
    s.u_m[j] = scale * (40 + j);
  }
  return s;
}

mao_msg_Disturbance disturbance_sample(std::uint64_t sequence, std::int64_t time_ns, double scale) {
  mao_msg_Disturbance s{};
  set_name(s.telescope_id, kTelescope);
  s.sequence_number = sequence;
  s.source_time_ns = time_ns;
  s.radiator_count = 3;
  for (int i = 0; i < 3; ++i) s.w_m[i] = scale * (i + 1);
  return s;
}

mao_msg_SubreflectorState state_sample(std::uint64_t sequence, double p1, double p2) {
  mao_msg_SubreflectorState s{};
  set_name(s.telescope_id, kTelescope);
  s.sequence_number = sequence;
  s.axis_count = 2;
  s.p_m[0] = p1;
  s.p_m[1] = p2;
  return s;
}

TEST(RunJoiner, JoinsEplTelemetryDisturbanceAndStateInEitherOrder) {
  std::vector<mao::record::RunRow> rows;
  mao::record::RunJoiner sut(kTelescope, [&](const auto& r) { rows.push_back(r); }, 4);
  const std::int64_t t0 = 1'700'000'000'000'000'000;

  sut.on_disturbance(disturbance_sample(1, t0 - 100, 0.1));
  sut.on_disturbance(disturbance_sample(2, t0 + 250'000'000, 0.2));
  sut.on_state(state_sample(1, 0.01, 0.02));
  sut.on_epl(epl_sample(10, t0, 1e-3));
  sut.on_telemetry(telemetry_sample(10, 1.0));             // EPL first
  sut.on_telemetry(telemetry_sample(11, 2.0));             // telemetry first
  sut.on_state(state_sample(2, 0.03, 0.04));
  sut.on_epl(epl_sample(11, t0 + 500'000'000, 2e-3));

  ASSERT_EQ(rows.size(), 2u);
  const auto& a = rows[0];
  EXPECT_DOUBLE_EQ(a.t_s, 0.0);
  EXPECT_EQ(a.w, (std::vector<double>{0.1, 0.2, 0.30000000000000004}));  // disturbance 1 (0.1*3)
  EXPECT_EQ(a.y, (std::vector<double>{1e-3 * 1, 1e-3 * 2, 1e-3 * 3}));  // as published
  EXPECT_EQ(a.xi, (std::vector<double>{10, 11}));
  EXPECT_EQ(a.u, (std::vector<double>{40, 41}));
  EXPECT_EQ(a.p, (std::vector<double>{0.01, 0.02}));  // the state then
  const auto& b = rows[1];
  EXPECT_DOUBLE_EQ(b.t_s, 0.5);
  EXPECT_EQ(b.w, (std::vector<double>{0.2, 0.4, 0.6000000000000001}));  // disturbance 2: at 0.25 s <= 0.5 s
  EXPECT_EQ(b.v, (std::vector<double>{40, 42}));
  EXPECT_EQ(b.ut, (std::vector<double>{60, 62}));
  EXPECT_EQ(b.p, (std::vector<double>{0.03, 0.04}));
  EXPECT_EQ(sut.radiators(), 3u);
  EXPECT_EQ(sut.axes(), 2u);
}

TEST(RunJoiner, UnknownDisturbanceAndStateAreNaNAndUnmatchedAreDroppedAndCounted) {
  std::vector<mao::record::RunRow> rows;
  mao::record::RunJoiner sut(kTelescope, [&](const auto& r) { rows.push_back(r); }, 3);
  const std::int64_t t0 = 1'000'000'000;
  sut.on_disturbance(disturbance_sample(1, t0 + 10, 0.1));  // after every EPL time: not used

  for (std::uint64_t k = 0; k < 5; ++k) sut.on_epl(epl_sample(k, t0 + static_cast<std::int64_t>(k), 1.0));
  // 5 EPL pending, room for 3: 0 and 1 dropped.
  EXPECT_EQ(sut.unmatched_epl(), 2u);
  sut.on_telemetry(telemetry_sample(0, 1.0));  // its EPL was dropped: waits
  sut.on_telemetry(telemetry_sample(2, 1.0));
  mao_msg_ControllerTelemetry other = telemetry_sample(3, 1.0);
  set_name(other.telescope_id, "another");
  sut.on_telemetry(other);  // another telescope: ignored
  auto wrong_shape = telemetry_sample(4, 1.0);
  wrong_shape.axis_count = 3;
  sut.on_telemetry(wrong_shape);
  sut.finish();

  ASSERT_EQ(rows.size(), 1u);
  EXPECT_DOUBLE_EQ(rows[0].t_s, 2e-9);
  for (double w : rows[0].w) EXPECT_TRUE(std::isnan(w));
  for (double p : rows[0].p) EXPECT_TRUE(std::isnan(p));
  EXPECT_EQ(sut.shape_mismatches(), 1u);
  EXPECT_EQ(sut.unmatched_epl(), 3u);        // 0, 1, and 3 (its telemetry was another telescope's)
  EXPECT_EQ(sut.unmatched_telemetry(), 1u);  // 0
}

TEST(RecordCsv, NumbersAndTextFields) {
  std::string line;
  mao::report::append_number(line, 0.1);
  line += '|';
  mao::report::append_number(line, -0.0);
  line += '|';
  mao::report::append_number(line, 1e-7);
  line += '|';
  mao::report::append_number(line, std::nan(""));
  line += '|';
  mao::report::append_text(line, "a=1, b=\"x\"");
  EXPECT_EQ(line, "0.1|0|1e-07|nan|\"a=1, b=\"\"x\"\"\"");
}

// ---------------------------------------------------------------------------
// The recorder over DDS.

struct Publisher {
  explicit Publisher(dds_domainid_t domain)
      : participant(domain, kTelescope),
        epl(participant),
        telemetry(participant),
        state(participant),
        disturbance(participant) {}

  bool matched() {
    return wait_matched(epl.get(), 5000ms) && wait_matched(telemetry.get(), 5000ms) &&
           wait_matched(state.get(), 5000ms) && wait_matched(disturbance.get(), 5000ms);
  }

  // Disturbances at t0, t0 + 0.5 s, t0 + 0.7 s; EPL 10, 11, 12 at t0, +0.5 s, +1 s;
  // telemetry for 10 and 11 (and an orphan, 99); the state changes between them.
  void publish_run(std::int64_t t0) {
    ASSERT_EQ(disturbance.write(disturbance_sample(1, t0, 0.1)), DDS_RETCODE_OK);
    ASSERT_EQ(disturbance.write(disturbance_sample(2, t0 + 500'000'000, 0.2)), DDS_RETCODE_OK);
    ASSERT_EQ(disturbance.write(disturbance_sample(3, t0 + 700'000'000, 0.3)), DDS_RETCODE_OK);
    ASSERT_EQ(state.write(state_sample(1, 0.01, 0.02)), DDS_RETCODE_OK);
    ASSERT_EQ(epl.write(epl_sample(10, t0, 1e-3)), DDS_RETCODE_OK);
    ASSERT_EQ(epl.write(epl_sample(11, t0 + 500'000'000, 2e-3)), DDS_RETCODE_OK);
    ASSERT_EQ(epl.write(epl_sample(12, t0 + 1'000'000'000, 3e-3)), DDS_RETCODE_OK);
    std::this_thread::sleep_for(50ms);  // topics are independent: keep the order of arrival
    ASSERT_EQ(telemetry.write(telemetry_sample(10, 1.0)), DDS_RETCODE_OK);
    std::this_thread::sleep_for(50ms);
    ASSERT_EQ(state.write(state_sample(2, 0.03, 0.04)), DDS_RETCODE_OK);
    std::this_thread::sleep_for(50ms);
    ASSERT_EQ(telemetry.write(telemetry_sample(11, 2.0)), DDS_RETCODE_OK);
    ASSERT_EQ(telemetry.write(telemetry_sample(99, 1.0)), DDS_RETCODE_OK);
    std::this_thread::sleep_for(300ms);  // let the recorder's loop take them
  }

  dl::Participant participant;
  dl::Writer<mao_msg_EplMeasurement> epl;
  dl::Writer<mao_msg_ControllerTelemetry> telemetry;
  dl::Writer<mao_msg_SubreflectorState> state;
  dl::Writer<mao_msg_Disturbance> disturbance;
};

void expect_run_csv(const fs::path& dir) {
  const auto lines = read_lines(dir / "run.csv");
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], mao::report::run_csv_header(3, 2));
  // t, w1..3, y1..3, g1..3, q1..3, xi1..2, v1..2, ut1..2, u1..2, p1..2
  const std::vector<double> row10 = {0.0,  0.1,  0.2,  0.30000000000000004, 0.001, 0.002, 0.003,
                                     0.1,  0.2,  0.30000000000000004, 0.9, 1.8, 2.7,
                                     10,   11,   20,   21, 30, 31, 40, 41, 0.01, 0.02};
  const std::vector<double> row11 = {0.5,  0.2,  0.4,  0.6000000000000001, 0.002, 0.004, 0.006,
                                     0.2,  0.4,  0.6000000000000001, 1.8, 3.6, 5.4,
                                     20,   22,   40,   42, 60, 62, 80, 82, 0.03, 0.04};
  const auto a = numbers(lines[1]);
  const auto b = numbers(lines[2]);
  ASSERT_EQ(a.size(), row10.size()) << lines[1];
  ASSERT_EQ(b.size(), row11.size()) << lines[2];
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(a[i], row10[i], 1e-15) << "row 1, column " << i + 1 << ": " << lines[1];
    EXPECT_NEAR(b[i], row11[i], 1e-15) << "row 2, column " << i + 1 << ": " << lines[2];
  }
}

TEST(RecorderDds, JoinsPublishedSamplesIntoRunCsvAndWritesEveryTopic) {
  const fs::path dir = fresh_dir("recorder");
  mao::record::RecordOptions options;
  options.domain_id = 48;
  options.telescope_id = kTelescope;
  options.out_dir = dir;
  options.duration_s = 8.0;  // watchdog
  std::ostringstream log;
  mao::record::Recorder sut(options, log);
  std::thread runner([&] { sut.run(); });
  Publisher publisher(48);

  const bool matched = publisher.matched();
  if (matched) publisher.publish_run(now_ns());
  sut.stop();
  runner.join();
  const auto counts = sut.finish();

  ASSERT_TRUE(matched) << "the recorder's readers did not match within 5 s";
  EXPECT_EQ(counts.samples[0], 3u);  // mao_epl
  EXPECT_EQ(counts.samples[3], 3u);  // mao_disturbance
  EXPECT_EQ(counts.samples[5], 2u);  // mao_state
  EXPECT_EQ(counts.samples[6], 3u);  // mao_telemetry
  EXPECT_EQ(counts.rows, 2u);
  EXPECT_EQ(counts.unmatched_epl, 1u);        // 12
  EXPECT_EQ(counts.unmatched_telemetry, 1u);  // 99
  expect_run_csv(dir);
  const auto epl = read_lines(dir / "mao_epl.csv");
  ASSERT_EQ(epl.size(), 4u);
  EXPECT_EQ(epl[0],
            "receive_time_ns,telescope_id,sequence_number,source_time_ns,integration_s,radiator_count,"
            "epl_m1,epl_m2,epl_m3,valid1,valid2,valid3,quality1,quality2,quality3,source,writer_incarnation");
  EXPECT_NE(epl[1].find(",nobeyama45m,10,"), std::string::npos) << epl[1];
  EXPECT_NE(epl[1].find(",0.001,0.002,0.003,1,1,1,0,0,0,simulated"), std::string::npos) << epl[1];
  const auto telemetry = read_lines(dir / "mao_telemetry.csv");
  ASSERT_EQ(telemetry.size(), 4u);
  EXPECT_NE(telemetry[0].find("mode,interval_s"), std::string::npos);
  EXPECT_NE(telemetry[1].find(",CLOSED_LOOP,"), std::string::npos) << telemetry[1];
  fs::remove_all(dir);
}

TEST(RecorderDds, CommandLineRecordsAndPlots) {
  const fs::path dir = fresh_dir("record-cli");
  const std::string out_arg = dir.string();
  const char* argv[] = {"mao-record", "--domain", "49", "--out", out_arg.c_str(), "--duration", "3",
                        "--plot"};
  std::ostringstream out, err;
  int code = -1;
  std::thread runner([&] { code = mao::record::run_mao_record(8, argv, out, err); });
  {
    Publisher publisher(49);
    if (publisher.matched()) publisher.publish_run(now_ns());
  }
  runner.join();

  if (!mao::report::gnuplot_available()) GTEST_SKIP() << "gnuplot not installed";
  EXPECT_EQ(code, 0) << err.str();
  EXPECT_NE(out.str().find("units: SI metres"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("mao_epl: 3"), std::string::npos) << out.str();
  expect_run_csv(dir);
  EXPECT_TRUE(fs::exists(dir / "run.gp"));
  ASSERT_TRUE(fs::exists(dir / "run.png"));
  std::ifstream png(dir / "run.png", std::ios::binary);
  char signature[8] = {};
  png.read(signature, 8);
  EXPECT_EQ(std::string(signature + 1, 3), "PNG");
  fs::remove_all(dir);
}

TEST(RecordCli, MissingOutIsAnArgumentError) {
  const char* argv[] = {"mao-record", "--duration", "1"};
  std::ostringstream out, err;
  EXPECT_EQ(mao::record::run_mao_record(3, argv, out, err), 2);
  EXPECT_NE(err.str().find("--out"), std::string::npos) << err.str();
}

// ---------------------------------------------------------------------------
// The monitor's bookkeeping (no DDS).

TEST(MonitorCore, PercentilesInterpolateLikeNumpy) {
  std::vector<double> one_to_hundred;
  for (int i = 100; i >= 1; --i) one_to_hundred.push_back(i);  // any order
  // numpy.percentile(range(1, 101), [50, 99]) = [50.5, 99.01]
  EXPECT_NEAR(mao::monitor::percentile(one_to_hundred, 50), 50.5, 1e-12);
  EXPECT_NEAR(mao::monitor::percentile(one_to_hundred, 99), 99.01, 1e-12);
  // rank 0.99 * 3 = 2.97 between 3 and 4: 3.97
  EXPECT_NEAR(mao::monitor::percentile({4, 1, 3, 2}, 99), 3.97, 1e-12);
  EXPECT_EQ(mao::monitor::percentile({7}, 50), 7);
  EXPECT_TRUE(std::isnan(mao::monitor::percentile({}, 50)));
  const auto s = mao::monitor::summarize_latencies({0.004, 0.001, 0.003, 0.002});
  EXPECT_EQ(s.count, 4u);
  EXPECT_NEAR(s.p50_s, 0.0025, 1e-15);
  EXPECT_NEAR(s.max_s, 0.004, 1e-15);
  EXPECT_DOUBLE_EQ(mao::monitor::rate_hz(100, 2.0), 50.0);
  EXPECT_DOUBLE_EQ(mao::monitor::rate_hz(5, 0.0), 0.0);
}

// A synthetic loop for MonitorState: EPL samples k = 1..count every 20 ms
// from t0, each one's telemetry received telemetry_delay_ns after it, its
// command applied applied_after_ns(k) after it, each state seen
// state_repeats times (10 ms apart).
template <class AppliedAfter>
void feed_loop(mao::monitor::MonitorState& sut, std::int64_t t0, std::uint64_t count, std::int64_t telemetry_delay_ns,
               AppliedAfter applied_after_ns, int state_repeats) {
  for (std::uint64_t k = 1; k <= count; ++k) {
    const std::int64_t epl_time = t0 + static_cast<std::int64_t>(k) * 20'000'000;
    sut.on_epl(epl_sample(k, epl_time, 1e-3), epl_time);
    auto telemetry = telemetry_sample(k, 1.0);
    telemetry.source_time_ns = epl_time;
    sut.on_telemetry(telemetry, epl_time + telemetry_delay_ns);
    auto state = state_sample(k, 0.0, 0.0);
    state.command_sequence = k;
    state.epl_sequence = k;
    state.command_applied_time_ns = epl_time + applied_after_ns(k);
    for (int r = 0; r < state_repeats; ++r) sut.on_state(state, epl_time + r * 10'000'000);
  }
}

TEST(MonitorCore, EndToEndLatencyRateAndDeadlineMissesFromSyntheticSamples) {
  mao::monitor::MonitorState sut(kTelescope, true);
  const std::int64_t t0 = 1'700'000'000'000'000'000;
  // 100 EPL samples every 20 ms; command k applied k ms after its EPL sample;
  // each state is seen twice (the drive repeats its last command).
  feed_loop(sut, t0, 100, 2'000'000, [](std::uint64_t k) { return static_cast<std::int64_t>(k) * 1'000'000; }, 2);
  auto orphan = state_sample(101, 0, 0);
  orphan.command_sequence = 101;
  orphan.epl_sequence = 5000;  // never seen
  sut.on_state(orphan, t0);
  sut.on_deadline_missed(mao::monitor::TopicId::kEpl, 5);

  const auto r = sut.take_report(2.0, t0);

  const auto& epl = r.topics[static_cast<std::size_t>(mao::monitor::TopicId::kEpl)];
  EXPECT_EQ(epl.samples, 100u);
  EXPECT_DOUBLE_EQ(epl.rate_hz, 50.0);
  ASSERT_TRUE(epl.deadline_misses.has_value());
  EXPECT_EQ(*epl.deadline_misses, 5u);
  EXPECT_NE(epl.latest.find("seq 100"), std::string::npos) << epl.latest;
  const auto& state = r.topics[static_cast<std::size_t>(mao::monitor::TopicId::kState)];
  EXPECT_EQ(state.samples, 201u);
  EXPECT_DOUBLE_EQ(state.rate_hz, 100.5);
  // Latencies 1..100 ms, each once; percentiles from the recorder's
  // histogram, within its stated relative error 1/128; the max exact.
  EXPECT_EQ(r.epl_to_drive.count, 100u);
  EXPECT_NEAR(r.epl_to_drive.p50_s, 0.0505, 0.0505 / 128);
  EXPECT_NEAR(r.epl_to_drive.p99_s, 0.09901, 0.09901 / 128);
  EXPECT_NEAR(r.epl_to_drive.max_s, 0.100, 1e-12);
  EXPECT_EQ(r.unmatched_states, 1u);
  EXPECT_EQ(r.epl_to_telemetry.count, 100u);
  EXPECT_NEAR(r.epl_to_telemetry.p50_s, 0.002, 1e-12);
  EXPECT_NEAR(r.epl_to_telemetry.max_s, 0.002, 1e-12);

  // The next interval starts from zero; deadline misses are the increase.
  sut.on_deadline_missed(mao::monitor::TopicId::kEpl, 7);
  const auto next = sut.take_report(1.0, t0);
  EXPECT_EQ(next.topics[0].samples, 0u);
  EXPECT_EQ(next.topics[0].total, 100u);
  EXPECT_EQ(*next.topics[0].deadline_misses, 2u);
  EXPECT_EQ(next.epl_to_drive.count, 0u);
  EXPECT_TRUE(std::isnan(next.epl_to_drive.p50_s));
  std::ostringstream printed;
  mao::monitor::print_report(printed, next);
  EXPECT_NE(printed.str().find("mao_epl"), std::string::npos) << printed.str();
}

// mao-monitor (pure): a component silent for more than 3 of its heartbeat
// periods is LOST, with how long and what it was; one named lost= by a live
// component and never heard here is shown too. Issue 9 item 7: a killed
// controller was shown ENABLED with a growing age.
TEST(MonitorCore, SilentComponentIsLostAndAPeersLostOneIsShown) {
  mao::monitor::MonitorState sut(kTelescope, false);
  const std::int64_t t0 = 1'000'000'000'000;
  auto status = [&](const char* component, const char* detail) {
    mao_msg_ComponentStatus s{};
    set_name(s.telescope_id, kTelescope);
    set_name(s.service, component);
    s.source_time_ns = t0;
    s.state = mao_msg_STATE_ENABLED;
    set_name(s.reason, "enabled by operator");
    set_name(s.detail, detail);
    return s;
  };
  sut.on_status(status("controller", "heartbeat_s=0.5 started_ns=1"), t0);
  auto homology = status("homology", "heartbeat_s=0.5 started_ns=1 lost=sensor-bridge@obs2:77");
  homology.source_time_ns = t0 + 1'700'000'000;
  sut.on_status(homology, t0 + 1'700'000'000);

  // 1.4 s after the controller's last status: 1.4 < 3 x 0.5, still ENABLED.
  auto early = sut.take_report(1.0, t0 + 1'400'000'000);
  ASSERT_GE(early.components.size(), 2u);
  EXPECT_EQ(early.components[0].service, "controller");
  EXPECT_EQ(early.components[0].state, "ENABLED");
  // 1.8 s: LOST, never dropped.
  const auto late = sut.take_report(1.0, t0 + 1'800'000'000);
  ASSERT_EQ(late.components.size(), 3u);
  EXPECT_EQ(late.components[0].state, "LOST");
  EXPECT_EQ(late.components[0].reason, "no status for 1.8 s (heartbeat 0.5 s); was ENABLED: enabled by operator");
  EXPECT_EQ(late.components[1].service, "homology");
  EXPECT_EQ(late.components[1].state, "ENABLED");
  EXPECT_EQ(late.components[2].service, "sensor-bridge");
  EXPECT_EQ(late.components[2].state, "LOST");
  std::ostringstream printed;
  mao::monitor::print_report(printed, late);
  EXPECT_NE(printed.str().find("component controller: LOST (no status for 1.8 s"), std::string::npos) << printed.str();
  EXPECT_NE(printed.str().find("component sensor-bridge: LOST (reported lost by homology (sensor-bridge@obs2:77)) age - s"),
            std::string::npos)
      << printed.str();
}

// Clock offset detection: the namespaces of the several-hosts test share one
// clock, so the offset is injected here. Telemetry stamped 50 ms after it is
// received (the controller's host clock ahead) and commands applied 3 s after
// their EPL sample (the actuator's clock ahead) are impossible figures.
TEST(MonitorCore, AnImpossibleLatencyIsReportedAsAClockOffsetNotPrinted) {
  mao::monitor::MonitorState sut(kTelescope, false);
  const std::int64_t t0 = 1'700'000'000'000'000'000;
  // Telemetry: 0.1 ms latency, the receiver 50 ms behind; commands: 0.2 ms,
  // the actuator's clock 3 s ahead.
  feed_loop(sut, t0, 20, 100'000 - 50'000'000, [](std::uint64_t) { return std::int64_t{3'000'200'000}; }, 1);
  std::ostringstream printed;
  mao::monitor::print_report(printed, sut.take_report(1.0, t0));
  const std::string out = printed.str();
  EXPECT_NE(out.find("latency epl->drive (command applied): n 20 clock offset suspected: max 3.000 s beyond the 1.000 s bound\n"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("latency epl->telemetry (received here): n 20 clock offset suspected: 20 of 20 negative (min -49.900 ms)\n"),
            std::string::npos)
      << out;
  EXPECT_EQ(out.find("p50"), std::string::npos) << "no impossible figure printed: " << out;
}

// The same through DDS: a real writer whose timestamps run 300 ms ahead of
// this host's clock, and the monitor reading it (loopback, domain 123).
TEST(MonitorDds, AWriterWhoseClockRunsAheadIsReportedAsAClockOffset) {
  mao::monitor::MonitorOptions options;
  options.domain_id = 123;
  options.telescope_id = kTelescope;
  options.interval_s = 1.0;
  options.duration_s = 4.5;  // reports each second while the writer writes for 3 s after matching
  std::ostringstream out;
  mao::monitor::Monitor sut(options, out);
  std::thread runner([&] { sut.run(); });
  Publisher publisher(123);
  const bool matched = wait_matched(publisher.telemetry.get(), 3000ms);
  for (std::uint64_t k = 1; matched && k <= 150; ++k) {
    auto s = telemetry_sample(k, 1.0);
    s.source_time_ns = now_ns() + 300'000'000;
    ASSERT_EQ(publisher.telemetry.write(s), DDS_RETCODE_OK);
    std::this_thread::sleep_for(20ms);
  }
  runner.join();
  ASSERT_TRUE(matched) << "the monitor's telemetry reader did not match within 5 s";
  EXPECT_NE(out.str().find("latency epl->telemetry (received here): n "), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("clock offset suspected: "), std::string::npos) << out.str();
  EXPECT_NE(out.str().find(" negative (min -"), std::string::npos) << out.str();
}

TEST(MonitorDds, OneReportShowsTheComponentsStatus) {
  FakeComponent fake(50, "actuator", FakeMode::kSilent);
  mao::monitor::MonitorOptions options;
  options.domain_id = 50;
  options.interval_s = 1.0;
  options.once = true;
  options.duration_s = 5.0;  // watchdog
  std::ostringstream out;
  mao::monitor::Monitor sut(options, out);

  sut.run();

  EXPECT_NE(out.str().find("component actuator: ENABLED INPUT-LATE (enabled by operator)"),
            std::string::npos)
      << out.str();
  EXPECT_NE(out.str().find("mao_status"), std::string::npos);
}

}  // namespace
