// Tests of the thin Cyclone DDS layer: the QoS profiles, the topic table
// against the IDL, typed readers / writers (RAII ownership, owned buffers,
// the name, type and QoS each is created with), and where handlers run
// (the io_context thread for tools; for services the delivering thread
// under the Dispatcher's lock). Loopback-only configuration, a domain id per test.

#include <gtest/gtest.h>

#include <boost/asio/io_context.hpp>
#include <atomic>
#include <boost/asio/steady_timer.hpp>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <ostream>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "dds_layer/domain.hpp"
#include "dds_layer/endpoints.hpp"
#include "dds_layer/status_partition.hpp"
#include "mao.h"
#include "service_process.hpp"

namespace mao::dds_layer {
namespace {

using namespace std::chrono_literals;

// Runs io until pred() or the timeout.
bool run_until(boost::asio::io_context& io, const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!pred() && std::chrono::steady_clock::now() < end) {
    io.run_for(5ms);
    io.restart();
  }
  return pred();
}

// The policies every profile sets, as read from a QoS.
struct Policies {
  dds_reliability_kind_t reliability{};
  dds_durability_kind_t durability{};
  dds_history_kind_t history{};
  int32_t depth = 0;
  bool operator==(const Policies&) const = default;
};
void PrintTo(const Policies& p, std::ostream* os) {
  *os << "reliability " << p.reliability << " durability " << p.durability << " history " << p.history << " depth "
      << p.depth;
}
Policies policies_of(const dds_qos_t* qos) {
  Policies p;
  dds_duration_t blocking = 0;
  EXPECT_TRUE(dds_qget_reliability(qos, &p.reliability, &blocking));
  EXPECT_TRUE(dds_qget_durability(qos, &p.durability));
  EXPECT_TRUE(dds_qget_history(qos, &p.history, &p.depth));
  return p;
}

TEST(QosProfiles, EachProfileHasItsPolicies) {
  struct Expect {
    QosProfile profile;
    dds_reliability_kind_t reliability;
    dds_durability_kind_t durability;
    int32_t depth;
  };
  for (const auto& e : {Expect{QosProfile::kSensorStream, DDS_RELIABILITY_BEST_EFFORT, DDS_DURABILITY_VOLATILE, 1},
                        Expect{QosProfile::kCommand, DDS_RELIABILITY_RELIABLE, DDS_DURABILITY_VOLATILE, 1},
                        Expect{QosProfile::kLatchedState, DDS_RELIABILITY_RELIABLE, DDS_DURABILITY_TRANSIENT_LOCAL, 1},
                        Expect{QosProfile::kOperatorCommand, DDS_RELIABILITY_RELIABLE, DDS_DURABILITY_VOLATILE, 32}}) {
    const auto sut = make_qos(e.profile, 25ms);
    EXPECT_EQ(policies_of(sut.get()), (Policies{e.reliability, e.durability, DDS_HISTORY_KEEP_LAST, e.depth}))
        << to_string(e.profile);
    dds_duration_t deadline = 0;
    ASSERT_TRUE(dds_qget_deadline(sut.get(), &deadline));
    EXPECT_EQ(deadline, DDS_MSECS(25)) << to_string(e.profile);
  }
  // No deadline asked: none set (never a deadline of 0).
  dds_duration_t deadline = 0;
  const auto none = make_qos(QosProfile::kCommand);
  EXPECT_FALSE(dds_qget_deadline(none.get(), &deadline) && deadline != DDS_INFINITY);
}

// Waits until `writer` has matched a reader.
bool wait_matched(dds_entity_t writer) {
  for (int i = 0; i < 400; ++i) {
    dds_publication_matched_status_t s;
    dds_get_publication_matched_status(writer, &s);
    if (s.current_count > 0) return true;
    std::this_thread::sleep_for(5ms);
  }
  return false;
}

QosPtr deep_command_qos() {
  auto qos = make_qos(QosProfile::kCommand);
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 10);
  return qos;
}

