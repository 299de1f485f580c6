// A second DDS vendor against the running loop (issue 12): Fast DDS 2.9 with
// types fastddsgen generated from idl/mao.idl, on the loopback profile
// deploy/fastdds-loopback.xml, domain 141.
//  - A Fast DDS reader of every mao topic while the loop runs at 100 Hz:
//    every sample it decoded equals, field by field, mao-record's row of the
//    same topic with the same sequence number (status: service and sequence
//    number; operator traffic: command id), numbers exactly (both sides print
//    shortest round-trip doubles), enums by their names.
//  - A Fast DDS writer sends CMD_DISABLE to the controller: the controller
//    acknowledges it COMPLETED (seen by the Fast DDS peer, which exits 0) and
//    its status (seen by a Cyclone reader) turns STANDBY.
//  - Loopback only: while both Fast DDS processes run, every UDP socket they
//    hold (ss -uanp) is bound to 127.0.0.1, and none joined a multicast group.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dds_layer/names.hpp"
#include "service_process.hpp"
#include "test_bus.hpp"

namespace mao::testing {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr int kDomain = 141;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out(1);
  for (char c : line) {
    if (c == sep) {
      out.emplace_back();
    } else {
      out.back().push_back(c);
    }
  }
  return out;
}

// One CSV line of mao-record (text fields quoted when they hold , " or a newline).
std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        out.back().push_back('"');
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        out.back().push_back(c);
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back().push_back(c);
    }
  }
  return out;
}

using Row = std::map<std::string, std::string>;

// The key that pairs a sample of `topic` in both outputs.
std::string key_of(const std::string& topic, const Row& r) {
  auto at = [&](const char* f) {
    const auto it = r.find(f);
    return it == r.end() ? std::string("?") : it->second;
  };
  if (topic == "mao_status") return at("service") + "#" + at("sequence_number");
  if (topic == "mao_operator_command") return at("service") + "#" + at("command_id");
  if (topic == "mao_operator_ack") return at("service") + "#" + at("command_id") + "#" + at("result");
  return at("sequence_number");
}

// mao-record's rows of one topic, by key.
std::map<std::string, Row> record_rows(const fs::path& csv, const std::string& topic) {
  std::map<std::string, Row> rows;
  std::ifstream in(csv);
  std::string line;
  if (!std::getline(in, line)) return rows;
  const auto header = csv_fields(line);
  while (std::getline(in, line)) {
    const auto f = csv_fields(line);
    Row r;
    for (std::size_t i = 0; i < header.size() && i < f.size(); ++i) r[header[i]] = f[i];
    rows[key_of(topic, r)] = r;
  }
  return rows;
}

// mao-record writes enums by name; the Fast DDS peer by number (turned into
// the name when its output is read).
std::string enum_name(const std::string& field, int v) {
  if (field == "mode") return dds_layer::name(static_cast<mao_msg_ControllerMode>(v));
  if (field == "state") return dds_layer::name(static_cast<mao_msg_LifecycleState>(v));
  if (field == "kind") return dds_layer::name(static_cast<mao_msg_OperatorCommandKind>(v));
  if (field == "result") return dds_layer::name(static_cast<mao_msg_AckResult>(v));
  return {};
}

bool same_value(const std::string& fast, const std::string& record) {
  if (fast == record) return true;
  char* end_a = nullptr;
  char* end_b = nullptr;
  const double a = std::strtod(fast.c_str(), &end_a);
  const double b = std::strtod(record.c_str(), &end_b);
  return *end_a == '\0' && *end_b == '\0' && !fast.empty() && a == b;
}

