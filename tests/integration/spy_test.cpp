// mao-spy (tools/mao_spy) as a process against writers and readers of types
// it has never seen: the test's own IDL types (compiled into this test only),
// ddsperf's, and mao's. Loopback DDS, domains 150-159, every process bounded
// by timeout(1).
//
// The expected values are the ones this test wrote, built again by hand as
// JSON; the expected matches are Cyclone's own (the test's readers'
// requested-incompatible-QoS and subscription-matched statuses).

#include <dds/dds.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "dds_layer/builtin_topics.hpp"
#include "dds_layer/entity.hpp"
#include "service/endpoint_tag.hpp"
#include "sample_json.hpp"
#include "service_process.hpp"
#include "spy_test_types.h"

namespace {

using json = nlohmann::json;
using mao::testing::ServiceProcess;

struct SpyRun {
  int rc = -1;
  std::string out;
  std::string err;
};

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs mao-spy with `args`, bounded by `bound_s`.
SpyRun spy(const std::vector<std::string>& args, int bound_s = 20) {
  const auto dir = std::filesystem::temp_directory_path() / ("mao_spy_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::string cmd = "timeout -s KILL " + std::to_string(bound_s) + " " + std::string(MAO_BINARY_DIR) + "/bin/mao-spy";
  for (const auto& a : args) cmd += " '" + a + "'";
  cmd += " > " + (dir / "out").string() + " 2> " + (dir / "err").string();
  const int status = std::system(cmd.c_str());
  SpyRun r;
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(dir / "out");
  r.err = slurp(dir / "err");
  std::filesystem::remove_all(dir);
  return r;
}

std::vector<json> lines(const std::string& text) {
  std::vector<json> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) out.push_back(json::parse(line));
  }
  return out;
}

mao::dds_layer::QosPtr qos() { return mao::dds_layer::QosPtr(dds_create_qos(), &dds_delete_qos); }

// Reliable, transient-local, keep last 1 per instance: mao-spy, joining
// later, gets every instance's sample from the writer's history.
mao::dds_layer::QosPtr latched() {
  auto q = qos();
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
  return q;
}

std::string guid_of(dds_entity_t e) {
  dds_guid_t g;
  EXPECT_EQ(dds_get_guid(e, &g), DDS_RETCODE_OK);
  return mao::dds_layer::guid_text(g);
}

// Plain Cyclone entities (RAII): the test is a DDS application that is not mao.
using mao::dds_layer::Entity;
Entity check_entity(dds_entity_t e, const char* what) {
  if (e < 0) throw std::runtime_error(std::string(what) + ": " + dds_strretcode(e));
  return Entity(e);
}
Entity participant_on(int domain) { return check_entity(dds_create_participant(domain, nullptr, nullptr), "participant"); }
Entity topic_of(const Entity& p, const dds_topic_descriptor_t& d, const char* name) {
  return check_entity(dds_create_topic(p.get(), &d, name, nullptr, nullptr), name);
}
Entity writer_of(const Entity& p, const Entity& t, const dds_qos_t* q) {
  return check_entity(dds_create_writer(p.get(), t.get(), q, nullptr), "writer");
}

constexpr dds_time_t kStamp = 1'700'000'000'123'456'789;

template <class T>
const json* by_key(const std::vector<json>& samples, const char* key, const T& value) {
  for (const auto& s : samples) {
    if (s["value"][key] == value) return &s;
  }
  return nullptr;
}

class SpyTest : public ::testing::Test {
 protected:
  void SetUp() override { mao::testing::use_loopback_dds(); }
};