TEST(DdsLayer, OwnsEntitiesAndTakesIntoItsBuffers) {
  testing::use_loopback_dds();
  Participant participant(21, "t");
  Reader<mao_msg_Elevation, 4> reader(participant, deep_command_qos(), "test_elevation");
  Writer<mao_msg_Elevation> writer(participant, deep_command_qos(), "test_elevation");
  EXPECT_EQ(reader.topic_name(), "test_elevation");
  const dds_entity_t writer_handle = writer.get();
  const dds_entity_t topic_handle = dds_get_topic(writer_handle);
  // Wait for the local match, then write 6 samples (more than the batch of 4).
  ASSERT_TRUE(wait_matched(writer.get()));
  for (int k = 1; k <= 6; ++k) {
    mao_msg_Elevation e{};
    std::strcpy(e.telescope_id, "t");
    e.sequence_number = static_cast<std::uint64_t>(k);
    e.elevation_deg = 10.0 * k;
    ASSERT_EQ(writer.write(e), DDS_RETCODE_OK);
  }
  std::vector<double> got;
  for (int i = 0; i < 200 && got.size() < 6; ++i) {
    reader.take_each([&](const mao_msg_Elevation& e) { got.push_back(e.elevation_deg); });
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_EQ(got.size(), 6U);
  EXPECT_EQ(got.front(), 10.0);
  EXPECT_EQ(got.back(), 60.0);
  // Moving transfers ownership; destruction deletes the writer and its topic.
  {
    Writer<mao_msg_Elevation> moved = std::move(writer);
    EXPECT_EQ(writer.get(), 0);
    EXPECT_EQ(moved.get(), writer_handle);
  }
  EXPECT_LT(dds_get_parent(writer_handle), 0) << "the writer outlived its owner";
  EXPECT_LT(dds_get_parent(topic_handle), 0) << "the writer's topic outlived it";
}

// Telescopes are separated by partitions (idl/mao.idl): a participant's
// writers and readers are in the partition named after its telescope, so a
// reader of another telescope never matches and never gets a sample, while
// one of the same telescope (another participant) does. Domain 140.
TEST(DdsLayer, ATelescopesPartitionSeparatesItsTopicsFromAnotherTelescopes) {
  testing::use_loopback_dds();
  Participant writer_side(140, "scope-a");
  Participant same(140, "scope-a");
  Participant other(140, "scope-b");
  ASSERT_EQ(writer_side.partition(), "scope-a");
  Writer<mao_msg_Elevation> writer(writer_side, make_qos(QosProfile::kCommand));
  Reader<mao_msg_Elevation> same_reader(same, make_qos(QosProfile::kCommand));
  Reader<mao_msg_Elevation> other_reader(other, make_qos(QosProfile::kCommand));
  dds_publication_matched_status_t matched{};
  for (int i = 0; i < 400 && matched.current_count < 1; ++i) {
    std::this_thread::sleep_for(5ms);
    dds_get_publication_matched_status(writer.get(), &matched);
  }
  ASSERT_EQ(matched.current_count, 1U) << "the same telescope's reader did not match";
  std::this_thread::sleep_for(200ms);  // time for a wrong match with scope-b to show
  dds_get_publication_matched_status(writer.get(), &matched);
  EXPECT_EQ(matched.current_count, 1U) << "a reader of another telescope matched";
  mao_msg_Elevation e{};
  std::strcpy(e.telescope_id, "scope-a");
  e.sequence_number = 1;
  e.elevation_deg = 42.0;
  ASSERT_EQ(writer.write(e), DDS_RETCODE_OK);
  int same_got = 0, other_got = 0;
  for (int i = 0; i < 200 && same_got == 0; ++i) {
    same_got += same_reader.take_each([](const mao_msg_Elevation& s) { EXPECT_EQ(s.elevation_deg, 42.0); });
    std::this_thread::sleep_for(5ms);
  }
  other_got = other_reader.take_each([](const mao_msg_Elevation&) {});
  EXPECT_EQ(same_got, 1);
  EXPECT_EQ(other_got, 0);
  EXPECT_THROW(Participant(140, ""), std::invalid_argument);
}

TEST(DdsLayer, IncompatibleQosIsReportedOnTheIoContext) {
  testing::use_loopback_dds();
  boost::asio::io_context io;
  Participant participant(22, "t");
  std::uint32_t reader_policy = 0, writer_policy = 0;
  std::thread::id handler_thread;
  // The reader requests a 10 ms deadline, the writer offers only 100 ms.
  Reader<mao_msg_Elevation> reader(Context(participant, io),
                                   {.incompatible_qos =
                                        [&](std::uint32_t p) {
                                          reader_policy = p;
                                          handler_thread = std::this_thread::get_id();
                                        }},
                                   topic_qos<mao_msg_Elevation>(10ms));
  Writer<mao_msg_Elevation> writer(Context(participant, io),
                                   {.incompatible_qos = [&](std::uint32_t p) { writer_policy = p; }},
                                   topic_qos<mao_msg_Elevation>(100ms));
  ASSERT_TRUE(run_until(io, [&] { return reader_policy != 0 && writer_policy != 0; }, 3000ms));
  EXPECT_EQ(reader_policy, static_cast<std::uint32_t>(DDS_DEADLINE_QOS_POLICY_ID));
  EXPECT_EQ(writer_policy, static_cast<std::uint32_t>(DDS_DEADLINE_QOS_POLICY_ID));
  EXPECT_EQ(handler_thread, std::this_thread::get_id());  // posted, not run on Cyclone's thread
}

TEST(DdsLayer, DeadlineMissedAfterTheFirstSampleAndDataEventsArePosted) {
  testing::use_loopback_dds();
  boost::asio::io_context io;
  Participant participant(23, "t");
  int samples = 0, takes = 0;
  std::uint32_t misses = 0;
  std::thread::id sample_thread;
  Reader<mao_msg_Elevation> reader(Context(participant, io),
                                   {.sample =
                                        [&](const mao_msg_Elevation& e) {
                                          EXPECT_EQ(e.elevation_deg, 33.0);
                                          sample_thread = std::this_thread::get_id();
                                          ++samples;
                                        },
                                    .taken = [&] { ++takes; },
                                    .deadline_missed = [&](std::uint32_t total) { misses = total; }},
                                   make_qos(QosProfile::kCommand, 50ms));
  Writer<mao_msg_Elevation> writer(participant, make_qos(QosProfile::kCommand, 50ms));
  ASSERT_TRUE(wait_matched(writer.get()));
  // Cyclone 0.10 reports a missed deadline only after a first sample.
  mao_msg_Elevation e{};
  std::strcpy(e.telescope_id, "t");
  e.elevation_deg = 33.0;
  ASSERT_EQ(writer.write(e), DDS_RETCODE_OK);
  ASSERT_TRUE(run_until(io, [&] { return samples > 0 && misses > 0; }, 3000ms))
      << "samples " << samples << ", deadline misses " << misses;
  EXPECT_EQ(samples, 1);
  EXPECT_EQ(takes, 1);  // after the take that had the sample
  EXPECT_EQ(sample_thread, std::this_thread::get_id());  // the io_context's
}

TEST(DdsLayer, DispatcherRunsDataHandlersOnTheDeliveringThreadUnderTheLockOnlyWhileOpen) {
  // A service's Reader<T>: each sample is handled at once on the thread that
  // delivers it (never posted to the io_context, which this test never
  // runs), under the io_context's Dispatcher lock; a sample that arrives
  // before open() is handled at open(); none after close(). The writer is in
  // this process, so Cyclone delivers on the writing thread: a thread of its own.
  testing::use_loopback_dds();
  boost::asio::io_context io;
  Dispatcher& dispatcher = Dispatcher::of(io);
  EXPECT_EQ(&dispatcher, &Dispatcher::of(io));  // one per io_context
  Participant participant(26, "t");
  std::atomic<int> calls{0};
  std::thread::id handler_thread;
  Reader<mao_msg_Elevation> reader(Context(participant, dispatcher), {.sample =
                                                                          [&](const mao_msg_Elevation&) {
                                                                            handler_thread = std::this_thread::get_id();
                                                                            ++calls;
                                                                          }},
                                   make_qos(QosProfile::kCommand));
  Writer<mao_msg_Elevation> writer(participant, make_qos(QosProfile::kCommand));
  ASSERT_TRUE(wait_matched(writer.get()));
  mao_msg_Elevation e{};
  std::strcpy(e.telescope_id, "t");
  std::thread::id writer_thread;
  auto write_on_a_thread = [&] {
    return std::thread([&] {
      writer_thread = std::this_thread::get_id();
      EXPECT_EQ(writer.write(e), DDS_RETCODE_OK);
    });
  };
  // Before open: deferred to open(), which runs it on the calling thread.
  write_on_a_thread().join();
  EXPECT_EQ(calls, 0);
  dispatcher.open();
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(handler_thread, std::this_thread::get_id());
  // Open: at once, on the delivering thread.
  write_on_a_thread().join();
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(handler_thread, writer_thread);
  // The handler takes the lock: while an io-thread handler runs, delivery waits.
  std::atomic<bool> holding{false}, release{false};
  std::thread io_thread([&] {
    dispatcher.run([&] {
      holding = true;
      while (!release) std::this_thread::sleep_for(1ms);
    });
  });
  while (!holding) std::this_thread::sleep_for(1ms);
  auto blocked = write_on_a_thread();
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(calls, 2);
  release = true;
  io_thread.join();
  blocked.join();
  EXPECT_EQ(calls, 3);
  // Closed: dropped, and io-thread handlers no longer run.
  dispatcher.close();
  write_on_a_thread().join();
  EXPECT_EQ(calls, 3);
  bool ran = false;
  dispatcher.guarded([&] { ran = true; })();
  EXPECT_FALSE(ran);
}

// The topic table (topic_traits.hpp) is the IDL's: every struct of
// idl/mao.idl is a topic, named in its comment ('Topic "mao_epl"'), and the
// table has each once with that name and that type. No DDS.
TEST(TopicTable, IsTheIdlsTopics) {
  std::ifstream in(std::string(MAO_SOURCE_DIR) + "/idl/mao.idl");
  ASSERT_TRUE(in) << "idl/mao.idl";
  std::map<std::string, std::string> idl;  // type name -> topic name
  std::string comment, line;
  const std::regex struct_line(R"(^\s*(?:@\w+\s+)*struct\s+(\w+)\s*\{)");
  const std::regex topic_named(R"(Topic\s+\"(\w+)\")");
  while (std::getline(in, line)) {
    std::smatch m;
    const auto first = line.find_first_not_of(' ');
    if (first != std::string::npos && line.compare(first, 2, "//") == 0) {
      comment += " " + line.substr(first + 2);
    } else if (std::regex_search(line, m, struct_line)) {
      std::smatch t;
      EXPECT_TRUE(std::regex_search(comment, t, topic_named)) << "struct " << m[1] << ": no Topic \"...\" in its comment";
      idl["mao::msg::" + m[1].str()] = t[1].str();
      comment.clear();
    } else {
      comment.clear();
    }
  }
  ASSERT_EQ(idl.size(), 12U) << "the IDL's structs";
  ASSERT_EQ(kTopicTable.size(), idl.size());
  std::set<std::string> names;
  for (const auto& t : kTopicTable) {
    const std::string type = t.descriptor->m_typename;
    ASSERT_EQ(idl.count(type), 1U) << type << " is in the table, not in the IDL";
    EXPECT_EQ(t.name, idl[type]) << type;
    EXPECT_TRUE(names.insert(t.name).second) << t.name << " twice";
  }
}

// Every topic's Reader<T> and Writer<T> are created on the topic the IDL
// names, with the type, and with the QoS of the README's table (worked out
// here by hand, not from the traits), read back from the entities
// (dds_get_qos). Domain 173.
template <class T>
void expect_created_with(const Participant& p, const char* topic, const char* type,
                         dds_reliability_kind_t reliability, dds_durability_kind_t durability, int32_t depth) {
  const Reader<T> reader(p);
  const Writer<T> writer(p);
  for (const dds_entity_t e : {reader.get(), writer.get()}) {
    char name[64] = {};
    char type_name[64] = {};
    ASSERT_GT(dds_get_name(dds_get_topic(e), name, sizeof name), 0);  // the name's length
    ASSERT_GT(dds_get_type_name(dds_get_topic(e), type_name, sizeof type_name), 0);
    EXPECT_STREQ(name, topic);
    EXPECT_STREQ(type_name, type);
    QosPtr qos(dds_create_qos(), &dds_delete_qos);
    ASSERT_EQ(dds_get_qos(e, qos.get()), DDS_RETCODE_OK);
    EXPECT_EQ(policies_of(qos.get()), (Policies{reliability, durability, DDS_HISTORY_KEEP_LAST, depth})) << topic;
    dds_duration_t deadline = 0;
    EXPECT_TRUE(!dds_qget_deadline(qos.get(), &deadline) || deadline == DDS_INFINITY) << topic << ": a deadline by default";
    // The telescope's partition is the publisher's / subscriber's.
    QosPtr parent(dds_create_qos(), &dds_delete_qos);
    ASSERT_EQ(dds_get_qos(dds_get_parent(e), parent.get()), DDS_RETCODE_OK);
    char** partitions = nullptr;
    uint32_t count = 0;
    ASSERT_TRUE(dds_qget_partition(parent.get(), &count, &partitions));
    ASSERT_EQ(count, 1U);
    EXPECT_STREQ(partitions[0], "scope-t") << topic;
    for (uint32_t k = 0; k < count; ++k) dds_free(partitions[k]);
    dds_free(partitions);
  }
}

TEST(DdsLayer, EveryTopicIsCreatedWithItsNameTypeAndQos) {
  testing::use_loopback_dds();
  Participant p(173, "scope-t");
  constexpr auto kBestEffort = DDS_RELIABILITY_BEST_EFFORT;
  constexpr auto kReliable = DDS_RELIABILITY_RELIABLE;
  constexpr auto kVolatile = DDS_DURABILITY_VOLATILE;
  constexpr auto kLatched = DDS_DURABILITY_TRANSIENT_LOCAL;
  expect_created_with<mao_msg_EplMeasurement>(p, "mao_epl", "mao::msg::EplMeasurement", kBestEffort, kVolatile, 1);
  expect_created_with<mao_msg_Elevation>(p, "mao_elevation", "mao::msg::Elevation", kBestEffort, kVolatile, 1);
  expect_created_with<mao_msg_HomologyCorrection>(p, "mao_homology", "mao::msg::HomologyCorrection", kBestEffort,
                                                  kVolatile, 1);
  expect_created_with<mao_msg_Disturbance>(p, "mao_disturbance", "mao::msg::Disturbance", kBestEffort, kVolatile, 1);
  expect_created_with<mao_msg_SubreflectorCommand>(p, "mao_command", "mao::msg::SubreflectorCommand", kReliable,
                                                   kVolatile, 1);
  expect_created_with<mao_msg_SubreflectorState>(p, "mao_state", "mao::msg::SubreflectorState", kBestEffort, kVolatile,
                                                 1);
  expect_created_with<mao_msg_Weather>(p, "mao_weather", "mao::msg::Weather", kBestEffort, kVolatile, 1);
  expect_created_with<mao_msg_ControllerTelemetry>(p, "mao_telemetry", "mao::msg::ControllerTelemetry", kBestEffort,
                                                   kVolatile, 1);
  expect_created_with<mao_msg_ComponentStatus>(p, "mao_status", "mao::msg::ComponentStatus", kReliable, kLatched, 1);
  expect_created_with<mao_msg_OperatorCommand>(p, "mao_operator_command", "mao::msg::OperatorCommand", kReliable,
                                               kVolatile, 32);
  expect_created_with<mao_msg_OperatorAck>(p, "mao_operator_ack", "mao::msg::OperatorAck", kReliable, kVolatile, 32);
  expect_created_with<mao_msg_Fault>(p, "mao_fault", "mao::msg::Fault", kReliable, kLatched, 1);
  // An endpoint's own deadline is on top of its topic's profile.
  const Reader<mao_msg_EplMeasurement> epl(p, topic_qos<mao_msg_EplMeasurement>(15ms));
  QosPtr qos(dds_create_qos(), &dds_delete_qos);
  ASSERT_EQ(dds_get_qos(epl.get(), qos.get()), DDS_RETCODE_OK);
  dds_duration_t deadline = 0;
  ASSERT_TRUE(dds_qget_deadline(qos.get(), &deadline));
  EXPECT_EQ(deadline, DDS_MSECS(15));
}

// mao_status per service partition, typed (status_partition.hpp): a
// StatusWriter is in "<telescope>.status.<service>" only, so a reader in the
// telescope's partition hears nothing; a StatusReader (polled, and with
// handlers on an io_context) accepts a status only from the partition of the
// service it names, and refuses, counts and reports one naming another
// service (the homology's writer naming the controller). Domain 176.
TEST(StatusPartitions, AStatusIsAcceptedOnlyFromItsServicesPartition) {
  testing::use_loopback_dds();
  boost::asio::io_context io;
  Participant writers(176, "scope-s");
  Participant readers(176, "scope-s");
  std::vector<std::string> heard;  // services, by the handler reader
  int taken = 0;
  std::vector<std::pair<std::string, std::uint64_t>> reported;  // on_refused
  StatusReader handled(
      Context(readers, io),
      {.sample = [&](const mao_msg_ComponentStatus& s) { heard.emplace_back(s.service); },
       .taken = [&] { ++taken; }},
      topic_qos<mao_msg_ComponentStatus>(),
      [&](const std::string& what, std::uint64_t n) { reported.emplace_back(what, n); });
  StatusReader polled(readers);
  Reader<mao_msg_ComponentStatus> telescope_wide(readers);  // the telescope's partition
  ASSERT_EQ(polled.parts().size(), kStatusServices.size());
  EXPECT_EQ(polled.parts()[0]->partition(), "scope-s.status.controller");

  StatusWriter controller(writers, "controller");
  StatusWriter homology(writers, "homology");
  EXPECT_EQ(controller.partition(), "scope-s.status.controller");
  EXPECT_EQ(homology.partition(), "scope-s.status.homology");
  auto status = [](const char* service, const char* host) {
    mao_msg_ComponentStatus s{};
    std::strcpy(s.telescope_id, "scope-s");
    std::strcpy(s.service, service);
    std::strcpy(s.host, host);
    s.pid = 7;
    s.state = mao_msg_STATE_ENABLED;
    return s;
  };
  ASSERT_EQ(controller.write(status("controller", "real")), DDS_RETCODE_OK);
  ASSERT_EQ(homology.write(status("controller", "forger")), DDS_RETCODE_OK);  // in its own partition, naming another
  ASSERT_EQ(homology.write(status("homology", "real")), DDS_RETCODE_OK);

  std::multiset<std::string> polled_heard;
  ASSERT_TRUE(run_until(
      io,
      [&] {
        polled.take_each([&](const mao_msg_ComponentStatus& s) {
          EXPECT_STREQ(s.host, "real");
          polled_heard.insert(s.service);
        });
        return heard.size() >= 2 && polled_heard.size() >= 2 && handled.refusals() >= 1 && polled.refusals() >= 1;
      },
      3000ms));
  run_until(io, [] { return false; }, 200ms);  // time for a wrong acceptance to show
  polled.take_each([&](const mao_msg_ComponentStatus& s) { polled_heard.insert(s.service); });

  EXPECT_EQ(std::multiset<std::string>(heard.begin(), heard.end()),
            (std::multiset<std::string>{"controller", "homology"}));
  EXPECT_EQ(polled_heard, (std::multiset<std::string>{"controller", "homology"}));
  EXPECT_GE(taken, 1);
  EXPECT_EQ(handled.refusals(), 1U);
  EXPECT_EQ(polled.refusals(), 1U);
  ASSERT_EQ(reported.size(), 1U);
  EXPECT_EQ(reported[0].second, 1U);
  EXPECT_NE(reported[0].first.find("mao_status from partition scope-s.status.homology names service 'controller' "
                                   "(host forger, pid 7): not accepted"),
            std::string::npos)
      << reported[0].first;
  EXPECT_EQ(polled.last_refusal(), reported[0].first);
  EXPECT_EQ(telescope_wide.take_each([](const mao_msg_ComponentStatus&) {}), 0) << "a status outside its partition";
  EXPECT_NE(handled.get("homology"), 0);
  EXPECT_EQ(handled.get("nobody"), 0);
}

// No participant of mao's runs on Cyclone's own default configuration
// (multicast discovery on every interface). The last participant on a domain
// deletes it and the next re-creates it with the configuration it was given;
// a participant on a domain never configured takes configure_domain(id, "")'s
// (here CYCLONEDDS_URI). Seen through Cyclone's trace: each configuration
// below writes its own trace file whenever a domain is created with it.
// Domains 230 and 231.
TEST(DdsLayer, EveryParticipantRunsOnItsDomainsConfigurationAlsoAfterTheLastOneWent) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(MAO_BINARY_DIR) / "test-logs" / "dds-domain";
  fs::remove_all(dir);
  fs::create_directories(dir);
  // The built-in loopback configuration, tracing its configuration to `trace`.
  const auto tracing_to = [&](const std::string& name) {
    std::string xml = embedded_loopback_config();
    const std::string tracing = "<Tracing><Verbosity>config</Verbosity><OutputFile>" + (dir / (name + ".log")).string() +
                                "</OutputFile></Tracing></Domain>";
    const auto end = xml.find("</Domain>");
    EXPECT_NE(end, std::string::npos);
    xml.replace(end, std::string("</Domain>").size(), tracing);
    const fs::path file = dir / (name + ".xml");
    std::ofstream(file) << xml;
    return file;
  };
  const auto traced = [&](const std::string& name) {
    const fs::path log = dir / (name + ".log");
    return fs::exists(log) && fs::file_size(log) > 0;
  };
  const fs::path a = tracing_to("a");
  const std::string first = configure_domain(230, a.string());
  EXPECT_EQ(first.find("shared"), std::string::npos) << first;
  EXPECT_TRUE(traced("a")) << "the domain was created with configuration a";
  { const Participant p(230, "domain-test"); }  // the last participant: the domain goes with it
  fs::remove(dir / "a.log");
  {
    const Participant p(230, "domain-test");
    EXPECT_TRUE(traced("a")) << "re-created with configuration a, not Cyclone's default";
    // A second configure with the same file shares it; another is refused.
    EXPECT_NE(configure_domain(230, a.string()).find("(shared in this process)"), std::string::npos);
    const fs::path b = tracing_to("b");
    try {
      configure_domain(230, b.string());
      ADD_FAILURE() << "another configuration for domain 230 accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("configured already in this process with another configuration"),
                std::string::npos)
          << e.what();
    }
    EXPECT_FALSE(traced("b"));
  }
  // Never configured: CYCLONEDDS_URI's (restored after).
  const fs::path c = tracing_to("c");
  const char* uri = std::getenv("CYCLONEDDS_URI");
  const std::string saved = uri != nullptr ? uri : "";
  ::setenv("CYCLONEDDS_URI", ("file://" + c.string()).c_str(), 1);
  {
    const Participant p(231, "domain-test");
    EXPECT_TRUE(traced("c")) << "a participant on a domain never configured: configure_domain(231, \"\")";
    EXPECT_NE(configure_domain(231, "").find("(shared in this process)"), std::string::npos);
  }
  if (uri != nullptr) {
    ::setenv("CYCLONEDDS_URI", saved.c_str(), 1);
  } else {
    ::unsetenv("CYCLONEDDS_URI");
  }
}

