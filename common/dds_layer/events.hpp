#pragma once
// Cyclone DDS listeners whose callbacks run on Cyclone's own threads and do
// nothing there but post the work into the service's Boost.Asio io_context,
// so that every piece of service state is touched on that one thread.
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

namespace mao::dds_layer {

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
  ReaderEvents(boost::asio::io_context& io, ReaderHandlers handlers);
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

  boost::asio::io_context& io_;
  ReaderHandlers handlers_;
  dds_listener_t* listener_;
};

class WriterEvents {
 public:
  WriterEvents(boost::asio::io_context& io, WriterHandlers handlers);
  ~WriterEvents();
  WriterEvents(const WriterEvents&) = delete;
  WriterEvents& operator=(const WriterEvents&) = delete;
  const dds_listener_t* listener() const noexcept { return listener_; }

 private:
  static void deadline_missed(dds_entity_t, dds_offered_deadline_missed_status_t s, void* self);
  static void incompatible(dds_entity_t, dds_offered_incompatible_qos_status_t s, void* self);
  static void matched(dds_entity_t, dds_publication_matched_status_t s, void* self);

  boost::asio::io_context& io_;
  WriterHandlers handlers_;
  dds_listener_t* listener_;
};

}  // namespace mao::dds_layer