TEST_F(SpyTest, EveryMemberKindOfAnUnseenTypeIsPrintedAsWritten) {
  const int domain = 150;
  const Entity participant = participant_on(domain);
  const Entity topic = topic_of(participant, spytest_Everything_desc, "spy_everything");
  const Entity writer = writer_of(participant, topic, latched().get());

  double samples[] = {0.25, 1e300, -3.5};
  spytest_Point path[] = {{1, 2}, {3, 4}};
  char tag_a[] = "a";
  char tag_b[] = "b \"quoted\"\n";
  char* tags[] = {tag_a, tag_b};
  char text[] = "hello, world";
  spytest_Everything s{};
  std::strcpy(s.station, "MAO-45");
  s.id = 7;
  s.flag = true;
  s.letter = 'q';
  s.small = 200;
  s.i16 = -1234;
  s.u16 = 65000;
  s.i32 = -2'000'000'000;
  s.u32 = 4'000'000'000u;
  s.i64 = -9'000'000'000'000'000'000;
  s.u64 = 18'000'000'000'000'000'000u;
  s.f32 = 0.1f;
  s.f64 = -2.75e-7;
  s.text = text;
  std::strcpy(s.bounded, "fifteen chars!!");
  s.mode = spytest_TRACKING;
  s.origin = {1.5, -2.5};
  s.corners[0] = {0, 0};
  s.corners[1] = {1, 0};
  s.corners[2] = {0, 1};
  for (int i = 0; i < 6; ++i) s.matrix[i / 3][i % 3] = i + 1;
  s.samples = {3, 3, samples, false};
  s.path = {2, 2, path, false};
  s.tags = {2, 2, tags, false};
  ASSERT_EQ(dds_write_ts(writer.get(), &s, kStamp), DDS_RETCODE_OK);
  // A second instance: NaN (JSON has none: null), empty strings and sequences.
  spytest_Everything t{};
  std::strcpy(t.station, "B");
  t.id = 8;
  t.f64 = std::numeric_limits<double>::quiet_NaN();
  char empty[] = "";
  t.text = empty;
  t.mode = spytest_FAULTED;
  ASSERT_EQ(dds_write_ts(writer.get(), &t, kStamp + 1), DDS_RETCODE_OK);

  const SpyRun r = spy({"--domain", std::to_string(domain), "echo", "spy_everything", "--count", "2"});
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto got = lines(r.out);
  ASSERT_EQ(got.size(), 2u) << r.out;
  const json* first = by_key(got, "id", 7);
  const json* second = by_key(got, "id", 8);
  ASSERT_NE(first, nullptr) << r.out;
  ASSERT_NE(second, nullptr) << r.out;

  const json expected = json::parse(R"({
    "station": "MAO-45", "id": 7, "flag": true, "letter": "q", "small": 200,
    "i16": -1234, "u16": 65000, "i32": -2000000000, "u32": 4000000000,
    "i64": -9000000000000000000, "u64": 18000000000000000000,
    "f32": 0.10000000149011612, "f64": -2.75e-7,
    "text": "hello, world", "bounded": "fifteen chars!!", "mode": "TRACKING",
    "origin": {"x": 1.5, "y": -2.5},
    "corners": [{"x": 0.0, "y": 0.0}, {"x": 1.0, "y": 0.0}, {"x": 0.0, "y": 1.0}],
    "matrix": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
    "samples": [0.25, 1e300, -3.5],
    "path": [{"x": 1.0, "y": 2.0}, {"x": 3.0, "y": 4.0}],
    "tags": ["a", "b \"quoted\"\n"]
  })");
  EXPECT_EQ((*first)["value"], expected) << (*first)["value"].dump();
  // float 0.1f is 0.100000001490116119384765625 exactly; printed as that double.
  EXPECT_EQ((*first)["value"]["f32"].get<double>(), static_cast<double>(0.1f));
  EXPECT_EQ((*first)["topic"], "spy_everything");
  EXPECT_EQ((*first)["type"], "spytest::Everything");
  EXPECT_EQ((*first)["source_timestamp_ns"].get<std::int64_t>(), kStamp);
  EXPECT_EQ((*first)["writer"], guid_of(writer.get()));
  EXPECT_EQ((*first)["instance_state"], "alive");

  EXPECT_EQ((*second)["value"]["f64"], nullptr);
  EXPECT_EQ((*second)["value"]["text"], "");
  EXPECT_EQ((*second)["value"]["mode"], "FAULTED");
  EXPECT_EQ((*second)["value"]["samples"], json::array());
  EXPECT_EQ((*second)["value"]["station"], "B");
  EXPECT_EQ((*second)["source_timestamp_ns"].get<std::int64_t>(), kStamp + 1);

  // The type as discovered: names, keys, enum literals, nested structs.
  const SpyRun ty = spy({"--domain", std::to_string(domain), "type", "spy_everything"});
  ASSERT_EQ(ty.rc, 0) << ty.err;
  const json type = json::parse(ty.out);
  EXPECT_EQ(type["type"]["name"], "spytest::Everything");
  EXPECT_EQ(type["type"]["extensibility"], "final");
  EXPECT_EQ(type["type"]["members"][0]["name"], "station");
  EXPECT_EQ(type["type"]["members"][0]["key"], true);
  EXPECT_EQ(type["type"]["members"][15]["type"]["literals"], json::parse(R"({"IDLE":0,"TRACKING":1,"FAULTED":2})"));
  EXPECT_EQ(type["nested"]["spytest::Point"]["members"][1]["name"], "y");
}