// A tool's plain participant (mao-spy's) is counted as a Participant is: the
// domain is deleted when the last of either kind goes, not left to the exit
// handlers (where Cyclone's crypto thread crashed under DDS Security). That
// the domain is gone shows as its being configurable again with another file.
TEST(DdsLayer, TheLastParticipantOfEitherKindDeletesTheDomain) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(MAO_BINARY_DIR) / "test-logs" / "dds-domain-plain";
  fs::create_directories(dir);
  const auto config = [&](const std::string& name) {
    const fs::path file = dir / (name + ".xml");
    std::ofstream(file) << embedded_loopback_config();
    std::ofstream(file, std::ios::app) << "<!-- " << name << " -->\n";  // another text: another configuration
    return file.string();
  };
  const std::string a = config("a"), b = config("b");
  configure_domain(229, a);
  {
    const DomainParticipant plain(229);
    {
      const Participant p(229, "domain-test");
    }
    // The plain one is still there: the domain too.
    EXPECT_THROW(configure_domain(229, b), std::runtime_error);
  }
  // Both gone: so is the domain.
  EXPECT_NO_THROW(configure_domain(229, b));
  { const DomainParticipant plain(229); }
  EXPECT_NO_THROW(configure_domain(229, a));
}

// Every participant of mao's programs is a DomainParticipant (entity.hpp):
// no source outside the DDS layer creates one with the C API directly.
TEST(DdsLayer, NoProgramCreatesAParticipantBehindTheLayersBack) {
  namespace fs = std::filesystem;
  std::vector<std::string> offenders;
  for (const char* top : {"common", "services", "tools"}) {
    for (const auto& f : fs::recursive_directory_iterator(fs::path(MAO_SOURCE_DIR) / top)) {
      if (!f.is_regular_file() || (f.path().extension() != ".cpp" && f.path().extension() != ".hpp")) continue;
      if (f.path().filename() == "domain.cpp") continue;  // the one place
      std::ifstream in(f.path());
      const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      if (text.find("dds_create_participant(") != std::string::npos) offenders.push_back(f.path().string());
    }
  }
  EXPECT_TRUE(offenders.empty()) << "dds_create_participant outside common/dds_layer/domain.cpp: " << offenders.front();
}

TEST(DdsLayer, BadConfigurationFileIsNamed) {
  try {
    configure_domain(24, "/nonexistent/cyclone.xml");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/cyclone.xml"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mao::dds_layer
