// Tests of the thin Cyclone DDS layer: the QoS profiles, RAII ownership,
// taking into owned buffers, and that listener events (incompatible QoS,
// deadline missed, data) arrive on the io_context thread. Loopback-only
// configuration, a domain id per test.

#include <gtest/gtest.h>

#include <boost/asio/io_context.hpp>
#include <atomic>
#include <boost/asio/steady_timer.hpp>
#include <cstring>
#include <thread>

#include "dds_layer/domain.hpp"
#include "dds_layer/entity.hpp"
#include "dds_layer/events.hpp"
#include "dds_layer/topics.hpp"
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
    dds_reliability_kind_t reliability;
    dds_duration_t blocking;
    dds_durability_kind_t durability;
    dds_history_kind_t history;
    int32_t depth;
    dds_duration_t deadline;
    ASSERT_TRUE(dds_qget_reliability(sut.get(), &reliability, &blocking));
    ASSERT_TRUE(dds_qget_durability(sut.get(), &durability));
    ASSERT_TRUE(dds_qget_history(sut.get(), &history, &depth));
    ASSERT_TRUE(dds_qget_deadline(sut.get(), &deadline));
    EXPECT_EQ(reliability, e.reliability) << to_string(e.profile);
    EXPECT_EQ(durability, e.durability) << to_string(e.profile);
    EXPECT_EQ(history, DDS_HISTORY_KEEP_LAST) << to_string(e.profile);
    EXPECT_EQ(depth, e.depth) << to_string(e.profile);
    EXPECT_EQ(deadline, DDS_MSECS(25)) << to_string(e.profile);
  }
  // No deadline asked: none set (never a deadline of 0).
  dds_duration_t deadline = 0;
  const auto none = make_qos(QosProfile::kCommand);
  EXPECT_FALSE(dds_qget_deadline(none.get(), &deadline) && deadline != DDS_INFINITY);
}

TEST(DdsLayer, OwnsEntitiesAndTakesIntoItsBuffers) {
  testing::use_loopback_dds();
  Participant participant(21, "t");
  Topic topic(participant, mao_msg_Elevation_desc, "test_elevation");
  auto qos = make_qos(QosProfile::kCommand);
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 10);
  Reader<mao_msg_Elevation, 4> reader(participant, topic, qos.get());
  Writer<mao_msg_Elevation> writer(participant, topic, qos.get());
  const dds_entity_t writer_handle = writer.get();
  // Wait for the local match, then write 6 samples (more than the batch of 4).
  for (int i = 0; i < 200; ++i) {
    dds_publication_matched_status_t s;
    dds_get_publication_matched_status(writer.get(), &s);
    if (s.current_count > 0) break;
    std::this_thread::sleep_for(5ms);
  }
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
  // Moving transfers ownership; destruction deletes the entity.
  {
    Writer<mao_msg_Elevation> moved = std::move(writer);
    EXPECT_EQ(writer.get(), 0);
    EXPECT_EQ(moved.get(), writer_handle);
  }
  dds_entity_t parent = 0;
  parent = dds_get_parent(writer_handle);
  EXPECT_LT(parent, 0) << "the writer outlived its owner";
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
  const auto qos = make_qos(QosProfile::kCommand);
  Topic wt(writer_side, mao_msg_Elevation_desc, kTopicElevation);
  Topic st(same, mao_msg_Elevation_desc, kTopicElevation);
  Topic ot(other, mao_msg_Elevation_desc, kTopicElevation);
  Writer<mao_msg_Elevation> writer(writer_side, wt, qos.get());
  Reader<mao_msg_Elevation> same_reader(same, st, qos.get());
  Reader<mao_msg_Elevation> other_reader(other, ot, qos.get());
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
  Topic topic(participant, mao_msg_Elevation_desc, "test_incompatible");
  std::uint32_t reader_policy = 0, writer_policy = 0;
  std::thread::id handler_thread;
  ReaderEvents reader_events(io, {.on_data = {},
                                  .on_deadline_missed = {},
                                  .on_incompatible_qos =
                                      [&](std::uint32_t p) {
                                        reader_policy = p;
                                        handler_thread = std::this_thread::get_id();
                                      },
                                  .on_matched = {},
                                  .on_liveliness = {}});
  WriterEvents writer_events(io, {.on_deadline_missed = {},
                                  .on_incompatible_qos = [&](std::uint32_t p) { writer_policy = p; },
                                  .on_matched = {}});
  // The reader requests a 10 ms deadline, the writer offers only 100 ms.
  Reader<mao_msg_Elevation> reader(participant, topic, make_qos(QosProfile::kSensorStream, 10ms).get(),
                                   reader_events.listener());
  Writer<mao_msg_Elevation> writer(participant, topic, make_qos(QosProfile::kSensorStream, 100ms).get(),
                                   writer_events.listener());
  ASSERT_TRUE(run_until(io, [&] { return reader_policy != 0 && writer_policy != 0; }, 3000ms));
  EXPECT_EQ(reader_policy, static_cast<std::uint32_t>(DDS_DEADLINE_QOS_POLICY_ID));
  EXPECT_EQ(writer_policy, static_cast<std::uint32_t>(DDS_DEADLINE_QOS_POLICY_ID));
  EXPECT_EQ(handler_thread, std::this_thread::get_id());  // posted, not run on Cyclone's thread
}

