#include "dds_layer/events.hpp"

#include <atomic>
#include <cstring>
#include <thread>

namespace mao::dds_layer {

namespace {

using detail::Outbox;

// This thread: the outbox of the Dispatcher lock it holds (locks never
// nest), the outboxes it has claimed and writes before anything else, and
// whether it is writing them now (a write then is deferred too: no
// recursion). t_own: writes deferred while writing with no lock held.
thread_local Outbox* t_held = nullptr;      // NOLINT: per thread by design
thread_local std::vector<Outbox*> t_claimed;  // NOLINT
thread_local bool t_writing = false;          // NOLINT
thread_local Outbox t_own;                    // NOLINT
std::atomic<std::uint64_t> g_deferred_failures{0};

// Under o's lock: claims o for this thread when it has writes and no other
// thread writes it.
void claim_if_pending(Outbox& o) {
  if (o.claimed || o.pending.entries.empty()) return;
  o.claimed = true;
  t_claimed.push_back(&o);
}

// Writes every outbox this thread claimed, including those it claims
// meanwhile (the deliveries it makes defer their handlers' writes), each
// until it is empty; then gives each up, under its lock, so that a write
// deferred after the last swap is never left unclaimed.
void write_claimed() noexcept {
  if (t_writing) return;  // an outer call on this thread writes them, in order
  t_writing = true;
  for (std::size_t i = 0; i < t_claimed.size(); ++i) {  // grows while writing
    Outbox& o = *t_claimed[i];
    for (;;) {
      {
        const std::scoped_lock lock(o.mutex);
        if (o.pending.entries.empty()) {
          o.claimed = false;
          break;
        }
        std::swap(o.pending, o.writing);
      }
      for (const auto& e : o.writing.entries) {
        if (dds_write(e.writer, o.writing.bytes.data() + e.offset) < 0) {
          g_deferred_failures.fetch_add(1, std::memory_order_relaxed);
        }
      }
      o.writing.entries.clear();
      o.writing.bytes.clear();
    }
  }
  t_claimed.clear();
  t_writing = false;
}

void defer(Outbox::Set& set, dds_entity_t writer, const void* sample, std::size_t size) {
  constexpr std::size_t kAlign = alignof(std::max_align_t);
  auto& bytes = set.bytes;
  const std::size_t offset = (bytes.size() + kAlign - 1) / kAlign * kAlign;
  bytes.resize(offset + size);  // vector storage is aligned for max_align_t
  std::memcpy(bytes.data() + offset, sample, size);
  set.entries.push_back({writer, offset});
}

}  // namespace

namespace detail {

HeldLock::HeldLock(Outbox& outbox) : outbox_(outbox), outer_(t_held) {
  outbox_.mutex.lock();
  t_held = &outbox_;
}

HeldLock::~HeldLock() {
  claim_if_pending(outbox_);
  t_held = outer_;
  outbox_.mutex.unlock();
  if (t_held == nullptr) write_claimed();
}

void wait_unclaimed(Outbox& outbox) noexcept {
  if (t_writing) {
    for (const auto* o : t_claimed) {
      if (o == &outbox) return;  // this thread's own: nothing to wait for
    }
  }
  for (;;) {
    {
      const std::scoped_lock lock(outbox.mutex);
      if (!outbox.claimed) return;
    }
    std::this_thread::yield();
  }
}

dds_return_t write_or_defer(dds_entity_t writer, const void* sample, std::size_t size) noexcept {
  if (t_held != nullptr) {  // under its lock
    defer(t_held->pending, writer, sample, size);
    return DDS_RETCODE_OK;
  }
  if (!t_writing) return dds_write(writer, sample);
  const std::scoped_lock lock(t_own.mutex);
  defer(t_own.pending, writer, sample, size);
  claim_if_pending(t_own);
  return DDS_RETCODE_OK;
}

}  // namespace detail

std::uint64_t deferred_write_failures() noexcept { return g_deferred_failures.load(std::memory_order_relaxed); }

namespace {
// Posts a call of `handler` (a member of an Events object that outlives the
// io_context's run loop) with the status value copied; no std::function copy.
// With a dispatcher the call runs under its lock.
template <class Handler, class... Args>
void post_call(boost::asio::io_context& io, Dispatcher* dispatcher, const Handler& handler, Args... args) {
  if (!handler) return;
  if (dispatcher) {
    boost::asio::post(io, dispatcher->guarded([&handler, args...] { handler(args...); }));
  } else {
    boost::asio::post(io, [&handler, args...] { handler(args...); });
  }
}
}  // namespace

template <class Handler, class... Args>
void ReaderEvents::post(const Handler& handler, Args... args) {
  post_call(io_, dispatcher_, handler, args...);
}
template <class Handler, class... Args>
void WriterEvents::post(const Handler& handler, Args... args) {
  post_call(io_, dispatcher_, handler, args...);
}

ReaderEvents::ReaderEvents(boost::asio::io_context& io, ReaderHandlers handlers)
    : io_(io), handlers_(std::move(handlers)), listener_(dds_create_listener(this)) {
  if (handlers_.on_data) dds_lset_data_available(listener_, &ReaderEvents::data_available);
  if (handlers_.on_deadline_missed) {
    dds_lset_requested_deadline_missed(listener_, &ReaderEvents::deadline_missed);
  }
  // Incompatible QoS is always reported: a silent mismatch is a defect.
  dds_lset_requested_incompatible_qos(listener_, &ReaderEvents::incompatible);
  if (handlers_.on_matched) dds_lset_subscription_matched(listener_, &ReaderEvents::matched);
  if (handlers_.on_liveliness) dds_lset_liveliness_changed(listener_, &ReaderEvents::liveliness);
}

ReaderEvents::ReaderEvents(Dispatcher& dispatcher, ReaderHandlers handlers)
    : ReaderEvents(dispatcher.io(), std::move(handlers)) {
  dispatcher_ = &dispatcher;
}

ReaderEvents::~ReaderEvents() { dds_delete_listener(listener_); }

void ReaderEvents::data_available(dds_entity_t, void* self) {
  auto* e = static_cast<ReaderEvents*>(self);
  if (e->dispatcher_) {
    e->dispatcher_->run_data(e->handlers_.on_data);  // on this (Cyclone's) thread: no hand-off
  } else {
    e->post(e->handlers_.on_data);
  }
}
void ReaderEvents::deadline_missed(dds_entity_t, dds_requested_deadline_missed_status_t s, void* self) {
  auto* e = static_cast<ReaderEvents*>(self);
  e->post(e->handlers_.on_deadline_missed, s.total_count);
}
void ReaderEvents::incompatible(dds_entity_t, dds_requested_incompatible_qos_status_t s, void* self) {
  auto* e = static_cast<ReaderEvents*>(self);
  e->post(e->handlers_.on_incompatible_qos, s.last_policy_id);
}
void ReaderEvents::matched(dds_entity_t, dds_subscription_matched_status_t s, void* self) {
  auto* e = static_cast<ReaderEvents*>(self);
  e->post(e->handlers_.on_matched, s.current_count);
}
void ReaderEvents::liveliness(dds_entity_t, dds_liveliness_changed_status_t s, void* self) {
  auto* e = static_cast<ReaderEvents*>(self);
  e->post(e->handlers_.on_liveliness, static_cast<std::uint32_t>(s.alive_count));
}

WriterEvents::WriterEvents(boost::asio::io_context& io, WriterHandlers handlers)
    : io_(io), handlers_(std::move(handlers)), listener_(dds_create_listener(this)) {
  if (handlers_.on_deadline_missed) {
    dds_lset_offered_deadline_missed(listener_, &WriterEvents::deadline_missed);
  }
  dds_lset_offered_incompatible_qos(listener_, &WriterEvents::incompatible);
  if (handlers_.on_matched) dds_lset_publication_matched(listener_, &WriterEvents::matched);
}

WriterEvents::WriterEvents(Dispatcher& dispatcher, WriterHandlers handlers)
    : WriterEvents(dispatcher.io(), std::move(handlers)) {
  dispatcher_ = &dispatcher;
}

WriterEvents::~WriterEvents() { dds_delete_listener(listener_); }

void WriterEvents::deadline_missed(dds_entity_t, dds_offered_deadline_missed_status_t s, void* self) {
  auto* e = static_cast<WriterEvents*>(self);
  e->post(e->handlers_.on_deadline_missed, s.total_count);
}
void WriterEvents::incompatible(dds_entity_t, dds_offered_incompatible_qos_status_t s, void* self) {
  auto* e = static_cast<WriterEvents*>(self);
  e->post(e->handlers_.on_incompatible_qos, s.last_policy_id);
}
void WriterEvents::matched(dds_entity_t, dds_publication_matched_status_t s, void* self) {
  auto* e = static_cast<WriterEvents*>(self);
  e->post(e->handlers_.on_matched, s.current_count);
}

}  // namespace mao::dds_layer
