#pragma once
// Cyclone DDS listeners and where their handlers run: mao's one threading
// model (README, "Threading", with the measurement that chose it).
//
// A service's state is touched only under its Dispatcher's lock, and the
// runtime takes it for you at every way in:
//  - samples: a data-available handler runs at once on the Cyclone thread
//    that delivered the sample (its receive thread; for a writer in the same
//    process, the writing thread), under the lock - no thread hand-off on the
//    loop's path;
//  - everything else runs on the io_context's one thread under the lock:
//    timers, signals and posted work (Dispatcher::guarded / run), status
//    events (deadline missed, incompatible QoS, matched: posted by the
//    listener), and the completions of a service's own I/O (the COSMOS link,
//    the VDIF socket), which are given the dispatcher as their executor.
// The lock is a plain std::mutex that no code outside this class sees:
// handlers never take it themselves, and must not call a guarded wrapper
// (they already hold the lock).
//
// Locks never nest: a write made while this thread holds a Dispatcher lock
// is deferred until that lock is released. Writer<T>::write copies the
// sample into the Dispatcher's outbox (detail::write_or_defer) and returns
// DDS_RETCODE_OK; when the lock is released the outbox is written, in the
// order the writes were made under the lock, before the thread does anything
// else. One order per service: the outbox is the Dispatcher's, not the
// thread's, and one thread at a time writes it (the one that finds it
// unclaimed; a thread that releases the lock while another is writing leaves
// its writes to that one). So two threads that stamp and write one topic (a
// timer's state and a command handler's, mao_state) put their samples on the
// wire in the order they stamped them: a writer's sequence is assigned and
// written in one order (README, "Safety"). Cyclone
// delivers to a reader in the same process on the writing thread, so that
// delivery - which takes the receiving service's lock - now happens with no
// lock held: services in one process (a composition host) whose handlers
// write to each other's readers, in a cycle, cannot deadlock, and no write
// waits for a lock. A handler of a delivery made while the outbox is being
// written defers its own writes to the same outbox (written after the
// current ones), so there is no recursion either. A deferred write's error
// is counted (deferred_write_failures()), not returned. Chosen by
// measurement against posting local deliveries to the receiving
// io_context (README, "Typed topics and threading").
//
// Tools (monitor, recorder, maoctl) make their endpoints on an io_context
// instead: every callback is posted into it and runs on its thread, no lock.
//
// Usage: make Reader<T> / Writer<T> with handlers (endpoints.hpp) on a
// Context; they own their Events. An Events object must outlive its entity
// and the io_context must not run after it is destroyed.

#include <dds/dds.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <mutex>
#include <utility>
#include <vector>

namespace mao::dds_layer {

namespace detail {
// A Dispatcher's lock and its outbox: the writes deferred under the lock, in
// the order made, and whether a thread has claimed them (is writing them).
// Two sets, swapped while writing, so that writes deferred meanwhile go to
// the other and are written next. The sets keep their capacity: no
// allocation once they have held the largest burst.
struct Outbox {
  struct Entry {
    dds_entity_t writer;
    std::size_t offset;
  };
  struct Set {
    std::vector<Entry> entries;
    std::vector<std::byte> bytes;  // samples copied, each at an offset aligned for any type
  };
  std::mutex mutex;  // the Dispatcher's lock; guards pending and claimed
  Set pending;
  Set writing;           // the claiming thread's only
  bool claimed = false;  // a thread is writing this outbox
};
// The rule's two halves. HeldLock: a Dispatcher's lock, after whose release
// its deferred writes are made (by this thread unless another is writing
// them). write_or_defer: dds_write now, or into the outbox of the lock this
// thread holds (or, while it writes outboxes, one of its own).
class HeldLock {
 public:
  explicit HeldLock(Outbox& outbox);
  ~HeldLock();
  HeldLock(const HeldLock&) = delete;
  HeldLock& operator=(const HeldLock&) = delete;

 private:
  Outbox& outbox_;
  Outbox* outer_;
};
// Waits until no thread is writing `outbox` (before it is destroyed).
void wait_unclaimed(Outbox& outbox) noexcept;
dds_return_t write_or_defer(dds_entity_t writer, const void* sample, std::size_t size) noexcept;
}  // namespace detail

// Deferred writes that failed when the outbox was written (this process).
std::uint64_t deferred_write_failures() noexcept;

// The io_context's one Dispatcher (an Asio service of it): its lock and
// whether handlers may run.
class Dispatcher : public boost::asio::io_context::service {
 public:
  static inline boost::asio::io_context::id id;  // NOLINT: Asio's service key
  explicit Dispatcher(boost::asio::io_context& io) : boost::asio::io_context::service(io) {}
  ~Dispatcher() override { detail::wait_unclaimed(outbox_); }
  Dispatcher(const Dispatcher&) = delete;
  Dispatcher& operator=(const Dispatcher&) = delete;

