#pragma once
// Typed readers and writers that own their topic and their handlers.
//
//   Reader<mao_msg_EplMeasurement> epl{shell.dds(), {.sample = [this](const auto& s) { on_epl(s); }}};
//   Writer<mao_msg_SubreflectorCommand> command{shell.dds(), {}, topic_qos<mao_msg_SubreflectorCommand>(deadline)};
//   Reader<mao_msg_ComponentStatus> polled{participant};   // no handlers: call take_each yourself
//   Writer<mao_msg_ComponentStatus> own{participant, topic_qos<mao_msg_ComponentStatus>(), Partition{"p"}};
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
//
// An endpoint is in the participant's partition (the telescope's) unless it
// is given a Partition: it then has a subscriber (publisher) of its own in
// that partition only, deleted after it (mao_status: each service's own,
// status_partition.hpp).

#include <dds/dds.h>

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <type_traits>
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

// A partition of an endpoint's own; an empty name: the participant's.
struct Partition {
  std::string name;
};

namespace detail {
inline QosPtr partition_qos(const Partition& partition) {
  QosPtr qos(dds_create_qos(), &dds_delete_qos);
  dds_qset_partition1(qos.get(), partition.name.c_str());
  return qos;
}
// A subscriber (publisher) of its own in `partition`; none for an empty name.
inline Entity own_subscriber(const Participant& participant, const Partition& partition) {
  if (partition.name.empty()) return Entity{};
  return Entity(check(dds_create_subscriber(participant.get(), partition_qos(partition).get(), nullptr),
                      "creating subscriber in partition " + partition.name));
}
inline Entity own_publisher(const Participant& participant, const Partition& partition) {
  if (partition.name.empty()) return Entity{};
  return Entity(check(dds_create_publisher(participant.get(), partition_qos(partition).get(), nullptr),
                      "creating publisher in partition " + partition.name));
}
// " in partition <name>" for an error message; empty for the participant's.
inline std::string in_partition(const Partition& partition) {
  return partition.name.empty() ? std::string() : " in partition " + partition.name;
}
}  // namespace detail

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
// or a unique_ptr). Traits: the topic's name and descriptor, T's own unless
// given (received_command.hpp).
template <class T, std::size_t kBatch = 16, class Traits = TopicTraits<T>>
class Reader {
 public:
  // Polled: no listener; call take_each.
  explicit Reader(const Participant& participant, QosPtr qos = topic_qos<T>(),
                  const std::string& topic_name = Traits::kName)
      : topic_(participant, Traits::descriptor(), topic_name),
        reader_(create(participant, qos.get(), nullptr)) {
    point_buffers();
  }
  // Polled, in a partition of its own.
  Reader(const Participant& participant, QosPtr qos, Partition partition)
      : partition_(std::move(partition)),
        topic_(participant, Traits::descriptor(), Traits::kName),
        subscriber_(detail::own_subscriber(participant, partition_)),
        reader_(create(participant, qos.get(), nullptr)) {
    point_buffers();
  }
  // With handlers: on data available the reader takes every sample into
  // on.sample, then calls on.taken. In `partition` when one is named.
  Reader(const Context& context, ReaderOn<T> on, QosPtr qos = topic_qos<T>(), Partition partition = {})
      : on_(std::move(on)),
        partition_(std::move(partition)),
        events_(context.events(handlers())),
        topic_(context.participant(), Traits::descriptor(), Traits::kName),
        subscriber_(detail::own_subscriber(context.participant(), partition_)),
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
  // Its own partition's name; empty: the participant's (the telescope's).
  const std::string& partition() const noexcept { return partition_.name; }

 private:
  ReaderHandlers handlers() {
    return {.on_data = [this] { take(); },
            .on_deadline_missed = on_.deadline_missed,
            .on_incompatible_qos = on_.incompatible_qos,
            .on_matched = on_.matched,
            .on_liveliness = on_.liveliness};
  }
  Entity create(const Participant& participant, const dds_qos_t* qos, const dds_listener_t* listener) const {
    return Entity(check(dds_create_reader(subscriber_ ? subscriber_.get() : participant.subscriber(), topic_.get(),
                                          qos, listener),
                        "creating reader on " + topic_.name() + detail::in_partition(partition_)));
  }
  void point_buffers() {
    for (std::size_t i = 0; i < kBatch; ++i) pointers_[i] = &buffer_[i];
  }

  ReaderOn<T> on_;
  Partition partition_;
  std::unique_ptr<ReaderEvents> events_;  // null when polled; outlives the reader entity
  Topic topic_;
  Entity subscriber_;  // its own partition's (none: the participant's); outlives the reader entity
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
  // In a partition of its own.
  Writer(const Participant& participant, QosPtr qos, Partition partition)
      : partition_(std::move(partition)),
        topic_(participant, TopicTraits<T>::descriptor(), TopicTraits<T>::kName),
        publisher_(detail::own_publisher(participant, partition_)),
        writer_(create(participant, qos.get(), nullptr)) {}
  // With handlers (offered deadline missed, incompatible QoS, matched). In
  // `partition` when one is named.
  Writer(const Context& context, WriterOn on, QosPtr qos = topic_qos<T>(), Partition partition = {})
      : partition_(std::move(partition)),
        events_(context.events(WriterHandlers{.on_deadline_missed = std::move(on.deadline_missed),
                                              .on_incompatible_qos = std::move(on.incompatible_qos),
                                              .on_matched = std::move(on.matched)})),
        topic_(context.participant(), TopicTraits<T>::descriptor(), TopicTraits<T>::kName),
        publisher_(detail::own_publisher(context.participant(), partition_)),
        writer_(create(context.participant(), qos.get(), events_->listener())) {}
  Writer(Writer&&) noexcept = default;
  Writer& operator=(Writer&&) = delete;  // the old entity would outlive its listener for a moment

  // Returns the DDS return code (0 on success); never throws. Under a
  // Dispatcher lock (in a service's handler) the write is made when the lock
  // is released, and returns 0 (events.hpp: locks never nest).
  dds_return_t write(const T& sample) const noexcept {
    static_assert(std::is_trivially_copyable_v<T>, "a deferred write copies the sample: mao's topics are fixed-size");
    return detail::write_or_defer(writer_.get(), &sample, sizeof(T));
  }
  dds_entity_t get() const noexcept { return writer_.get(); }
  const std::string& topic_name() const noexcept { return topic_.name(); }
  // Its own partition's name; empty: the participant's (the telescope's).
  const std::string& partition() const noexcept { return partition_.name; }

 private:
  Entity create(const Participant& participant, const dds_qos_t* qos, const dds_listener_t* listener) const {
    return Entity(check(dds_create_writer(publisher_ ? publisher_.get() : participant.publisher(), topic_.get(), qos,
                                          listener),
                        "creating writer on " + topic_.name() + detail::in_partition(partition_)));
  }

  Partition partition_;
  std::unique_ptr<WriterEvents> events_;  // null without handlers; outlives the writer entity
  Topic topic_;
  Entity publisher_;  // its own partition's (none: the participant's); outlives the writer entity
  Entity writer_;
};

}  // namespace mao::dds_layer