TEST_F(SpyTest, AppendableMutableOptionalAndUnionMembersArePrinted) {
  const int domain = 151;
  const Entity participant = participant_on(domain);
  const Entity evolving_topic = topic_of(participant, spytest_Evolving_desc, "spy_evolving");
  const Entity flexible_topic = topic_of(participant, spytest_Flexible_desc, "spy_flexible");
  const Entity union_topic = topic_of(participant, spytest_WithUnion_desc, "spy_union");
  const Entity evolving = writer_of(participant, evolving_topic, latched().get());
  const Entity flexible = writer_of(participant, flexible_topic, latched().get());
  const Entity with_union = writer_of(participant, union_topic, latched().get());

  spytest_Mode history[] = {spytest_IDLE, spytest_FAULTED, spytest_TRACKING};
  char name[] = "alpha";
  spytest_Evolving e{name, 3, {3, 3, history, false}};
  ASSERT_EQ(dds_write(evolving.get(), &e), DDS_RETCODE_OK);

  double maybe = 2.5;
  char note_x[] = "x";
  char note_y[] = "y";
  spytest_Flexible f1{1, &maybe, note_x};
  spytest_Flexible f2{2, nullptr, note_y};
  ASSERT_EQ(dds_write(flexible.get(), &f1), DDS_RETCODE_OK);
  ASSERT_EQ(dds_write(flexible.get(), &f2), DDS_RETCODE_OK);

  char label[] = "lbl";
  spytest_WithUnion u1{};
  u1.id = 1;
  u1.choice._d = 1;
  u1.choice._u.value = 3.25;
  spytest_WithUnion u2{};
  u2.id = 2;
  u2.choice._d = 2;
  u2.choice._u.label = label;
  spytest_WithUnion u3{};
  u3.id = 3;
  u3.choice._d = 9;  // the default case
  u3.choice._u.where = {4.0, -4.0};
  for (const auto* u : {&u1, &u2, &u3}) ASSERT_EQ(dds_write(with_union.get(), u), DDS_RETCODE_OK);

  const std::string d = std::to_string(domain);
  const SpyRun re = spy({"--domain", d, "echo", "spy_evolving", "--count", "1"});
  ASSERT_EQ(re.rc, 0) << re.err;
  EXPECT_EQ(lines(re.out).at(0)["value"],
            json::parse(R"({"name":"alpha","count":3,"history":["IDLE","FAULTED","TRACKING"]})"));

  const SpyRun rf = spy({"--domain", d, "echo", "spy_flexible", "--count", "2"});
  ASSERT_EQ(rf.rc, 0) << rf.err;
  const auto flex = lines(rf.out);
  ASSERT_EQ(flex.size(), 2u);
  EXPECT_EQ(by_key(flex, "id", 1)->at("value"), json::parse(R"({"id":1,"maybe":2.5,"note":"x"})"));
  EXPECT_EQ(by_key(flex, "id", 2)->at("value"), json::parse(R"({"id":2,"maybe":null,"note":"y"})"));

  const SpyRun ru = spy({"--domain", d, "echo", "spy_union", "--count", "3"});
  ASSERT_EQ(ru.rc, 0) << ru.err;
  const auto unions = lines(ru.out);
  ASSERT_EQ(unions.size(), 3u);
  EXPECT_EQ(by_key(unions, "id", 1)->at("value")["choice"], json::parse(R"({"discriminator":1,"value":3.25})"));
  EXPECT_EQ(by_key(unions, "id", 2)->at("value")["choice"], json::parse(R"({"discriminator":2,"label":"lbl"})"));
  EXPECT_EQ(by_key(unions, "id", 3)->at("value")["choice"],
            json::parse(R"({"discriminator":9,"where":{"x":4.0,"y":-4.0}})"));
}