TEST(DdsLayer, DeadlineMissedAfterTheFirstSampleAndDataEventsArePosted) {
  testing::use_loopback_dds();
  boost::asio::io_context io;
  Participant participant(23, "t");
  Topic topic(participant, mao_msg_Elevation_desc, "test_deadline");
  int data_events = 0;
  std::uint32_t misses = 0;
  ReaderEvents events(io, {.on_data = [&] { ++data_events; },
                           .on_deadline_missed = [&](std::uint32_t total) { misses = total; },
                           .on_incompatible_qos = {},
                           .on_matched = {},
                           .on_liveliness = {}});
  Reader<mao_msg_Elevation> reader(participant, topic, make_qos(QosProfile::kCommand, 50ms).get(), events.listener());
  Writer<mao_msg_Elevation> writer(participant, topic, make_qos(QosProfile::kCommand, 50ms).get());
  for (int i = 0; i < 200; ++i) {
    dds_publication_matched_status_t s;
    dds_get_publication_matched_status(writer.get(), &s);
    if (s.current_count > 0) break;
    std::this_thread::sleep_for(5ms);
  }
  // Cyclone 0.10 reports a missed deadline only after a first sample.
  mao_msg_Elevation e{};
  std::strcpy(e.telescope_id, "t");
  ASSERT_EQ(writer.write(e), DDS_RETCODE_OK);
  ASSERT_TRUE(run_until(io, [&] { return data_events > 0 && misses > 0; }, 3000ms))
      << "data events " << data_events << ", deadline misses " << misses;
}

TEST(DdsLayer, DispatcherRunsDataHandlersOnTheDeliveringThreadUnderTheLockOnlyWhileOpen) {
  // A service's Events: data handlers run at once on the thread that
  // delivers the sample (never posted to the io_context, which this test
  // never runs), holding the dispatcher's lock; a sample that arrives before
  // open() is handled at open(); none after close(). The writer is in this
  // process, so Cyclone delivers on the writing thread: a thread of its own.
  testing::use_loopback_dds();
  boost::asio::io_context io;
  Dispatcher dispatcher(io);
  Participant participant(26, "t");
  Topic topic(participant, mao_msg_Elevation_desc, "test_dispatcher");
  std::atomic<int> calls{0};
  std::thread::id handler_thread;
  ReaderEvents events(dispatcher, {.on_data =
                                       [&] {
                                         handler_thread = std::this_thread::get_id();
                                         ++calls;
                                       },
                                   .on_deadline_missed = {},
                                   .on_incompatible_qos = {},
                                   .on_matched = {},
                                   .on_liveliness = {}});
  Reader<mao_msg_Elevation> reader(participant, topic, make_qos(QosProfile::kCommand).get(), events.listener());
  Writer<mao_msg_Elevation> writer(participant, topic, make_qos(QosProfile::kCommand).get());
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
  // The handler takes the lock: while this thread holds it, delivery waits.
  dispatcher.mutex().lock();
  auto blocked = write_on_a_thread();
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(calls, 2);
  dispatcher.mutex().unlock();
  blocked.join();
  EXPECT_EQ(calls, 3);
  // Closed: dropped.
  dispatcher.close();
  write_on_a_thread().join();
  EXPECT_EQ(calls, 3);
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
