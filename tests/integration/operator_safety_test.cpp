// Operator safety through the real services as processes (issue 9 items 4,
// 6, 7 and part of 10), each scenario the one that showed the defect:
//  - a second actuator for one telescope: the later one goes to FAULT naming
//    the first's host, pid and incarnation, never enables (it was started
//    with --enable), refuses RECOVER while the first is live; the first
//    reports it; maoctl shows both; once the first is gone it can be
//    recovered and enabled. A service stopped in FAULT exits 3, else 0.
//  - commands that arrive: 200 operator commands with every service, the
//    recorder and the monitor running, none lost (main's maoctl: 15 of 15
//    lost in the issue, 5 of 6 here).
//  - a re-sent command id is done once (a re-sent ENABLE after a DISABLE
//    does not enable again).
//  - kill -9 of the controller: maoctl status shows it LOST and exits 6;
//    mao-monitor (running before, and started after) shows it LOST.
//  - an explicit --sample-interval 0 is refused naming the option.
//
// Loopback-only DDS; domains 84-90 (one per test); every process is bounded
// (ServiceProcess, run_tool_logged) and stopped by the test.

#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include "../unit/tool_run.hpp"
#include "campaign_record.hpp"
#include "dds_layer/received_command.hpp"
#include "dds_layer/topics.hpp"
#include "maoctl.hpp"
#include "service_process.hpp"
#include "test_bus.hpp"

