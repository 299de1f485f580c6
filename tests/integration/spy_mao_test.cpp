// mao-spy against mao itself: a real service (mao-homology) as a process and
// the test as the scenario player, writing mao_elevation through plain
// Cyclone entities in the telescope's partition. mao-spy has no mao type
// compiled in; what it prints must equal what the test wrote (by sequence
// number, every field) and what the service reports of itself (pid, host).
// Loopback DDS, domain 155.

#include <dds/dds.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "dds_layer/builtin_topics.hpp"
#include "dds_layer/entity.hpp"
#include "mao.h"
#include "service/endpoint_tag.hpp"
#include "service_process.hpp"

namespace {

using json = nlohmann::json;
using mao::dds_layer::Entity;
using mao::testing::ServiceProcess;

constexpr int kDomain = 155;
constexpr const char* kTelescope = "nobeyama45m";

Entity checked(dds_entity_t e, const char* what) {
  if (e < 0) throw std::runtime_error(std::string(what) + ": " + dds_strretcode(e));
  return Entity(e);
}

std::filesystem::path log_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("spy_mao_" + std::to_string(::getpid()) + "_" + name + ".log");
}

std::vector<json> json_lines(const std::filesystem::path& p) {
  std::vector<json> out;
  std::ifstream in(p);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.front() == '{') out.push_back(json::parse(line));
  }
  return out;
}

