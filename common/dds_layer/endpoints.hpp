#pragma once
// Typed readers and writers that own their topic and their handlers.
//
//   Reader<mao_msg_EplMeasurement> epl{shell.dds(), {.sample = [this](const auto& s) { on_epl(s); }}};
//   Writer<mao_msg_SubreflectorCommand> command{shell.dds(), {}, topic_qos<mao_msg_SubreflectorCommand>(deadline)};
//   Reader<mao_msg_ComponentStatus> polled{participant};   // no handlers: call take_each yourself
//
// Name, type descriptor and QoS profile come from the topic table
// (topic_traits.hpp); the QoS argument, when given, is the profile's with the
// endpoint's own additions (a deadline, USER_DATA, ignore-local). Each object
// creates its topic, then its listener, then its entity, and deletes them
// child-first, so there is no declaration order to get right. Where the
// handlers run is the Context's (events.hpp: a service's Dispatcher, or a
// tool's io_context). Creation failures throw DdsError naming the topic
// ("creating reader on mao_epl: ..."; a topic DDS Security's permissions do
// not grant says so, dds_error.hpp).

#include <dds/dds.h>

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <utility>

#include "dds_layer/entity.hpp"
#include "dds_layer/events.hpp"
#include "dds_layer/topic_traits.hpp"

namespace mao::dds_layer {

// A participant and where its endpoints' handlers run.
class Context {
 public:
  // A service's: handlers run as the Dispatcher says (events.hpp).
  Context(const Participant& participant, Dispatcher& dispatcher)
      : participant_(participant), io_(dispatcher.io()), dispatcher_(&dispatcher) {}
  // A tool's: every handler posted into io.
  Context(const Participant& participant, boost::asio::io_context& io) : participant_(participant), io_(io) {}

  const Participant& participant() const noexcept { return participant_; }
  std::unique_ptr<ReaderEvents> events(ReaderHandlers handlers) const { return make<ReaderEvents>(std::move(handlers)); }
  std::unique_ptr<WriterEvents> events(WriterHandlers handlers) const { return make<WriterEvents>(std::move(handlers)); }

 private:
  const Participant& participant_;
  boost::asio::io_context& io_;
  Dispatcher* dispatcher_ = nullptr;

  template <class Events, class Handlers>
  std::unique_ptr<Events> make(Handlers handlers) const {
    return dispatcher_ ? std::make_unique<Events>(*dispatcher_, std::move(handlers))
                       : std::make_unique<Events>(io_, std::move(handlers));
  }
};

// What a Reader<T> does with what arrives; every member may be empty.
template <class T>
struct ReaderOn {
  std::function<void(const T&)> sample{};                          // each valid sample, in order
  std::function<void()> taken{};                                   // after a take that had a valid sample
  std::function<void(std::uint32_t total)> deadline_missed{};      // requested deadline missed
  std::function<void(std::uint32_t policy_id)> incompatible_qos{};
  std::function<void(std::uint32_t current_writers)> matched{};    // subscription matched
  std::function<void(std::uint32_t alive_writers)> liveliness{};   // liveliness changed
};

// A reader of T's topic. Samples are taken into buffers the reader owns (no
// loans, no allocation for mao's fixed-size types). Not movable: the
// listener and the buffers point into it (hold it in a member, an optional
// or a unique_ptr).
template <class T, std::size_t kBatch = 16>
class Reader {
 public:
  // Polled: no listener; call take_each.
  explicit Reader(const Participant& participant, QosPtr qos = topic_qos<T>(),
                  const std::string& topic_name = TopicTraits<T>::kName)
      : topic_(participant, TopicTraits<T>::descriptor(), topic_name),
        reader_(create(participant, qos.get(), nullptr)) {
    point_buffers();
  }
  // With handlers: on data available the reader takes every sample into
  // on.sample, then calls on.taken.
  Reader(const Context& context, ReaderOn<T> on, QosPtr qos = topic_qos<T>())
      : on_(std::move(on)),
        events_(context.events(handlers())),
        topic_(context.participant(), TopicTraits<T>::descriptor(), TopicTraits<T>::kName),
        reader_(create(context.participant(), qos.get(), events_->listener())) {
    point_buffers();
  }
  Reader(Reader&&) = delete;