namespace mao::testing {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::vector<std::string> args_for(int domain, std::vector<std::string> more = {}) {
  std::vector<std::string> a = {"--domain", std::to_string(domain), "--profile", "nobeyama45m-paper",
                                "--sample-interval", "0.01", "--heartbeat", "0.2"};
  a.insert(a.end(), more.begin(), more.end());
  return a;
}

std::string host() {
  char buffer[256] = {};
  ::gethostname(buffer, sizeof buffer - 1);
  return buffer;
}

// Statuses of `component` written by process `pid`.
std::vector<mao_msg_ComponentStatus> statuses_of(const TestBus& bus, const std::string& component, pid_t pid) {
  std::vector<mao_msg_ComponentStatus> out;
  for (const auto& s : bus.statuses) {
    if (text(s.service, sizeof s.service) == component && s.pid == pid) out.push_back(s);
  }
  return out;
}

const mao_msg_ComponentStatus* latest_of(const TestBus& bus, const std::string& component, pid_t pid) {
  for (auto it = bus.statuses.rbegin(); it != bus.statuses.rend(); ++it) {
    if (text(it->service, sizeof it->service) == component && it->pid == pid) return &*it;
  }
  return nullptr;
}

pid_t wait_pid(const ServiceProcess& p) {
  for (int i = 0; i < 200 && p.service_pid() == 0; ++i) std::this_thread::sleep_for(10ms);
  return p.service_pid();
}

// The final acks (COMPLETED / REJECTED) of command `id`.
std::vector<mao_msg_OperatorAck> finals(TestBus& bus, std::uint64_t id, std::size_t expected, double timeout_s = 5.0) {
  std::vector<mao_msg_OperatorAck> out;
  bus.poll_until(
      [&] {
        out.clear();
        for (const auto& a : bus.acks) {
          if (a.command_id == id && a.result != mao_msg_ACK_ACCEPTED) out.push_back(a);
        }
        return out.size() >= expected;
      },
      timeout_s);
  return out;
}

// Issue 9 item 4: "a second actuator on the same COSMOS starts without
// complaint; maoctl shows one actuator line".
TEST(OneLiveInstancePerRole, ASecondActuatorRefusesToEnableAndBothReportIt) {
  use_loopback_dds();
  const int domain = 84;
  const auto logs = fresh_dir("mao-operator-safety", "instances");
  TestBus bus(domain);
  ServiceProcess first("mao-actuator", args_for(domain, {"--enable"}), logs / "actuator-1.log", 90);
  const pid_t pid1 = wait_pid(first);
  ASSERT_GT(pid1, 0);
  ASSERT_TRUE(bus.poll_until(
      [&] {
        const auto* s = latest_of(bus, "actuator", pid1);
        return s != nullptr && s->state == mao_msg_STATE_ENABLED;
      },
      20.0))
      << "the first actuator did not enable; log " << logs;
  const auto first_status = *latest_of(bus, "actuator", pid1);

  ServiceProcess second("mao-actuator", args_for(domain, {"--enable"}), logs / "actuator-2.log", 90);
  const pid_t pid2 = wait_pid(second);
  ASSERT_GT(pid2, 0);
  char first_incarnation[24];
  std::snprintf(first_incarnation, sizeof first_incarnation, "%016llx",
                static_cast<unsigned long long>(first_status.writer_incarnation));
  const std::string names_first = host() + ":" + std::to_string(pid1) + ":" + first_incarnation;
  // The later one: FAULT, naming the first's host, pid and incarnation.
  ASSERT_TRUE(bus.poll_until(
      [&] {
        const auto* s = latest_of(bus, "actuator", pid2);
        return s != nullptr && s->state == mao_msg_STATE_FAULT &&
               text(s->reason, sizeof s->reason).find(names_first) != std::string::npos;
      },
      10.0))
      << "the second actuator did not refuse naming " << names_first << "; logs in " << logs;
  // The first one reports the second (its detail) and stays ENABLED.
  ASSERT_TRUE(bus.poll_until(
      [&] {
        const auto* s = latest_of(bus, "actuator", pid1);
        return s != nullptr && text(s->detail, sizeof s->detail)
                                       .find("other_instance=" + host() + ":" + std::to_string(pid2) + ":") !=
                                   std::string::npos;
      },
      5.0))
      << text(latest_of(bus, "actuator", pid1)->detail, sizeof first_status.detail);
  EXPECT_EQ(latest_of(bus, "actuator", pid1)->state, mao_msg_STATE_ENABLED);
  // Started with --enable, the second never was ENABLED, not for one status.
  for (const auto& s : statuses_of(bus, "actuator", pid2)) EXPECT_NE(s.state, mao_msg_STATE_ENABLED);

  // maoctl shows two actuator rows.
  const auto rows = maoctl::read_status(maoctl::Connection{static_cast<dds_domainid_t>(domain), "nobeyama45m"}, 1000ms);
  std::set<std::int64_t> pids;
  for (const auto& s : rows) {
    if (text(s.service, sizeof s.service) == "actuator") pids.insert(s.pid);
  }
  EXPECT_EQ(pids, (std::set<std::int64_t>{pid1, pid2}));

  // RECOVER reaches both: the first is not in FAULT; the second refuses
  // while the first is live.
  const auto recover = bus.send("actuator", mao_msg_CMD_RECOVER);
  const auto answers = finals(bus, recover, 2);
  ASSERT_EQ(answers.size(), 2u);
  bool refused_for_other = false;
  for (const auto& a : answers) {
    EXPECT_EQ(a.result, mao_msg_ACK_REJECTED);
    refused_for_other |= text(a.reason, sizeof a.reason).find("is live: " + names_first) != std::string::npos;
  }
  EXPECT_TRUE(refused_for_other);

  // The first stops cleanly (exit 0); the second stays in FAULT until the
  // operator recovers it, then enables.
  EXPECT_EQ(first.stop(), 0);
  bus.poll_for(1.0);
  EXPECT_EQ(latest_of(bus, "actuator", pid2)->state, mao_msg_STATE_FAULT);
  const auto recovered = finals(bus, bus.send("actuator", mao_msg_CMD_RECOVER), 1);
  ASSERT_EQ(recovered.size(), 1u);
  EXPECT_EQ(recovered[0].result, mao_msg_ACK_COMPLETED) << text(recovered[0].reason, sizeof recovered[0].reason);
  const auto enabled = finals(bus, bus.send("actuator", mao_msg_CMD_ENABLE), 1);
  ASSERT_EQ(enabled.size(), 1u);
  EXPECT_EQ(enabled[0].result, mao_msg_ACK_COMPLETED) << text(enabled[0].reason, sizeof enabled[0].reason);
  EXPECT_TRUE(bus.poll_until(
      [&] { return latest_of(bus, "actuator", pid2)->state == mao_msg_STATE_ENABLED; }, 5.0));

  // A third now is the later one: FAULT; stopped in FAULT it exits 3.
  ServiceProcess third("mao-actuator", args_for(domain), logs / "actuator-3.log", 90);
  const pid_t pid3 = wait_pid(third);
  ASSERT_TRUE(bus.poll_until(
      [&] {
        const auto* s = latest_of(bus, "actuator", pid3);
        return s != nullptr && s->state == mao_msg_STATE_FAULT;
      },
      10.0));
  EXPECT_EQ(third.stop(), 3);
  EXPECT_EQ(second.stop(), 0);
}

// Two controllers started at the same instant, both with --enable: while
// listening neither has published a status, yet they know each other from
// their status writers' tags: exactly one enables, the other is in FAULT.
TEST(OneLiveInstancePerRole, TwoStartedTogetherEnableOnlyOne) {
  use_loopback_dds();
  const int domain = 88;
  const auto logs = fresh_dir("mao-operator-safety", "together");
  TestBus bus(domain);
  ServiceProcess a("mao-controller", args_for(domain, {"--enable"}), logs / "controller-a.log", 60);
  ServiceProcess b("mao-controller", args_for(domain, {"--enable"}), logs / "controller-b.log", 60);
  const pid_t pa = wait_pid(a), pb = wait_pid(b);
  ASSERT_TRUE(bus.poll_until(
      [&] {
        const auto* sa = latest_of(bus, "controller", pa);
        const auto* sb = latest_of(bus, "controller", pb);
        return sa != nullptr && sb != nullptr &&
               ((sa->state == mao_msg_STATE_ENABLED && sb->state == mao_msg_STATE_FAULT) ||
                (sa->state == mao_msg_STATE_FAULT && sb->state == mao_msg_STATE_ENABLED));
      },
      20.0))
      << "logs in " << logs;
  bus.poll_for(1.0);
  int enabled_statuses_a = 0, enabled_statuses_b = 0;
  for (const auto& s : statuses_of(bus, "controller", pa)) enabled_statuses_a += s.state == mao_msg_STATE_ENABLED;
  for (const auto& s : statuses_of(bus, "controller", pb)) enabled_statuses_b += s.state == mao_msg_STATE_ENABLED;
  // One of them was never ENABLED, not for one status.
  EXPECT_TRUE(enabled_statuses_a == 0 || enabled_statuses_b == 0) << enabled_statuses_a << " / " << enabled_statuses_b;
  const bool a_senior = latest_of(bus, "controller", pa)->state == mao_msg_STATE_ENABLED;
  EXPECT_EQ(a.stop(), a_senior ? 0 : 3);
  EXPECT_EQ(b.stop(), a_senior ? 3 : 0);
}

// --standby: a second homology waits in STANDBY (not FAULT, never ENABLED)
// while the first is live, and enables itself once the first is LOST
// (kill -9).
TEST(OneLiveInstancePerRole, AHotStandbyTakesOverWhenTheFirstIsKilled) {
  use_loopback_dds();
  const int domain = 90;
  const auto logs = fresh_dir("mao-operator-safety", "standby");
  TestBus bus(domain);
  ServiceProcess first("mao-homology", args_for(domain, {"--enable"}), logs / "homology-1.log", 60);
  const pid_t p1 = wait_pid(first);
  ASSERT_TRUE(bus.poll_until(
      [&] {
        const auto* s = latest_of(bus, "homology", p1);
        return s != nullptr && s->state == mao_msg_STATE_ENABLED;
      },
      20.0));
  ServiceProcess standby("mao-homology", args_for(domain, {"--enable", "--standby"}), logs / "homology-2.log", 60);
  const pid_t p2 = wait_pid(standby);
  ASSERT_TRUE(bus.poll_until(
      [&] {
        const auto* s = latest_of(bus, "homology", p2);
        return s != nullptr && text(s->detail, sizeof s->detail).find("standby=1") != std::string::npos;
      },
      10.0))
      << logs;
  bus.poll_for(1.0);
  for (const auto& s : statuses_of(bus, "homology", p2)) EXPECT_EQ(s.state, mao_msg_STATE_STANDBY);
  const std::size_t before = bus.statuses.size();
  ASSERT_EQ(::kill(p1, SIGKILL), 0);
  // LOST after 3 heartbeat periods (0.6 s), then the next heartbeat enables it.
  ASSERT_TRUE(bus.poll_until(
      [&] {
        const auto* s = latest_of(bus, "homology", p2);
        return s != nullptr && s->state == mao_msg_STATE_ENABLED;
      },
      5.0))
      << "the hot standby did not take over; logs in " << logs;
  for (std::size_t k = before; k < bus.statuses.size(); ++k) {
    if (bus.statuses[k].pid == p2) {
      EXPECT_NE(bus.statuses[k].state, mao_msg_STATE_FAULT);
    }
  }
  EXPECT_NE(slurp(standby.log()).find("taking over"), std::string::npos);
  first.stop();
  EXPECT_EQ(standby.stop(), 0);
}

// Issue 9 item 6: with every service and the recorder running, `maoctl
// dry-run controller off` failed 15 of 15 times. 200 commands, none lost:
// 180 through the library (a fresh participant each, as the command line
// has), 20 through the maoctl binary, 10 of them to "*".
TEST(OperatorCommands, NoneLostInTwoHundredWithTheFullSystemAndTheRecorderRunning) {
  use_loopback_dds();
  const int domain = 85;
  const auto logs = fresh_dir("mao-operator-safety", "full");
  TestBus bus(domain);
  const auto args = args_for(domain, {"--enable"});
  auto procs = start_loop(args, logs, 150);
  procs.push_back(std::make_unique<ServiceProcess>(
      "mao-record",
      std::vector<std::string>{"--domain", std::to_string(domain), "--out", (logs / "record").string(), "--duration",
                               "140"},
      logs / "record.log", 150));
  procs.push_back(std::make_unique<ServiceProcess>(
      "mao-monitor", std::vector<std::string>{"--domain", std::to_string(domain), "--interval", "5", "--duration", "140"},
      logs / "monitor.log", 150));
  ASSERT_TRUE(bus.poll_until(
      [&] {
        for (const char* c : {"homology", "actuator", "controller", "sensor-bridge", "scenario-player"}) {
          const auto* s = bus.latest_status(c);
          if (s == nullptr || s->state != mao_msg_STATE_ENABLED) return false;
        }
        return true;
      },
      30.0))
      << "the services did not all enable; logs in " << logs;

  int lost = 0;
  std::string first_failure;
  const maoctl::Connection connection{domain, "nobeyama45m"};
  for (int i = 0; i < 180; ++i) {
    maoctl::CommandRequest request;
    request.service = i % 3 == 2 ? "actuator" : "controller";
    request.kind = i % 3 == 2 ? mao_msg_CMD_STATUS : mao_msg_CMD_SET_DRY_RUN;
    if (request.kind == mao_msg_CMD_SET_DRY_RUN) request.values = {static_cast<double>(i % 2)};
    // Lost means no answer at all: the bound is generous so a slow host (a
    // sanitizer build running the 1 kHz drive) is not taken for a loss.
    request.timeout = 10000ms;
    const auto result = maoctl::send_command(connection, request);
    if (result.outcome != maoctl::CommandOutcome::kCompleted) {
      ++lost;
      if (first_failure.empty()) first_failure = "try " + std::to_string(i) + ": " + result.reason;
    }
    bus.drain();  // keep the bus's own readers from growing without bound
    bus.statuses.clear();
    bus.telemetry.clear();
    bus.states.clear();
    bus.epls.clear();
    bus.disturbances.clear();
  }
  for (int i = 0; i < 20; ++i) {
    const std::string target = i % 2 == 0 ? "'*' " : "controller ";
    const std::string command = i % 2 == 0 ? "enable " + target : "dry-run " + target + (i % 4 == 1 ? "on" : "off");
    const auto r = run_tool_logged("maoctl", "--domain " + std::to_string(domain) + " " + command + " --timeout 10",
                                   logs / "maoctl.log", 30);
    // "enable *": every component is ENABLED already, so each REJECTS
    // ("already ENABLED", rc 3): an answer from every one, none lost.
    const int expected = i % 2 == 0 ? 3 : 0;
    if (r.exit_code != expected) {
      ++lost;
      if (first_failure.empty()) first_failure = "maoctl " + command + ": rc " + std::to_string(r.exit_code) + "\n" + r.output;
    }
  }
  EXPECT_EQ(lost, 0) << first_failure << "; logs in " << logs;
  for (auto& p : procs) p->stop();
}

// mao-homology on `domain` (its profile's sample interval: the option left
// out), at most 60 s; nullptr if `bus` saw no status of it within 20 s.
std::unique_ptr<ServiceProcess> start_homology(TestBus& bus, int domain, const fs::path& logs) {
  auto p = std::make_unique<ServiceProcess>(
      "mao-homology", std::vector<std::string>{"--domain", std::to_string(domain), "--heartbeat", "0.2"},
      logs / "homology.log", 60);
  if (!bus.poll_until([&] { return bus.latest_status("homology") != nullptr; }, 20.0)) return nullptr;
  return p;
}

// One CSV file of mao-record as rows of named fields (mao-campaign's reader
// splits the lines: quoted fields may hold commas).
std::vector<std::map<std::string, std::string>> csv_rows(const fs::path& path) {
  std::vector<std::map<std::string, std::string>> rows;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return rows;
  const auto header = campaign::split_csv_line(line);
  while (std::getline(in, line)) {
    const auto fields = campaign::split_csv_line(line);
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < header.size() && k < fields.size(); ++k) row[header[k]] = fields[k];
    rows.push_back(std::move(row));
  }
  return rows;
}

