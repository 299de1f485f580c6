#pragma once
// mao_status: every service's status in a DDS partition of its own
// (README, "DDS Security").
//
// A service's status writer is in the partition "<telescope>.status.<service>"
// (status_partition()). Under DDS Security each identity is granted mao_status
// only in its own partition ("*.status.<identity>", deploy/security/policy.toml),
// and Cyclone 0.10.2's access-control plugin checks every partition of a writer
// against the grant: when the writer is created (check_create_datawriter:
// DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) and again on each reading participant
// (check_remote_datawriter). So an identity cannot write into another service's
// partition.
//
// What a partition cannot say is what the sample names: an identity may still
// write, in its own partition, a status naming another service. A StatusReader
// therefore reads each service's partition with a reader of its own and accepts
// a sample only from the reader of the service it names; any other is refused,
// counted and reported (refusals()). Readers list the services by name
// (kStatusServices) rather than use a wildcard partition: the partition a
// sample came from is then known without asking Cyclone per sample.
//
// Both are typed endpoints (endpoints.hpp): a StatusWriter is a
// Writer<mao_msg_ComponentStatus> in its own Partition, a StatusReader one
// Reader<mao_msg_ComponentStatus> per service's Partition, polled or with
// handlers on a Context.

#include <dds/dds.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "dds_layer/endpoints.hpp"
#include "mao.h"

namespace mao::dds_layer {

// The components that publish mao_status (each service's shell), as in the
// policy's service identities.
inline constexpr std::array<const char*, 5> kStatusServices{"controller", "actuator", "sensor-bridge", "homology",
                                                            "scenario-player"};

// "<telescope_id>.status.<service>".
std::string status_partition(const std::string& telescope_id, const std::string& service);

// A status writer of `service`, in its own partition (a publisher of its own).
class StatusWriter {
 public:
  StatusWriter(const Participant& participant, const std::string& service,
               QosPtr qos = topic_qos<mao_msg_ComponentStatus>());
  dds_return_t write(const mao_msg_ComponentStatus& sample) const noexcept { return writer_.write(sample); }
  dds_entity_t get() const noexcept { return writer_.get(); }
  const std::string& partition() const noexcept { return writer_.partition(); }

 private:
  Writer<mao_msg_ComponentStatus> writer_;
};

// Reads every service's status partition: one Reader (with a subscriber of
// its own) per service of kStatusServices, all with the same QoS. A sample
// is accepted only from the reader of the service it names; any other is
// refused: counted, kept as last_refusal() and handed to on_refused. Not
// movable.
class StatusReader {
 public:
  using Sample = mao_msg_ComponentStatus;
  struct Part {
    std::string service;
    std::unique_ptr<Reader<Sample, 8>> reader;  // in status_partition(telescope, service)
    const std::string& partition() const noexcept { return reader->partition(); }
  };
  // Called on each refused sample with what it was and the refusals so far.
  using OnRefused = std::function<void(const std::string& what, std::uint64_t refusals)>;

  // Polled: call take_each.
  explicit StatusReader(const Participant& participant, QosPtr qos = topic_qos<Sample>());
  // With handlers: on.sample gets each accepted sample, on.taken follows a
  // take that accepted one; the status handlers (deadline, incompatible QoS,
  // matched, liveliness) are each part's (matched: that partition's writers).
  StatusReader(const Context& context, ReaderOn<Sample> on, QosPtr qos = topic_qos<Sample>(),
               OnRefused on_refused = {});
  StatusReader(StatusReader&&) = delete;

  // Takes every available sample of every part; calls f(const
  // mao_msg_ComponentStatus&) for each valid one that names its part's
  // service. Returns how many were accepted, or a negative DDS return code.
  template <class F>
  int take_each(F&& f) {
    int accepted = 0;
    for (const auto& part : parts_) {
      const int n = part->reader->take_each([&](const Sample& s) {
        if (!names(s, part->service)) {
          refuse(*part, s);
          return;
        }
        f(s);
        ++accepted;
      });
      if (n < 0) return n;
    }
    return accepted;
  }

  // With handlers: takes every available sample of every part into them;
  // returns how many were valid (accepted or refused).
  int take() {
    int valid = 0;
    for (const auto& part : parts_) valid += std::max(part->reader->take(), 0);
    return valid;
  }

  // Whether a status sample names `service` (its key).
  static bool names(const mao_msg_ComponentStatus& s, const std::string& service) noexcept {
    return std::strncmp(s.service, service.c_str(), sizeof s.service) == 0;
  }
  // Counts and reports a refused sample read by `part` (for callers taking
  // from parts() themselves).
  void refuse(const Part& part, const mao_msg_ComponentStatus& s);

  const std::vector<std::unique_ptr<Part>>& parts() const noexcept { return parts_; }
  // The reader of one service's partition (0 for a service not listed).
  dds_entity_t get(const std::string& service) const noexcept;
  std::uint64_t refusals() const noexcept { return refusals_; }
  const std::string& last_refusal() const noexcept { return last_refusal_; }
  // Set before samples can arrive (or pass it to the constructor): the
  // handlers read it on Cyclone's thread.
  void on_refused(OnRefused f) { on_refused_ = std::move(f); }

 private:
  ReaderOn<Sample> on_;
  OnRefused on_refused_;
  std::uint64_t refusals_ = 0;
  std::string last_refusal_;
  bool accepted_ = false;                    // in the current take (handlers)
  std::vector<std::unique_ptr<Part>> parts_;  // last: deleted first
};

// The reader of T's topic for a tool observing every topic (monitor,
// recorder): Reader<T>, and for mao_status a StatusReader (same constructors).
template <class T>
using ObserverReader = std::conditional_t<std::is_same_v<T, mao_msg_ComponentStatus>, StatusReader, Reader<T>>;

}  // namespace mao::dds_layer