TEST_F(SpyTest, ListingShowsProcessQosUserDataAndWhichPolicyIsIncompatible) {
  const int domain = 152;
  const Entity participant = participant_on(domain);
  const Entity topic = topic_of(participant, spytest_Evolving_desc, "spy_qos");
  // The writer: best effort, 100 ms deadline, partition "p", tagged as mao's shell tags.
  auto wq = qos();
  dds_qset_reliability(wq.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_deadline(wq.get(), DDS_MSECS(100));
  const char* p[] = {"p"};
  dds_qset_partition(wq.get(), 1, p);
  const std::string tag = mao::service::endpoint_tag("t1", "probe");
  dds_qset_userdata(wq.get(), tag.data(), tag.size());
  const Entity writer = writer_of(participant, topic, wq.get());
  auto reader_with = [&](auto&& set) {
    auto q = qos();
    dds_qset_partition(q.get(), 1, p);
    set(q.get());
    return mao::dds_layer::Entity(dds_create_reader(participant.get(), topic.get(), q.get(), nullptr));
  };
  const auto compatible = reader_with([](dds_qos_t* q) { dds_qset_deadline(q, DDS_MSECS(200)); });
  const auto wants_reliable = reader_with([](dds_qos_t* q) { dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, 0); });
  const auto shorter_deadline = reader_with([](dds_qos_t* q) { dds_qset_deadline(q, DDS_MSECS(50)); });
  // The reader in another partition has a participant of its own: a
  // partition difference where a sibling reader of the same participant
  // matches is by design (the per-service status partitions) and listed as
  // other_partition, not incompatible; a stranger's misspelt partition is a
  // real mismatch.
  const Entity stranger = participant_on(domain);
  const Entity stranger_topic = topic_of(stranger, spytest_Evolving_desc, "spy_qos");
  const auto other_partition = [&] {
    auto q = qos();
    const char* other[] = {"other"};
    dds_qset_partition(q.get(), 1, other);
    return mao::dds_layer::Entity(dds_create_reader(stranger.get(), stranger_topic.get(), q.get(), nullptr));
  }();

  const SpyRun r = spy({"--domain", std::to_string(domain), "--wait", "2", "list", "--json"});
  ASSERT_EQ(r.rc, 0) << r.err;
  const json l = json::parse(r.out);

  // Cyclone's own verdicts on this side, the independent reference.
  dds_requested_incompatible_qos_status_t st;
  ASSERT_EQ(dds_get_requested_incompatible_qos_status(wants_reliable.get(), &st), DDS_RETCODE_OK);
  EXPECT_EQ(st.last_policy_id, DDS_RELIABILITY_QOS_POLICY_ID);
  ASSERT_EQ(dds_get_requested_incompatible_qos_status(shorter_deadline.get(), &st), DDS_RETCODE_OK);
  EXPECT_EQ(st.last_policy_id, DDS_DEADLINE_QOS_POLICY_ID);
  dds_subscription_matched_status_t m;
  ASSERT_EQ(dds_get_subscription_matched_status(compatible.get(), &m), DDS_RETCODE_OK);
  EXPECT_EQ(m.current_count, 1u);
  ASSERT_EQ(dds_get_subscription_matched_status(other_partition.get(), &m), DDS_RETCODE_OK);
  EXPECT_EQ(m.current_count, 0u);

  const json* me = nullptr;
  for (const auto& pp : l["participants"]) {
    if (pp["pid"] == std::to_string(::getpid()) && pp["guid"] == guid_of(participant.get())) me = &pp;
  }
  ASSERT_NE(me, nullptr) << r.out;
  EXPECT_EQ(std::filesystem::path((*me)["process"].get<std::string>()).filename(), "spy_test");
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  EXPECT_EQ((*me)["host"], host);
  EXPECT_EQ((*me)["guid"], guid_of(participant.get()));

  const json* t = nullptr;
  for (const auto& tt : l["topics"]) {
    if (tt["name"] == "spy_qos") t = &tt;
  }
  ASSERT_NE(t, nullptr) << r.out;
  EXPECT_EQ((*t)["types"], json::array({"spytest::Evolving"}));
  ASSERT_EQ((*t)["writers"].size(), 1u);
  ASSERT_EQ((*t)["readers"].size(), 4u);
  const json& w = (*t)["writers"][0];
  EXPECT_EQ(w["guid"], guid_of(writer.get()));
  EXPECT_EQ(w["qos"]["reliability"], "best-effort");
  EXPECT_EQ(w["qos"]["deadline_ns"], 100'000'000);
  EXPECT_EQ(w["qos"]["partitions"], json::array({"p"}));
  EXPECT_EQ(w["qos"]["user_data"], "mao-shell telescope=t1 component=probe");
  ASSERT_EQ(w["matched"].size(), 1u);
  EXPECT_EQ(w["matched"][0]["guid"], guid_of(compatible.get()));
  ASSERT_EQ(w["incompatible"].size(), 3u);
  auto reasons_for = [&](dds_entity_t reader) {
    for (const auto& bad : w["incompatible"]) {
      if (bad["guid"] == guid_of(reader)) return bad["reasons"].dump();
    }
    return std::string("(not listed)");
  };
  EXPECT_EQ(reasons_for(wants_reliable.get()), R"(["reliability: writer best-effort < reader reliable"])");
  EXPECT_EQ(reasons_for(shorter_deadline.get()), R"(["deadline: writer 100 ms > reader 50 ms"])");
  EXPECT_EQ(reasons_for(other_partition.get()), R"x(["partition: writer \"p\", reader \"other\" (no common name)"])x");

  // The table says the same in words.
  const SpyRun table = spy({"--domain", std::to_string(domain), "--wait", "2", "list"});
  ASSERT_EQ(table.rc, 0) << table.err;
  EXPECT_NE(table.out.find("spy_qos  [spytest::Evolving]  1 writer(s), 4 reader(s)"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("INCOMPATIBLE with spy_test[" + std::to_string(::getpid()) + "]@" + host +
                           " (reliability: writer best-effort < reader reliable)"),
            std::string::npos)
      << table.out;
  EXPECT_NE(table.out.find("user_data \"mao-shell telescope=t1 component=probe\""), std::string::npos) << table.out;
}