  // The dispatcher of `io`, made on first use.
  static Dispatcher& of(boost::asio::io_context& io) { return boost::asio::use_service<Dispatcher>(io); }
  boost::asio::io_context& io() noexcept { return get_io_context(); }

  // On the io thread: runs f now under the lock, if open.
  template <class F>
  void run(F&& f) {
    detail::HeldLock lock(outbox_);
    if (state_ == kOpen) f();
  }
  // A handler for the io thread (timer, signal, post, I/O completion) that
  // runs under the lock, and only while open.
  template <class F>
  auto guarded(F f) {
    return [this, f = std::move(f)](auto&&... args) {
      detail::HeldLock lock(outbox_);
      if (state_ == kOpen) f(std::forward<decltype(args)>(args)...);
    };
  }
  // A data-available handler, on Cyclone's thread: runs now under the lock.
  // Before open() it is deferred to open() (the service is still being
  // built; the samples wait in the reader); after close() it is dropped.
  void run_data(const std::function<void()>& f) {
    detail::HeldLock lock(outbox_);
    if (state_ == kOpen) {
      f();
    } else if (state_ == kNotOpen) {
      for (const auto* p : deferred_) if (p == &f) return;
      deferred_.push_back(&f);
    }
  }
  // Handlers run from now on; data that arrived while the service was being
  // built is taken now. Call before the io_context runs.
  void open() {
    detail::HeldLock lock(outbox_);
    state_ = kOpen;
    for (const auto* f : deferred_) (*f)();
    deferred_.clear();
  }
  // After this no handler runs: call when the io_context has stopped and
  // before the service's state is destroyed (Cyclone may still deliver).
  void close() {
    detail::HeldLock lock(outbox_);
    state_ = kClosed;
    deferred_.clear();
  }

 private:
  void shutdown() override {}

  enum State { kNotOpen, kOpen, kClosed };
  detail::Outbox outbox_;  // its mutex is the lock
  State state_ = kNotOpen;
  std::vector<const std::function<void()>*> deferred_;
};

struct ReaderHandlers {
  std::function<void()> on_data{};                                   // data available
  std::function<void(std::uint32_t total)> on_deadline_missed{};     // requested deadline missed
  std::function<void(std::uint32_t policy_id)> on_incompatible_qos{};
  std::function<void(std::uint32_t current_writers)> on_matched{};   // subscription matched
  std::function<void(std::uint32_t alive_writers)> on_liveliness{};  // liveliness changed
};

struct WriterHandlers {
  std::function<void(std::uint32_t total)> on_deadline_missed{};     // offered deadline missed
  std::function<void(std::uint32_t policy_id)> on_incompatible_qos{};
  std::function<void(std::uint32_t current_readers)> on_matched{};   // publication matched
};

class ReaderEvents {
 public:
  // Tools: every handler posted into io.
  ReaderEvents(boost::asio::io_context& io, ReaderHandlers handlers);
  // Services: see the top of this file.
  ReaderEvents(Dispatcher& dispatcher, ReaderHandlers handlers);
  ~ReaderEvents();
  ReaderEvents(const ReaderEvents&) = delete;
  ReaderEvents& operator=(const ReaderEvents&) = delete;
  const dds_listener_t* listener() const noexcept { return listener_; }

 private:
  static void data_available(dds_entity_t, void* self);
  static void deadline_missed(dds_entity_t, dds_requested_deadline_missed_status_t s, void* self);
  static void incompatible(dds_entity_t, dds_requested_incompatible_qos_status_t s, void* self);
  static void matched(dds_entity_t, dds_subscription_matched_status_t s, void* self);
  static void liveliness(dds_entity_t, dds_liveliness_changed_status_t s, void* self);

  template <class Handler, class... Args>
  void post(const Handler& handler, Args... args);

  boost::asio::io_context& io_;
  Dispatcher* dispatcher_ = nullptr;
  ReaderHandlers handlers_;
  dds_listener_t* listener_;
};

class WriterEvents {
 public:
  // Tools: every handler posted into io.
  WriterEvents(boost::asio::io_context& io, WriterHandlers handlers);
  // Services: see the top of this file.
  WriterEvents(Dispatcher& dispatcher, WriterHandlers handlers);
  ~WriterEvents();
  WriterEvents(const WriterEvents&) = delete;
  WriterEvents& operator=(const WriterEvents&) = delete;
  const dds_listener_t* listener() const noexcept { return listener_; }

 private:
  static void deadline_missed(dds_entity_t, dds_offered_deadline_missed_status_t s, void* self);
  static void incompatible(dds_entity_t, dds_offered_incompatible_qos_status_t s, void* self);
  static void matched(dds_entity_t, dds_publication_matched_status_t s, void* self);

  template <class Handler, class... Args>
  void post(const Handler& handler, Args... args);

  boost::asio::io_context& io_;
  Dispatcher* dispatcher_ = nullptr;
  WriterHandlers handlers_;
  dds_listener_t* listener_;
};

}  // namespace mao::dds_layer