// Runs mao-spy with `args` in the background, calling `tick` every 20 ms
// until it exits (at most 15 s); returns its stdout's JSON lines.
std::vector<json> spy_while(const std::string& name, const std::vector<std::string>& args,
                            const std::function<void()>& tick) {
  const auto log = log_path(name);
  ServiceProcess spy("mao-spy", args, log, 20);
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(15);
  while (spy.running() && std::chrono::steady_clock::now() < until) {
    tick();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  spy.stop();
  auto lines = json_lines(log);
  std::filesystem::remove(log);
  return lines;
}

std::string guid_of(dds_entity_t e) {
  dds_guid_t g;
  EXPECT_EQ(dds_get_guid(e, &g), DDS_RETCODE_OK);
  return mao::dds_layer::guid_text(g);
}

TEST(SpyMao, ListsAServiceAndPrintsMaoSamplesAsWritten) {
  mao::testing::use_loopback_dds();
  const auto homology_log = log_path("homology");
  ServiceProcess homology("mao-homology",
                          {"--domain", std::to_string(kDomain), "--profile", "nobeyama45m-paper", "--enable"},
                          homology_log, 60);

  // The test as the elevation source, in the telescope's partition.
  const Entity participant = checked(dds_create_participant(kDomain, nullptr, nullptr), "participant");
  mao::dds_layer::QosPtr pq(dds_create_qos(), &dds_delete_qos);
  dds_qset_partition1(pq.get(), kTelescope);
  const Entity publisher = checked(dds_create_publisher(participant.get(), pq.get(), nullptr), "publisher");
  const Entity topic = checked(
      dds_create_topic(participant.get(), &mao_msg_Elevation_desc, "mao_elevation", nullptr, nullptr), "topic");
  mao::dds_layer::QosPtr wq(dds_create_qos(), &dds_delete_qos);
  dds_qset_reliability(wq.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  const Entity writer = checked(dds_create_writer(publisher.get(), topic.get(), wq.get(), nullptr), "writer");

  std::map<std::uint64_t, mao_msg_Elevation> written;
  std::uint64_t sequence = 0;
  auto write_one = [&] {
    mao_msg_Elevation e{};
    std::strncpy(e.telescope_id, kTelescope, sizeof e.telescope_id - 1);
    e.sequence_number = ++sequence;
    e.writer_incarnation = 0x5eed'0000'0000'0001;
    e.source_time_ns = dds_time();
    e.elevation_deg = 30.0 + 0.125 * static_cast<double>(sequence % 200);
    ASSERT_EQ(dds_write(writer.get(), &e), DDS_RETCODE_OK);
    written[e.sequence_number] = e;
  };
  const std::string d = std::to_string(kDomain);
  // The elevation the test wrote with sequence number `key`'s value in `v`, or nullptr.
  auto written_by = [&](const json& v, const char* key) -> const mao_msg_Elevation* {
    const auto it = written.find(v[key].get<std::uint64_t>());
    return it != written.end() ? &it->second : nullptr;
  };

  // mao_elevation: every field as written, matched by sequence number.
  const auto elevations = spy_while("elevation", {"--domain", d, "--wait", "5", "echo", "mao_elevation", "--count", "10"},
                                    write_one);
  ASSERT_EQ(elevations.size(), 10u);
  for (const auto& line : elevations) {
    const auto& v = line["value"];
    const auto* sent = written_by(v, "sequence_number");
    ASSERT_NE(sent, nullptr) << line.dump();
    EXPECT_EQ(v["telescope_id"], kTelescope);
    EXPECT_EQ(v["writer_incarnation"].get<std::uint64_t>(), sent->writer_incarnation);
    EXPECT_EQ(v["source_time_ns"].get<std::int64_t>(), sent->source_time_ns);
    EXPECT_EQ(v["elevation_deg"].get<double>(), sent->elevation_deg);  // exact: the shortest round-trip form
    EXPECT_EQ(line["source_timestamp_ns"].get<std::int64_t>() > 0, true);
    EXPECT_EQ(line["writer"], guid_of(writer.get()));
    EXPECT_EQ(line["type"], "mao::msg::Elevation");
  }

  // mao_homology, the service's answer: for an elevation the test wrote.
  const auto corrections = spy_while("homology", {"--domain", d, "--wait", "5", "echo", "mao_homology", "--count", "3"},
                                     write_one);
  ASSERT_EQ(corrections.size(), 3u);
  for (const auto& line : corrections) {
    const auto& v = line["value"];
    const auto* sent = written_by(v, "elevation_sequence");
    ASSERT_NE(sent, nullptr) << line.dump();
    EXPECT_EQ(v["elevation_deg"].get<double>(), sent->elevation_deg);
    EXPECT_EQ(v["telescope_id"], kTelescope);
    EXPECT_EQ(v["radiator_count"], 5) << "the paper's five feeds";
    EXPECT_EQ(v["g_m"].size(), 32u);
    EXPECT_EQ(v["in_range"], true);
  }

  // mao_status (transient-local, keyed by a char array): the service's own report.
  const auto statuses = spy_while("status", {"--domain", d, "--wait", "5", "echo", "mao_status", "--count", "1"}, [] {});
  ASSERT_EQ(statuses.size(), 1u);
  const auto& status = statuses[0]["value"];
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  EXPECT_EQ(status["service"], "homology") << status.dump();
  EXPECT_EQ(status["state"], "STATE_ENABLED");  // idl/mao.idl LifecycleState, by its literal name
  EXPECT_EQ(status["pid"].get<std::int64_t>(), homology.service_pid());
  EXPECT_EQ(status["host"], host);

  // A status reader as maoctl and mao-monitor have (one reader per service's
  // partition, status_partition.hpp): its other readers not matching the
  // service's status writer is by design. A writer of mao_elevation in a
  // misspelt telescope partition is a real mismatch with the service's reader.
  // (By hand as dds_layer::StatusReader makes them: its header cannot be
  // included beside builtin_topics.hpp, both name a TopicInfo.)
  const char* const status_services[] = {"controller", "actuator", "sensor-bridge", "homology", "scenario-player"};
  const Entity status_topic = checked(
      dds_create_topic(participant.get(), &mao_msg_ComponentStatus_desc, "mao_status", nullptr, nullptr), "topic");
  std::vector<Entity> status_subscribers, status_readers;  // readers deleted first
  for (const char* service : status_services) {
    mao::dds_layer::QosPtr sq(dds_create_qos(), &dds_delete_qos);
    dds_qset_partition1(sq.get(), (std::string(kTelescope) + ".status." + service).c_str());
    status_subscribers.push_back(checked(dds_create_subscriber(participant.get(), sq.get(), nullptr), "subscriber"));
    status_readers.push_back(
        checked(dds_create_reader(status_subscribers.back().get(), status_topic.get(), nullptr, nullptr), "reader"));
  }
  mao::dds_layer::QosPtr typo_pq(dds_create_qos(), &dds_delete_qos);
  dds_qset_partition1(typo_pq.get(), "nobeyama45");
  const Entity typo_publisher = checked(dds_create_publisher(participant.get(), typo_pq.get(), nullptr), "publisher");
  const Entity typo_writer = checked(dds_create_writer(typo_publisher.get(), topic.get(), wq.get(), nullptr), "writer");

  // The listing: the service's process, its endpoints' QoS, partition and tag.
  const auto listing_log = log_path("list");
  ServiceProcess list("mao-spy", {"--domain", d, "--wait", "2", "list", "--json"}, listing_log, 20);
  while (list.running()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::ifstream in(listing_log);
  const json l = json::parse(in);
  std::filesystem::remove(listing_log);
  std::string homology_guid;
  for (const auto& p : l["participants"]) {
    if (p["pid"] == std::to_string(homology.service_pid())) {
      homology_guid = p["guid"];
      EXPECT_EQ(std::filesystem::path(p["process"].get<std::string>()).filename(), "mao-homology");
      EXPECT_EQ(p["host"], host);
    }
  }
  ASSERT_FALSE(homology_guid.empty()) << l.dump(1);
  int checked_endpoints = 0;
  for (const auto& t : l["topics"]) {
    for (const auto& w : t["writers"]) {
      if (w["participant"] != homology_guid) continue;
      // Its status in a partition of its own (status_partition.hpp), the rest in the telescope's.
      const std::string partition = t["name"] == "mao_status" ? std::string(kTelescope) + ".status.homology" : kTelescope;
      EXPECT_EQ(w["qos"]["partitions"], json::array({partition})) << t["name"];
      if (t["name"] == "mao_homology") {
        EXPECT_EQ(w["qos"]["reliability"], "best-effort");
        EXPECT_EQ(w["qos"]["durability"], "volatile");
        EXPECT_EQ(w["qos"]["depth"], 1);
        ++checked_endpoints;
      } else if (t["name"] == "mao_status") {
        EXPECT_EQ(w["qos"]["reliability"], "reliable");
        EXPECT_EQ(w["qos"]["durability"], "transient-local");
        ++checked_endpoints;
      } else if (t["name"] == "mao_operator_ack") {
        EXPECT_EQ(w["qos"]["user_data"], mao::service::endpoint_tag(kTelescope, "homology"));
        ++checked_endpoints;
      }
    }
    // Only the misspelt partition is INCOMPATIBLE by partition: never a status pair.
    for (const char* side : {"writers", "readers"}) {
      for (const auto& e : t[side]) {
        for (const auto& bad : e["incompatible"]) {
          const bool typo = e["guid"] == guid_of(typo_writer.get()) || bad["guid"] == guid_of(typo_writer.get());
          EXPECT_TRUE(typo) << t["name"] << ": reported incompatible though by design: " << e.dump();
        }
      }
    }
    if (t["name"] == "mao_status") {
      for (const auto& w : t["writers"]) {
        if (w["participant"] != homology_guid) continue;
        // Matched by the observer's homology reader; its other four readers by design.
        std::size_t observer_matched = 0, observer_by_design = 0;
        for (const auto& m : w["matched"]) observer_matched += m["who"].get<std::string>().find("spy_mao_test") != std::string::npos;
        for (const auto& m : w["other_partition"]) observer_by_design += m["who"].get<std::string>().find("spy_mao_test") != std::string::npos;
        EXPECT_EQ(observer_matched, 1u) << w.dump();
        EXPECT_EQ(observer_by_design, std::size(status_services) - 1) << w.dump();
        EXPECT_TRUE(w["incompatible"].empty()) << w.dump();
        ++checked_endpoints;
      }
    }
    if (t["name"] == "mao_elevation") {
      for (const auto& w : t["writers"]) {
        if (w["guid"] == guid_of(typo_writer.get())) {
          bool homology_refused = false;
          for (const auto& bad : w["incompatible"]) {
            if (bad["who"].get<std::string>().rfind("mao-homology[", 0) != 0) continue;
            homology_refused = bad["reasons"].dump().find("partition: writer") != std::string::npos;
          }
          EXPECT_TRUE(homology_refused) << "a misspelt telescope partition must stay INCOMPATIBLE: " << w.dump();
          ++checked_endpoints;
          continue;
        }
        if (w["guid"] != guid_of(writer.get())) continue;
        bool homology_matched = false;
        for (const auto& m : w["matched"]) {
          if (m["who"].get<std::string>().rfind("mao-homology[", 0) == 0) homology_matched = true;
        }
        EXPECT_TRUE(homology_matched) << w.dump();
        ++checked_endpoints;
      }
    }
  }
  EXPECT_EQ(checked_endpoints, 6) << l.dump(1);
  EXPECT_EQ(homology.stop(), 0) << "clean stop";
}

}  // namespace