TEST_F(SpyTest, DecodesDdsperfsTypesItHasNeverSeen) {
  const int domain = 153;
  const auto log = std::filesystem::temp_directory_path() / ("spy_ddsperf_" + std::to_string(::getpid()) + ".log");
  ServiceProcess ddsperf("/usr/bin/ddsperf", {"-i", std::to_string(domain), "-T", "S256", "pub", "50Hz"}, log, 30);
  const std::string d = std::to_string(domain);

  const SpyRun r = spy({"--domain", d, "--wait", "5", "echo", "DDSPerfRDataS256", "--count", "5"});
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto got = lines(r.out);
  ASSERT_EQ(got.size(), 5u) << r.out;
  // ddsperf's Struct256: 16 Struct16 members (each 16 octets, junk, seq, keyval), then junk, seq, keyval.
  for (std::size_t i = 0; i < got.size(); ++i) {
    const json& v = got[i]["value"];
    EXPECT_EQ(got[i]["type"], "Struct256");
    ASSERT_TRUE(v.contains("struct16f")) << v.dump();
    ASSERT_TRUE(v["struct160"].contains("structf")) << v.dump();
    EXPECT_EQ(v["keyval"], 0) << "one key value by default (-n)";
    if (i > 0) {
      EXPECT_EQ(v["seq"].get<std::uint32_t>(), got[i - 1]["value"]["seq"].get<std::uint32_t>() + 1);
    }
    EXPECT_EQ(got[i]["writer"], got[0]["writer"]);
  }

  const SpyRun l = spy({"--domain", d, "--wait", "2", "list", "--json"});
  ASSERT_EQ(l.rc, 0) << l.err;
  const json listing = json::parse(l.out);
  const std::string pid = std::to_string(ddsperf.service_pid());
  bool found_participant = false;
  for (const auto& p : listing["participants"]) {
    if (p["pid"] == pid) {
      found_participant = true;
      EXPECT_EQ(std::filesystem::path(p["process"].get<std::string>()).filename(), "ddsperf");
    }
  }
  EXPECT_TRUE(found_participant) << l.out;
  bool found_writer = false;
  for (const auto& t : listing["topics"]) {
    if (t["name"] != "DDSPerfRDataS256") continue;
    for (const auto& w : t["writers"]) {
      found_writer = true;
      EXPECT_EQ(w["guid"], got[0]["writer"]);
      EXPECT_EQ(w["qos"]["reliability"], "reliable") << "ddsperf is reliable unless -u";
      EXPECT_TRUE(w["type_information"].get<bool>());
    }
  }
  EXPECT_TRUE(found_writer) << l.out;
}

