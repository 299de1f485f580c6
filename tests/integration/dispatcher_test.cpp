// The threading rule's second half (dds_layer/events.hpp): locks never
// nest. Two services' dispatchers in one process (two participants, each
// with its io_context thread, domain 220), whose handlers write to each
// other's readers: Cyclone delivers a local sample on the writing thread, so
// without the rule a handler holding lock A would take lock B while the
// other thread, holding B, takes A. Judged: both ping-pongs finish within a
// bound (a deadlock cannot be joined: the test then exits at once, failed),
// every hop arrives once and in order, and a burst written under one lock
// arrives complete and in the order written.

#include <gtest/gtest.h>

#include <atomic>
#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "dds_layer/domain.hpp"
#include "dds_layer/endpoints.hpp"

namespace mao::dds_layer {
namespace {

constexpr int kDomain = 220;
constexpr std::uint64_t kHops = 3000;   // per ball: ~2 x 3000 local deliveries
constexpr std::uint64_t kBurst = 500;   // samples written under one lock

// Reliable, keep-all: what is written is what must arrive.
QosPtr every_sample() {
  QosPtr qos(dds_create_qos(), &dds_delete_qos);
  dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_ALL, 0);
  return qos;
}

// One service: a participant, its io_context and dispatcher on their own
// thread. Out = the topic it writes, In = the one it reads.
template <class Out, class In>
struct Side {
  Side() = default;
  void start(std::function<void(const In&)> on_in) {
    writer.emplace(context, WriterOn{}, every_sample());
    reader.emplace(context, ReaderOn<In>{.sample = std::move(on_in)}, every_sample());
    Dispatcher::of(io).open();
    thread = std::thread([this] { io.run(); });
  }
  void stop() {
    work.reset();
    io.stop();
    if (thread.joinable()) thread.join();
    Dispatcher::of(io).close();
  }
  // Writes under this side's lock, as a handler does.
  void write(std::uint64_t ball, std::uint64_t hop) {
    Out s{};
    s.writer_incarnation = ball;
    s.sequence_number = hop;
    (void)writer->write(s);
  }
  Participant participant{kDomain, "dispatcher-test"};
  boost::asio::io_context io;
  std::optional<boost::asio::executor_work_guard<boost::asio::io_context::executor_type>> work{io.get_executor()};
  Context context{participant, Dispatcher::of(io)};
  std::optional<Writer<Out>> writer;
  std::optional<Reader<In>> reader;
  std::thread thread;
  // Touched only under the dispatcher's lock (in handlers).
  std::vector<std::uint64_t> hops_of[3];  // by ball (1, 2), burst: 0
};

TEST(Dispatcher, HandlersWritingToEachOthersReadersInOneProcessNeitherDeadlockNorReorder) {
  configure_domain(kDomain, "");  // CYCLONEDDS_URI (ctest: the loopback configuration)
  Side<mao_msg_Elevation, mao_msg_Weather> a;
  Side<mao_msg_Weather, mao_msg_Elevation> b;
  std::mutex done_mutex;
  std::condition_variable done_cv;
  int balls_done = 0;
  bool burst_done = false;
  const auto finish = [&](bool burst) {
    std::scoped_lock lock(done_mutex);
    if (burst) {
      burst_done = true;
    } else {
      ++balls_done;
    }
    done_cv.notify_all();
  };
  // Each handler records the hop and sends the ball back with hop + 1,
  // until kHops; ball 1 starts at a, ball 2 at b, at once.
  a.start([&](const mao_msg_Weather& s) {
    a.hops_of[s.writer_incarnation].push_back(s.sequence_number);
    if (s.sequence_number < kHops) {
      a.write(s.writer_incarnation, s.sequence_number + 1);
    } else {
      finish(false);
    }
  });
  b.start([&](const mao_msg_Elevation& s) {
    b.hops_of[s.writer_incarnation].push_back(s.sequence_number);
    if (s.writer_incarnation == 0) {  // the burst
      if (s.sequence_number == kBurst) finish(true);
      return;
    }
    if (s.sequence_number < kHops) {
      b.write(s.writer_incarnation, s.sequence_number + 1);
    } else {
      finish(false);
    }
  });
  // Wait until each side's reader matches the other's writer (local, fast).
  for (int i = 0; i < 200; ++i) {
    dds_publication_matched_status_t pa{}, pb{};
    dds_get_publication_matched_status(a.writer->get(), &pa);
    dds_get_publication_matched_status(b.writer->get(), &pb);
    if (pa.current_count > 0 && pb.current_count > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const auto started = std::chrono::steady_clock::now();
  boost::asio::post(a.io, Dispatcher::of(a.io).guarded([&] { a.write(1, 1); }));
  boost::asio::post(b.io, Dispatcher::of(b.io).guarded([&] { b.write(2, 1); }));
  boost::asio::post(a.io, Dispatcher::of(a.io).guarded([&] {
    for (std::uint64_t k = 1; k <= kBurst; ++k) a.write(0, k);  // all deferred: made after this returns
  }));
  {
    std::unique_lock lock(done_mutex);
    const bool done = done_cv.wait_for(lock, std::chrono::seconds(30), [&] { return balls_done == 2 && burst_done; });
    if (!done) {
      // Deadlocked threads cannot be joined: report and end the test process.
      std::fprintf(stderr, "FAILED: dispatchers still busy after 30 s (balls done %d, burst %s): deadlock\n",
                   balls_done, burst_done ? "done" : "not done");
      std::fflush(stderr);
      std::_Exit(1);
    }
  }
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  a.stop();
  b.stop();
  std::printf("2 x %llu hops and a burst of %llu in %.3f s\n", static_cast<unsigned long long>(kHops),
              static_cast<unsigned long long>(kBurst), elapsed_s);
  // Ball 1 starts at a (hop 1 to b): b sees the odd hops, a the even ones;
  // ball 2 the other way round. Each exactly once, in order.
  const auto expect_hops = [](const std::vector<std::uint64_t>& seen, std::uint64_t first, const char* what) {
    std::vector<std::uint64_t> expected;
    for (std::uint64_t h = first; h <= kHops; h += 2) expected.push_back(h);
    EXPECT_EQ(seen, expected) << what;
  };
  expect_hops(b.hops_of[1], 1, "ball 1 at b");
  expect_hops(a.hops_of[1], 2, "ball 1 at a");
  expect_hops(a.hops_of[2], 1, "ball 2 at a");
  expect_hops(b.hops_of[2], 2, "ball 2 at b");
  std::vector<std::uint64_t> burst(kBurst);
  for (std::uint64_t k = 0; k < kBurst; ++k) burst[k] = k + 1;
  EXPECT_EQ(b.hops_of[0], burst) << "one writer's burst, written under one lock, complete and in order";
  EXPECT_EQ(deferred_write_failures(), 0U);
}

// One order per service (events.hpp): a service's timer (the io thread) and
// a sample handler (Cyclone's thread) that stamp and write one topic - the
// actuator's mao_state on each tick and on each command - put it on the
// wire in the order they stamped it. With an outbox per thread, the thread
// that released the lock second could write first: a reader saw sequence
// 13487 before 13486 (issue 24, item 8) and refused it as not newer.
// Judged: every sample of both threads arrives once, sequence strictly
// increasing.
TEST(Dispatcher, TwoThreadsStampingOneWriterUnderOneLockWriteInTheOrderStamped) {
  configure_domain(kDomain, "");
  constexpr std::uint64_t kPerThread = 20000;
  Participant participant{kDomain, "dispatcher-test"};
  boost::asio::io_context io;
  Context context{participant, Dispatcher::of(io)};
  Writer<mao_msg_Elevation> writer(context, WriterOn{}, every_sample());
  Reader<mao_msg_Elevation, 256> reader(participant, every_sample());
  Dispatcher& dispatcher = Dispatcher::of(io);
  dispatcher.open();
  std::uint64_t stamped = 0;  // under the lock only, as a service's sequence counter
  const std::function<void()> stamp_and_write = [&] {
    mao_msg_Elevation s{};
    s.sequence_number = ++stamped;
    (void)writer.write(s);
  };
  std::thread timer([&] {  // the io thread: a timer handler, guarded
    for (std::uint64_t k = 0; k < kPerThread; ++k) dispatcher.run(stamp_and_write);
  });
  std::thread delivery([&] {  // Cyclone's thread: a data-available handler
    for (std::uint64_t k = 0; k < kPerThread; ++k) dispatcher.run_data(stamp_and_write);
  });
  std::vector<std::uint64_t> seen;
  seen.reserve(2 * kPerThread);
  const auto take = [&] { reader.take_each([&](const mao_msg_Elevation& s) { seen.push_back(s.sequence_number); }); };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (seen.size() < 2 * kPerThread && std::chrono::steady_clock::now() < deadline) {
    take();
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  timer.join();
  delivery.join();
  take();
  dispatcher.close();
  ASSERT_EQ(seen.size(), 2 * kPerThread) << "every sample written once";
  std::size_t out_of_order = 0;
  std::uint64_t first_bad = 0;
  for (std::size_t i = 1; i < seen.size(); ++i) {
    if (seen[i] <= seen[i - 1]) {
      if (out_of_order++ == 0) first_bad = i;
    }
  }
  EXPECT_EQ(out_of_order, 0U) << "first: sequence " << (first_bad ? seen[first_bad] : 0) << " after "
                              << (first_bad ? seen[first_bad - 1] : 0);
  EXPECT_EQ(deferred_write_failures(), 0U);
}

// A write deferred under a lock that then fails when the outbox is written
// (here its writer is deleted before the lock is released) returns 0 to the
// handler but is counted: the shell shows the count in every status of the
// process (write_failures=N, service_shell.cpp), so a samples_out that
// includes it is not taken for delivered.
TEST(Dispatcher, ADeferredWriteThatFailsIsCountedNotLostSilently) {
  configure_domain(kDomain, "");
  Participant participant{kDomain, "dispatcher-test"};
  boost::asio::io_context io;
  Context context{participant, Dispatcher::of(io)};
  Writer<mao_msg_Elevation> writer(context, WriterOn{}, every_sample());
  Dispatcher::of(io).open();
  const std::uint64_t before = deferred_write_failures();
  dds_return_t rc = -1;
  Dispatcher::of(io).run([&] {
    const mao_msg_Elevation s{};
    rc = writer.write(s);     // deferred until the lock is released
    dds_delete(writer.get());  // the writer goes first
    EXPECT_EQ(deferred_write_failures(), before) << "not written yet";
  });
  EXPECT_EQ(rc, DDS_RETCODE_OK);
  EXPECT_EQ(deferred_write_failures(), before + 1);
  Dispatcher::of(io).close();
}

}  // namespace
}  // namespace mao::dds_layer