// Issue 24 item 7: mao-record wrote 10 of 20 maoctl commands but all 20
// acks - maoctl sends once its target's reader has matched, maybe before the
// recorder's has. The recording must hold every command a service acted on,
// with its content: each one's acks carry it (the ack stream, whose writer
// the recorder matched long before, is in the recording whatever the timing
// of the one-shot maoctl). 20 maoctl runs, dry-run on / off in turn on the
// controller; every command the controller completed is in the recording
// (by id, in mao_operator_command.csv or in its acks in
// mao_operator_ack.csv) as SET_DRY_RUN with the value that was sent.
TEST(OperatorCommands, EveryCommandAServiceActedOnIsInTheRecording) {
  use_loopback_dds();
  const int domain = 89;
  const auto logs = fresh_dir("mao-operator-safety", "recorded");
  TestBus bus(domain);
  ServiceProcess controller("mao-controller", args_for(domain), logs / "controller.log", 120);
  ASSERT_TRUE(bus.poll_until([&] { return bus.latest_status("controller") != nullptr; }, 20.0)) << logs;
  ServiceProcess record("mao-record",
                        {"--domain", std::to_string(domain), "--out", (logs / "record").string(), "--duration", "100"},
                        logs / "record.log", 120);
  bus.poll_for(2.0);  // the recorder has matched the controller's endpoints
  for (int i = 0; i < 20; ++i) {
    const bool on = i % 2 == 0;
    const auto r = run_tool_logged("maoctl", "--domain " + std::to_string(domain) + " dry-run controller " +
                                                 (on ? "on" : "off") + " --timeout 10",
                                   logs / ("maoctl-" + std::to_string(i) + ".log"), 30);
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  bus.poll_for(0.5);
  EXPECT_EQ(record.stop(), 0);
  EXPECT_EQ(controller.stop(), 0);

  const auto commands = csv_rows(logs / "record" / "mao_operator_command.csv");
  const auto acks = csv_rows(logs / "record" / "mao_operator_ack.csv");
  // The commands the controller acted on: its COMPLETED acks.
  std::set<std::string> acted_on;
  for (const auto& a : acks) {
    if (a.at("service") == "controller" && a.at("result").find("COMPLETED") != std::string::npos) acted_on.insert(a.at("command_id"));
  }
  EXPECT_EQ(acted_on.size(), 20u) << "completed acks in the recording";
  std::size_t found = 0, on_count = 0;
  std::string missing;
  for (const auto& id : acted_on) {
    std::optional<std::map<std::string, std::string>> content;
    for (const auto* rows : {&commands, &acks}) {
      for (const auto& row : *rows) {
        if (row.at("command_id") == id && row.count("kind") != 0 && row.count("value1") != 0) content = row;
      }
    }
    if (!content) {
      missing += " " + id;
      continue;
    }
    EXPECT_NE(content->at("kind").find("SET_DRY_RUN"), std::string::npos) << id;
    EXPECT_EQ(content->at("value_count"), "1") << id;
    EXPECT_TRUE(content->at("value1") == "1" || content->at("value1") == "0") << id << ": " << content->at("value1");
    on_count += content->at("value1") == "1" ? 1 : 0;
    ++found;
  }
  EXPECT_EQ(found, acted_on.size()) << "acted-on commands whose content is not in the recording:" << missing
                                    << " (mao_operator_command.csv has " << commands.size() << " rows); logs in " << logs;
  EXPECT_EQ(on_count, 10u) << "dry-run on, every other one";
  std::cout << "recorded: " << commands.size() << " of 20 commands in mao_operator_command.csv, " << found << " of "
            << acted_on.size() << " acted-on commands with their content in the recording\n";
}

// A command re-sent with the same (issuer, id) is answered with the same
// acks and not done again: after ENABLE (id 5001) and DISABLE (5002), 5001
// again must not enable.
TEST(OperatorCommands, ARepeatedCommandIdIsDoneOnce) {
  use_loopback_dds();
  const int domain = 86;
  const auto logs = fresh_dir("mao-operator-safety", "idempotent");
  TestBus bus(domain);
  auto started = start_homology(bus, domain, logs);
  ASSERT_TRUE(started) << logs;
  ServiceProcess& homology = *started;

  const auto first = finals(bus, bus.send_as(5001, "homology", mao_msg_CMD_ENABLE), 1);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0].result, mao_msg_ACK_COMPLETED) << text(first[0].reason, sizeof first[0].reason);
  // Again: the same answer (done again it would be REJECTED "already
  // ENABLED"), word for word: its issuer sent it once and it was done once,
  // so it reads COMPLETED with what was done, not "already done" (issue 24
  // item 15, on main: "already done: done").
  bus.send_as(5001, "homology", mao_msg_CMD_ENABLE);
  const auto twice = finals(bus, 5001, 2);
  ASSERT_EQ(twice.size(), 2u);
  EXPECT_EQ(twice[1].result, mao_msg_ACK_COMPLETED);
  EXPECT_EQ(text(twice[1].reason, sizeof twice[1].reason), text(first[0].reason, sizeof first[0].reason));

  const auto disabled = finals(bus, bus.send_as(5002, "homology", mao_msg_CMD_DISABLE), 1);
  ASSERT_EQ(disabled.size(), 1u);
  EXPECT_EQ(disabled[0].result, mao_msg_ACK_COMPLETED);
  bus.send_as(5001, "homology", mao_msg_CMD_ENABLE);  // a late copy of the old ENABLE
  EXPECT_EQ(finals(bus, 5001, 3).size(), 3u);
  bus.poll_for(0.5);
  EXPECT_EQ(bus.latest_status("homology")->state, mao_msg_STATE_STANDBY) << "a re-sent ENABLE was done again";
  EXPECT_NE(slurp(homology.log()).find("5001 from test again: answered as before, not done again"), std::string::npos);
  EXPECT_EQ(homology.stop(), 0);
}

