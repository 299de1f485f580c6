#pragma once
// One topic's reader with its listener, for tools that observe topics: the topic,
// the ReaderEvents (declared before the reader, so it outlives it) and a
// Reader<T> whose data-available callback, run on the io_context's thread,
// takes every sample into the reader's own buffers and hands each to
// `on_sample`. Not movable (the callbacks hold `this`): keep it in a
// unique_ptr.

#include <functional>
#include <type_traits>
#include <utility>

#include "dds_layer/entity.hpp"
#include "dds_layer/events.hpp"
#include "dds_layer/status_partition.hpp"

namespace mao::dds_layer {

template <class T>
class Subscription {
 public:
  using OnSample = std::function<void(const T&)>;

  // `extra`: other reader events (deadline missed, incompatible QoS, ...);
  // its on_data is replaced.
  Subscription(boost::asio::io_context& io, const Participant& participant,
               const dds_topic_descriptor_t& descriptor, const char* topic_name,
               const dds_qos_t* qos, OnSample on_sample, ReaderHandlers extra = {})
      : on_sample_(std::move(on_sample)),
        events_(io, with_data(std::move(extra))),
        topic_(participant, descriptor, topic_name),
        reader_(participant, topic_, qos, events_.listener()) {}
  Subscription(const Subscription&) = delete;
  Subscription& operator=(const Subscription&) = delete;

  // Takes every available sample now; returns how many were valid.
  int take() { return reader_.take_each(on_sample_); }
  dds_entity_t reader() const noexcept { return reader_.get(); }

 private:
  ReaderHandlers with_data(ReaderHandlers handlers) {
    handlers.on_data = [this] { take(); };
    return handlers;
  }

  OnSample on_sample_;
  ReaderEvents events_;
  Topic topic_;
  // mao_status: one reader per service's partition (status_partition.hpp).
  std::conditional_t<std::is_same_v<T, mao_msg_ComponentStatus>, StatusReader, Reader<T>> reader_;
};

}  // namespace mao::dds_layer
