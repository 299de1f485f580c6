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

#include <dds/dds.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "dds_layer/entity.hpp"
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
  StatusWriter(const Participant& participant, const Topic& topic, const std::string& service, const dds_qos_t* qos);
  dds_return_t write(const mao_msg_ComponentStatus& sample) const noexcept { return dds_write(writer_.get(), &sample); }
  dds_entity_t get() const noexcept { return writer_.get(); }

 private:
  Entity publisher_;  // declared first: the writer is deleted before it
  Entity writer_;
};

// Reads every service's status partition (one subscriber and reader per
// service of kStatusServices, all with `qos` and `listener`). Not movable.
class StatusReader {
 public:
  struct Part {
    std::string service;
    std::string partition;
    Entity subscriber;
    Entity reader;  // deleted before its subscriber (members in reverse)
  };
  // Called on each refused sample with what it was and the refusals so far.
  using OnRefused = std::function<void(const std::string& what, std::uint64_t refusals)>;

  StatusReader(const Participant& participant, const Topic& topic, const dds_qos_t* qos,
               const dds_listener_t* listener = nullptr);
  StatusReader(StatusReader&&) = delete;

  // Takes every available sample of every part; calls f(const
  // mao_msg_ComponentStatus&) for each valid one that names its part's
  // service. Returns how many were accepted, or a negative DDS return code.
  template <class F>
  int take_each(F&& f) {
    int accepted = 0;
    for (const auto& part : parts_) {
      for (;;) {
        const dds_return_t n = dds_take(part->reader.get(), pointers_.data(), infos_.data(), kBatch, kBatch);
        if (n < 0) return n;
        for (dds_return_t i = 0; i < n; ++i) {
          const auto k = static_cast<std::size_t>(i);
          if (!infos_[k].valid_data) continue;
          if (!names(buffer_[k], part->service)) {
            refuse(*part, buffer_[k]);
            continue;
          }
          f(buffer_[k]);
          ++accepted;
        }
        if (n < static_cast<dds_return_t>(kBatch)) break;
      }
    }
    return accepted;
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
  void on_refused(OnRefused f) { on_refused_ = std::move(f); }

 private:
  static constexpr std::size_t kBatch = 8;
  std::vector<std::unique_ptr<Part>> parts_;
  std::array<mao_msg_ComponentStatus, kBatch> buffer_{};
  std::array<void*, kBatch> pointers_{};
  std::array<dds_sample_info_t, kBatch> infos_{};
  std::uint64_t refusals_ = 0;
  std::string last_refusal_;
  OnRefused on_refused_;
};

}  // namespace mao::dds_layer