// The local UDP addresses of `pid`'s own sockets (ss -uanp), each with its ss line.
std::vector<std::string> udp_locals(pid_t pid) {
  std::vector<std::string> out;
  const fs::path tmp = fs::temp_directory_path() / ("mao-ss-" + std::to_string(::getpid()));
  if (std::system(("ss -uanp > " + tmp.string() + " 2>/dev/null").c_str()) != 0) return out;
  std::istringstream in(slurp(tmp));
  fs::remove(tmp);
  std::string line;
  const std::string tag = "pid=" + std::to_string(pid) + ",";
  const std::string self = "pid=" + std::to_string(::getpid()) + ",";
  while (std::getline(in, line)) {
    // Sockets this test process holds too are its own Cyclone participant's,
    // inherited by every child it spawns (Cyclone does not set FD_CLOEXEC).
    if (line.find(tag) == std::string::npos || line.find(self) != std::string::npos) continue;
    std::istringstream w(line);
    std::string state, recv_q, send_q, local;
    w >> state >> recv_q >> send_q >> local;
    out.push_back(local + " (" + line + ")");
  }
  return out;
}

// The multicast groups joined on any interface (/proc/net/igmp), as text.
std::string igmp_groups() { return slurp("/proc/net/igmp"); }

TEST(FastDds, ReadsEveryTopicOfTheRunningLoopAsMaoRecordDoesAndDrivesAServiceCommand) {
  use_loopback_dds();
  const fs::path logs = fs::path(MAO_BINARY_DIR) / "test-logs" / "fastdds-interop";
  fs::remove_all(logs);
  fs::create_directories(logs);
  const std::string before_igmp = igmp_groups();
  TestBus bus(kDomain);
  const std::vector<std::string> args = {"--domain", std::to_string(kDomain), "--profile", "nobeyama45m-paper",
                                         "--sample-interval", "0.01", "--enable", "--heartbeat", "0.2"};
  ServiceProcess record("mao-record", {"--domain", std::to_string(kDomain), "--out", (logs / "record").string(),
                                       "--duration", "40"},
                        logs / "record.log", 60);
  ServiceProcess reader("fastdds_peer", {"read", "--domain", std::to_string(kDomain), "--seconds", "40"},
                        logs / "fastdds-read.log", 60);
  auto loop = start_loop(args, logs, 60);
  ASSERT_TRUE(bus.poll_until(
      [&] {
        const auto* s = bus.latest_status("controller");
        return s != nullptr && s->state == mao_msg_STATE_ENABLED && bus.telemetry.size() > 100;
      },
      30.0))
      << "the loop did not run; logs in " << logs;
  std::this_thread::sleep_for(3s);  // a few hundred samples of each stream

  // The Fast DDS writer: DISABLE the controller (kind from the generated C enum).
  ServiceProcess commander("fastdds_peer",
                           {"command", "--domain", std::to_string(kDomain), "--service", "controller", "--kind",
                            std::to_string(static_cast<int>(mao_msg_CMD_DISABLE)), "--id", "4242", "--seconds", "15", "--participant-id", "57",
                            // every reader of the command: the five services' shells,
                            // mao-record and the Fast DDS reader (which must see it too)
                            "--min-readers", "7"},
                           logs / "fastdds-command.log", 30);
  std::this_thread::sleep_for(500ms);
  const auto reader_sockets = udp_locals(reader.service_pid());
  const auto commander_sockets = udp_locals(commander.service_pid());
  const int commander_exit = commander.wait_exit(20s);
  // A kind that is no OperatorCommandKind, as a foreign writer may send
  // (Fast DDS serialises any value): answered REJECTED naming it (issue 24
  // item 15; on main Cyclone dropped it and nothing answered).
  ServiceProcess foreign("fastdds_peer",
                         {"command", "--domain", std::to_string(kDomain), "--service", "controller", "--kind", "42",
                          "--id", "4243", "--seconds", "15", "--participant-id", "56"},
                         logs / "fastdds-foreign-kind.log", 30);
  const int foreign_exit = foreign.wait_exit(20s);
  EXPECT_TRUE(bus.poll_until(
      [&] {
        const auto* s = bus.latest_status("controller");
        return s != nullptr && s->state == mao_msg_STATE_STANDBY;
      },
      5.0))
      << "the controller did not go to STANDBY after the Fast DDS command";
  std::this_thread::sleep_for(1s);
  const std::string during_igmp = igmp_groups();
  loop.clear();
  reader.stop();
  record.stop();

  const std::string foreign_out = slurp(foreign.log());
  EXPECT_EQ(foreign_exit, 3) << foreign_out;
  EXPECT_NE(foreign_out.find("service=controller\tcommand_id=4243\tissuer=fastdds-peer\tresult=" +
                             std::to_string(static_cast<int>(mao_msg_ACK_REJECTED)) +
                             "\treason=unknown command kind 42 (the kinds are 0 to 9)"),
            std::string::npos)
      << foreign_out;

  // The command: acknowledged COMPLETED to the Fast DDS writer.
  const std::string command_out = slurp(commander.log());
  EXPECT_EQ(commander_exit, 0) << command_out;
  EXPECT_NE(command_out.find("service=controller\tcommand_id=4242\tissuer=fastdds-peer\tresult=" +
                             std::to_string(static_cast<int>(mao_msg_ACK_COMPLETED)) + "\treason=done"),
            std::string::npos)
      << command_out;

  // Loopback only.
  EXPECT_FALSE(reader_sockets.empty()) << "ss -uanp showed no socket of the Fast DDS reader";
  for (const auto* sockets : {&reader_sockets, &commander_sockets}) {
    for (const auto& local : *sockets) EXPECT_EQ(local.rfind("127.0.0.1:", 0), 0u) << "a socket on " << local;
  }
  EXPECT_EQ(during_igmp, before_igmp) << "a multicast group was joined";

  // Every topic the Fast DDS reader decoded, against mao-record.
  std::map<std::string, std::vector<Row>> fast;
  std::istringstream in(slurp(reader.log()));
  std::string line;
  while (std::getline(in, line)) {
    const auto parts = split(line, '\t');
    if (parts.size() < 2 || parts[0].rfind("mao_", 0) != 0) continue;
    Row r;
    for (std::size_t i = 1; i < parts.size(); ++i) {
      const auto eq = parts[i].find('=');
      const std::string field = parts[i].substr(0, eq), value = parts[i].substr(eq + 1);
      const std::string name = enum_name(field, std::atoi(value.c_str()));
      r[field] = name.empty() ? value : name;
    }
    fast[parts[0]].push_back(r);
  }
  // Minimum matched samples per topic: the 100 Hz streams run > 3 s; the
  // elevation and disturbance at the scenario's rate; statuses at 5 Hz; the
  // one command with its ACCEPTED and COMPLETED acks.
  const std::map<std::string, std::size_t> expected = {
      {"mao_epl", 200},   {"mao_command", 200},  {"mao_state", 200},          {"mao_telemetry", 200},
      {"mao_homology", 5}, {"mao_elevation", 5}, {"mao_disturbance", 5},      {"mao_status", 10},
      {"mao_operator_command", 1},               {"mao_operator_ack", 2}};
  for (const auto& [topic, minimum] : expected) {
    const auto rows = record_rows(logs / "record" / (topic + ".csv"), topic);
    std::size_t matched = 0, compared_fields = 0;
    for (const auto& r : fast[topic]) {
      const auto it = rows.find(key_of(topic, r));
      if (it == rows.end()) continue;  // recorded by one side only (start, end)
      ++matched;
      for (const auto& [field, value] : r) {
        const auto col = it->second.find(field);
        ASSERT_NE(col, it->second.end()) << topic << ": mao-record has no column " << field;
        EXPECT_TRUE(same_value(value, col->second))
            << topic << " " << key_of(topic, r) << " " << field << ": Fast DDS " << value << ", mao-record "
            << col->second;
        ++compared_fields;
      }
    }
    EXPECT_GE(matched, minimum) << topic << ": Fast DDS decoded " << fast[topic].size() << ", mao-record has "
                                << rows.size() << "; logs in " << logs;
    RecordProperty(topic, std::to_string(matched) + " samples, " + std::to_string(compared_fields) + " fields");
  }
}

}  // namespace
}  // namespace mao::testing
