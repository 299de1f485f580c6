#pragma once
// Cyclone DDS listeners and where their handlers run.
//
// Tools (monitor, recorder, maoctl) build Events on an io_context: every
// callback is posted into it and runs on the io_context's thread.
//
// Services build them on a Dispatcher: data-available handlers run at once on
// the Cyclone thread that delivered the sample (its receive thread, as
// ddsperf's listener mode does), under the service's lock; status handlers
// (deadline missed, matched, ...) are posted into the io_context and run
// under the same lock, as must every timer handler of the service
// (Dispatcher::guarded). So a sample costs no thread hand-off on the loop's
// path, and service state is still touched by one thread at a time.
//
// Usage: fill the handlers, then pass listener() when creating the entity.
// The Events object must outlive the entity (declare it before the entity)
// and the io_context must not run after the Events object is destroyed.

#include <dds/dds.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

namespace mao::dds_layer {

// The io_context and the lock guarding one service's state.
class Dispatcher {
 public:
  explicit Dispatcher(boost::asio::io_context& io) : io_(io) {}
  Dispatcher(const Dispatcher&) = delete;
  Dispatcher& operator=(const Dispatcher&) = delete;

  boost::asio::io_context& io() noexcept { return io_; }
  std::recursive_mutex& mutex() noexcept { return mutex_; }

  // Wraps a handler so that it runs under the service lock, and only while
  // the dispatcher is open.
  template <class F>
  auto guarded(F f) {
    return [this, f = std::move(f)](auto&&... args) {
      std::scoped_lock lock(mutex_);
      if (state_ == kOpen) f(std::forward<decltype(args)>(args)...);
    };
  }
  // A data-available handler, on Cyclone's thread: runs now under the lock.
  // Before open() it is deferred to open() (the service is still being
  // built; the samples wait in the reader); after close() it is dropped.
  void run_data(const std::function<void()>& f) {
    std::scoped_lock lock(mutex_);
    if (state_ == kOpen) {
      f();
    } else if (state_ == kNotOpen) {
      for (const auto* p : deferred_) if (p == &f) return;
      deferred_.push_back(&f);
    }
  }
  // Posted status handlers: run under the lock while open.
  template <class F>
  void run_locked(const F& f) {
    std::scoped_lock lock(mutex_);
    if (state_ == kOpen) f();
  }
  // Handlers run from now on; data that arrived while the service was being
  // built is taken now. Call before the io_context runs.
  void open() {
    std::scoped_lock lock(mutex_);
    state_ = kOpen;
    for (const auto* f : deferred_) (*f)();
    deferred_.clear();
  }
  // After this no handler runs: call when the io_context has stopped and
  // before the service's state is destroyed (Cyclone may still deliver).
  void close() {
    std::scoped_lock lock(mutex_);
    state_ = kClosed;
    deferred_.clear();
  }

 private:
  enum State { kNotOpen, kOpen, kClosed };
  boost::asio::io_context& io_;
  std::recursive_mutex mutex_;
  State state_ = kNotOpen;
  std::vector<const std::function<void()>*> deferred_;
};

struct ReaderHandlers {
  std::function<void()> on_data;                                   // data available
  std::function<void(std::uint32_t total)> on_deadline_missed;     // requested deadline missed
  std::function<void(std::uint32_t policy_id)> on_incompatible_qos;
  std::function<void(std::uint32_t current_writers)> on_matched;   // subscription matched
  std::function<void(std::uint32_t alive_writers)> on_liveliness;  // liveliness changed
};

struct WriterHandlers {
  std::function<void(std::uint32_t total)> on_deadline_missed;     // offered deadline missed
  std::function<void(std::uint32_t policy_id)> on_incompatible_qos;
  std::function<void(std::uint32_t current_readers)> on_matched;   // publication matched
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