// Issue 24 item 15: a foreign writer's operator command whose kind is no
// OperatorCommandKind was dropped by Cyclone's deserialiser before the shell
// saw it: no ack at all. Written here by a raw writer of the same type
// whose serialiser takes any kind (what Fast DDS's does), it is answered
// REJECTED naming the value, and a valid command still works after it.
TEST(OperatorCommands, AKindThatIsNoCommandIsRejectedNamingIt) {
  use_loopback_dds();
  const int domain = 83;
  const auto logs = fresh_dir("mao-operator-safety", "bad-kind");
  TestBus bus(domain);
  auto started = start_homology(bus, domain, logs);
  ASSERT_TRUE(started) << logs;
  ServiceProcess& homology = *started;

  // The raw writer: mao::msg::OperatorCommand (same type information, so it
  // matches), with kind's limit raised (dds_layer/received_command.hpp).
  const dds_layer::Participant raw(domain, "nobeyama45m");
  const dds_layer::Topic topic(raw, dds_layer::ReceivedCommandTraits::descriptor(), dds_layer::kTopicOperatorCommand);
  const dds_layer::Entity writer(dds_layer::check(
      dds_create_writer(raw.publisher(), topic.get(),
                        dds_layer::make_qos(dds_layer::QosProfile::kOperatorCommand).get(), nullptr),
      "creating the raw command writer"));
  ASSERT_TRUE(bus.poll_until(
      [&] {
        dds_publication_matched_status_t st{};
        dds_get_publication_matched_status(writer.get(), &st);
        return st.current_count >= 1;  // the homology's reader
      },
      10.0));
  mao_msg_OperatorCommand c{};
  std::strncpy(c.telescope_id, "nobeyama45m", sizeof c.telescope_id - 1);
  std::strncpy(c.service, "homology", sizeof c.service - 1);
  std::strncpy(c.issuer, "foreign", sizeof c.issuer - 1);
  c.command_id = 7001;
  const std::uint32_t kind = 42;  // OperatorCommandKind has 0 .. 8
  std::memcpy(&c.kind, &kind, sizeof kind);
  ASSERT_EQ(dds_write(writer.get(), &c), DDS_RETCODE_OK);

  const auto answer = finals(bus, 7001, 1);
  ASSERT_EQ(answer.size(), 1u) << "no answer to kind 42; log " << logs / "homology.log";
  EXPECT_EQ(answer[0].result, mao_msg_ACK_REJECTED);
  EXPECT_EQ(text(answer[0].reason, sizeof answer[0].reason), "unknown command kind 42 (the kinds are 0 to 9)");
  EXPECT_EQ(text(answer[0].issuer, sizeof answer[0].issuer), "foreign");
  // The service goes on: a valid command after it is done.
  const auto status = finals(bus, bus.send("homology", mao_msg_CMD_STATUS), 1);
  ASSERT_EQ(status.size(), 1u);
  EXPECT_EQ(status[0].result, mao_msg_ACK_COMPLETED);
  EXPECT_EQ(homology.stop(), 0);
}