TEST_F(SpyTest, BadArgumentsAndUnbuildableTypesGetClearErrors) {
  const int domain = 154;
  SpyRun r = spy({});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("mao-spy: A subcommand is required"), std::string::npos) << r.err;
  r = spy({"--domain", "999", "list"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("--domain"), std::string::npos) << r.err;
  r = spy({"--wait", "-1", "list"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("--wait: -1 is out of range: allowed 0.001 .. 3600 s"), std::string::npos) << r.err;
  r = spy({"echo"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("topic is required"), std::string::npos) << r.err;
  r = spy({"--dds-config", "/nonexistent.xml", "list"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("/nonexistent.xml"), std::string::npos) << r.err;

  r = spy({"--domain", std::to_string(domain), "--wait", "0.5", "echo", "no_such_topic"});
  EXPECT_EQ(r.rc, 4);
  EXPECT_NE(r.err.find("no writer or reader of topic 'no_such_topic'"), std::string::npos) << r.err;

  // A key that is a bounded string: Cyclone 0.10.2 cannot rebuild the type.
  const Entity participant = participant_on(domain);
  const Entity topic = topic_of(participant, spytest_BoundedKey_desc, "spy_bounded_key");
  const Entity writer = writer_of(participant, topic, latched().get());
  r = spy({"--domain", std::to_string(domain), "echo", "spy_bounded_key", "--count", "1"});
  EXPECT_EQ(r.rc, 6);
  EXPECT_NE(r.err.find("cannot rebuild type spytest::BoundedKey of topic 'spy_bounded_key' from its type "
                       "information: dds_create_topic_descriptor: "),
            std::string::npos)
      << r.err;
  // Its shape still comes from the TypeObject.
  r = spy({"--domain", std::to_string(domain), "type", "spy_bounded_key"});
  EXPECT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("\"string<31>\""), std::string::npos) << r.out;
}

// Without a complete TypeObject (a peer sending only MINIMAL type
// information) names cannot be had: members are named by position, enums
// are their integers, char arrays their codes. The ops here are idlc's
// (the same opcode format the type builder emits).
TEST(SpySampleJson, WithoutTypeObjectMembersAreNamedByPosition) {
  spytest_Point p{1.5, -2.5};
  EXPECT_EQ(json(mao::spy::sample_to_json(spytest_Point_desc.m_ops, &p, nullptr)),
            json::parse(R"({"m0":1.5,"m1":-2.5})"));
  spytest_Everything s{};
  std::strcpy(s.station, "AB");
  s.id = -3;
  s.mode = spytest_FAULTED;
  char empty[] = "";
  s.text = empty;
  const json j = mao::spy::sample_to_json(spytest_Everything_desc.m_ops, &s, nullptr);
  ASSERT_EQ(j.size(), 22u) << j.dump();
  EXPECT_EQ(j["m0"], json::parse("[65,66,0,0,0,0,0,0]"));
  EXPECT_EQ(j["m1"], -3);
  EXPECT_EQ(j["m15"], 2);
  EXPECT_EQ(j["m16"], json::parse(R"({"m0":0.0,"m1":0.0})"));
}

}  // namespace