  // Takes every available sample; calls f(const T&) for each valid one.
  // Returns the number of valid samples, or a negative DDS return code.
  template <class F>
  int take_each(F&& f) {
    int valid = 0;
    for (;;) {
      const dds_return_t n = dds_take(reader_.get(), pointers_.data(), infos_.data(), kBatch, kBatch);
      if (n < 0) return n;
      for (dds_return_t i = 0; i < n; ++i) {
        if (infos_[static_cast<std::size_t>(i)].valid_data) {
          f(buffer_[static_cast<std::size_t>(i)]);
          ++valid;
        }
      }
      if (n < static_cast<dds_return_t>(kBatch)) return valid;
    }
  }
  // Takes every available sample into the handlers; returns how many were valid.
  int take() {
    const int valid = on_.sample ? take_each(on_.sample) : take_each([](const T&) {});
    if (valid > 0 && on_.taken) on_.taken();
    return valid;
  }

  dds_entity_t get() const noexcept { return reader_.get(); }
  const std::string& topic_name() const noexcept { return topic_.name(); }

 private:
  ReaderHandlers handlers() {
    return {.on_data = [this] { take(); },
            .on_deadline_missed = on_.deadline_missed,
            .on_incompatible_qos = on_.incompatible_qos,
            .on_matched = on_.matched,
            .on_liveliness = on_.liveliness};
  }
  Entity create(const Participant& participant, const dds_qos_t* qos, const dds_listener_t* listener) const {
    return Entity(check(dds_create_reader(participant.subscriber(), topic_.get(), qos, listener),
                        "creating reader on " + topic_.name()));
  }
  void point_buffers() {
    for (std::size_t i = 0; i < kBatch; ++i) pointers_[i] = &buffer_[i];
  }

  ReaderOn<T> on_;
  std::unique_ptr<ReaderEvents> events_;  // null when polled; outlives the reader entity
  Topic topic_;
  Entity reader_;
  std::array<T, kBatch> buffer_{};
  std::array<void*, kBatch> pointers_{};
  std::array<dds_sample_info_t, kBatch> infos_{};
};

// What a Writer<T> reports; every member may be empty.
struct WriterOn {
  std::function<void(std::uint32_t total)> deadline_missed{};     // offered deadline missed
  std::function<void(std::uint32_t policy_id)> incompatible_qos{};
  std::function<void(std::uint32_t current_readers)> matched{};   // publication matched
};

// A writer of T's topic. Movable.
template <class T>
class Writer {
 public:
  explicit Writer(const Participant& participant, QosPtr qos = topic_qos<T>(),
                  const std::string& topic_name = TopicTraits<T>::kName)
      : topic_(participant, TopicTraits<T>::descriptor(), topic_name),
        writer_(create(participant, qos.get(), nullptr)) {}
  // With handlers (offered deadline missed, incompatible QoS, matched).
  Writer(const Context& context, WriterOn on, QosPtr qos = topic_qos<T>())
      : events_(context.events(WriterHandlers{.on_deadline_missed = std::move(on.deadline_missed),
                                              .on_incompatible_qos = std::move(on.incompatible_qos),
                                              .on_matched = std::move(on.matched)})),
        topic_(context.participant(), TopicTraits<T>::descriptor(), TopicTraits<T>::kName),
        writer_(create(context.participant(), qos.get(), events_->listener())) {}
  Writer(Writer&&) noexcept = default;
  Writer& operator=(Writer&&) = delete;  // the old entity would outlive its listener for a moment

  // Returns the DDS return code (0 on success); never throws.
  dds_return_t write(const T& sample) const noexcept { return dds_write(writer_.get(), &sample); }
  dds_entity_t get() const noexcept { return writer_.get(); }
  const std::string& topic_name() const noexcept { return topic_.name(); }

 private:
  Entity create(const Participant& participant, const dds_qos_t* qos, const dds_listener_t* listener) const {
    return Entity(check(dds_create_writer(participant.publisher(), topic_.get(), qos, listener),
                        "creating writer on " + topic_.name()));
  }

  std::unique_ptr<WriterEvents> events_;  // null without handlers; outlives the writer entity
  Topic topic_;
  Entity writer_;
};

}  // namespace mao::dds_layer