// Issue 9 item 7: after kill -9 of the controller `maoctl status` dropped its
// line (rc 0) and mao-monitor showed it ENABLED with a growing age.
TEST(LostComponent, KilledControllerIsLostInMaoctlAndTheMonitorNeverDropped) {
  use_loopback_dds();
  const int domain = 87;
  const auto logs = fresh_dir("mao-operator-safety", "lost");
  TestBus bus(domain);
  ServiceProcess homology("mao-homology", args_for(domain, {"--enable"}), logs / "homology.log", 60);
  ServiceProcess controller("mao-controller", args_for(domain, {"--enable"}), logs / "controller.log", 60);
  ASSERT_TRUE(bus.poll_until(
      [&] { return bus.latest_status("homology") != nullptr && bus.latest_status("controller") != nullptr; }, 20.0))
      << logs;
  ServiceProcess monitor("mao-monitor", {"--domain", std::to_string(domain), "--interval", "0.5", "--duration", "20"},
                         logs / "monitor-before.log", 30);
  const std::string ctl = "--domain " + std::to_string(domain) + " --expect controller,homology status --wait 1";
  const auto before = run_tool_logged("maoctl", ctl, logs / "maoctl-before.log", 20);
  ASSERT_EQ(before.exit_code, 0) << before.output;
  // Issue 24 item 4: expecting the loop's five services (the default), the
  // three not started are MISSING, exit 6 (on main: exit 0, "every
  // component live", the three simply left out).
  const auto by_default = run_tool_logged("maoctl", "--domain " + std::to_string(domain) + " status --wait 1",
                                          logs / "maoctl-default.log", 20);
  EXPECT_EQ(by_default.exit_code, maoctl::kExitLost) << by_default.output;
  EXPECT_NE(by_default.output.find("maoctl: MISSING: actuator, scenario-player, sensor-bridge"), std::string::npos)
      << by_default.output;
  EXPECT_NE(by_default.output.find("controller       ENABLED"), std::string::npos) << by_default.output;

  const pid_t victim = controller.service_pid();
  ASSERT_GT(victim, 0);
  ASSERT_EQ(::kill(victim, SIGKILL), 0);

  // The first fresh maoctl after the kill reports it at once, MISSING (its
  // status writer is gone, so nothing of it arrives) or, once 3 heartbeat
  // periods (0.6 s) have passed, LOST from the homology's lost= - never
  // "every component live" (on main: exit 0 for 1-2 s).
  const auto at_once = run_tool_logged("maoctl", ctl, logs / "maoctl-at-once.log", 20);
  EXPECT_EQ(at_once.exit_code, maoctl::kExitLost) << at_once.output;
  EXPECT_TRUE(at_once.output.find("maoctl: MISSING: controller") != std::string::npos ||
              at_once.output.find("maoctl: LOST: controller") != std::string::npos)
      << at_once.output;

  // 3 heartbeat periods (0.6 s) after the last status the homology names it
  // lost=; a fresh maoctl gets the row from there (the dead writer's own
  // status no longer arrives).
  Outcome after{};
  const auto end = std::chrono::steady_clock::now() + 15s;
  while (std::chrono::steady_clock::now() < end) {
    after = run_tool_logged("maoctl", ctl, logs / "maoctl-after.log", 20);
    if (after.output.find("controller  LOST") != std::string::npos) break;
  }
  EXPECT_EQ(after.exit_code, maoctl::kExitLost) << after.output;
  EXPECT_NE(after.output.find("controller  LOST"), std::string::npos) << after.output;
  EXPECT_NE(after.output.find("pid=" + std::to_string(victim)), std::string::npos) << after.output;
  EXPECT_NE(after.output.find("maoctl: LOST: controller"), std::string::npos) << after.output;

  // The monitor that saw it: LOST, not ENABLED with a growing age.
  bus.poll_for(1.5);
  monitor.stop();
  const std::string seen = slurp(monitor.log());
  EXPECT_NE(seen.find("component controller: LOST (no status for"), std::string::npos) << seen;
  // A monitor started now, which never heard it: LOST from the homology's report.
  const auto fresh = run_tool_logged(
      "mao-monitor", "--domain " + std::to_string(domain) + " --interval 1 --once --duration 5", logs / "monitor-after.log",
      20);
  EXPECT_NE(fresh.output.find("component controller: LOST (reported lost by homology"), std::string::npos)
      << fresh.output;
  // It expects the loop's five services: the ones never started are MISSING.
  EXPECT_NE(fresh.output.find("component actuator: MISSING (expected, but no status heard from it)"),
            std::string::npos)
      << fresh.output;
  EXPECT_EQ(homology.stop(), 0);
}

// Issue 9 item 10: `--sample-interval 0` was accepted silently (it meant "the
// profile's"). Explicitly given it must be > 0; left out, the profile's
// (ARepeatedCommandIdIsDoneOnce starts a service without it).
TEST(ServiceOptions, AnExplicitSampleIntervalOfZeroIsRefusedByName) {
  use_loopback_dds();
  const auto logs = fresh_dir("mao-operator-safety", "options");
  for (const char* value : {"0", "-0.01", "nan"}) {
    const auto r = run_tool_logged("mao-homology", std::string("--domain 89 --sample-interval ") + value,
                                   logs / "homology.log", 20);
    EXPECT_EQ(r.exit_code, 2) << value << ": " << r.output;
    EXPECT_NE(r.output.find("--sample-interval"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("allowed 0.0001 .. 60 s"), std::string::npos) << r.output;
  }
}

}  // namespace
}  // namespace mao::testing
