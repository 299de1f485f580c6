#pragma once
// The test's own DDS participant: readers for what the services publish,
// writers for operator commands; polled from the test thread.

#include <chrono>
#include <cstring>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "dds_layer/domain.hpp"
#include "dds_layer/endpoints.hpp"
#include "dds_layer/status_partition.hpp"
#include "mao.h"

namespace mao::testing {

inline std::string text(const char* fixed, std::size_t size) { return {fixed, strnlen(fixed, size)}; }

class TestBus {
 public:
  explicit TestBus(int domain)
      : participant_(static_cast<dds_domainid_t>(domain), "nobeyama45m"),
        telemetry_(participant_, deep<mao_msg_ControllerTelemetry>()),
        state_(participant_, deep<mao_msg_SubreflectorState>()),
        disturbance_(participant_, deep<mao_msg_Disturbance>()),
        epl_(participant_, deep<mao_msg_EplMeasurement>()),
        status_(participant_, deep<mao_msg_ComponentStatus>()),
        ack_(participant_, deep<mao_msg_OperatorAck>()),
        command_writer_(participant_) {}

  std::vector<mao_msg_ControllerTelemetry> telemetry;
  std::vector<mao_msg_SubreflectorState> states;
  std::vector<mao_msg_Disturbance> disturbances;
  std::vector<mao_msg_EplMeasurement> epls;
  std::vector<mao_msg_ComponentStatus> statuses;
  std::vector<mao_msg_OperatorAck> acks;

  void drain() {
    telemetry_.take_each([this](const auto& s) { telemetry.push_back(s); });
    state_.take_each([this](const auto& s) { states.push_back(s); });
    disturbance_.take_each([this](const auto& s) { disturbances.push_back(s); });
    epl_.take_each([this](const auto& s) { epls.push_back(s); });
    status_.take_each([this](const auto& s) { statuses.push_back(s); });
    ack_.take_each([this](const auto& s) { acks.push_back(s); });
  }

  // Drains every 2 ms until `done()` or the timeout; returns done().
  bool poll_until(const std::function<bool()>& done, double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < end) {
      drain();
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    drain();
    return done();
  }
  // Status samples refused (one naming another service than its partition's).
  std::uint64_t status_refusals() const { return status_.refusals(); }
  const std::string& last_status_refusal() const { return status_.last_refusal(); }
  void poll_for(double seconds) {
    poll_until([] { return false; }, seconds);
  }

  // The newest status of a component, or nullptr.
  const mao_msg_ComponentStatus* latest_status(const std::string& component) const {
    for (auto it = statuses.rbegin(); it != statuses.rend(); ++it) {
      if (text(it->service, sizeof it->service) == component) return &*it;
    }
    return nullptr;
  }

  std::uint64_t send(const std::string& component, mao_msg_OperatorCommandKind kind,
                     const std::vector<double>& values = {}) {
    return send_as(++command_id_, component, kind, values);
  }
  // The same with a chosen command id (a re-sent command reuses its id).
  std::uint64_t send_as(std::uint64_t command_id, const std::string& component, mao_msg_OperatorCommandKind kind,
                        const std::vector<double>& values = {}) {
    mao_msg_OperatorCommand c{};
    std::strncpy(c.telescope_id, "nobeyama45m", sizeof c.telescope_id - 1);
    std::strncpy(c.service, component.c_str(), sizeof c.service - 1);
    c.command_id = command_id;
    std::strncpy(c.issuer, "test", sizeof c.issuer - 1);
    c.kind = kind;
    c.value_count = static_cast<std::uint16_t>(values.size());
    for (std::size_t i = 0; i < values.size(); ++i) c.values[i] = values[i];
    command_writer_.write(c);
    return c.command_id;
  }

  const dds_layer::Participant& participant() const noexcept { return participant_; }

  // The final ack (COMPLETED / REJECTED) for a command, waiting up to 5 s.
  const mao_msg_OperatorAck* final_ack(std::uint64_t id) {
    const mao_msg_OperatorAck* found = nullptr;
    poll_until(
        [&] {
          for (const auto& a : acks) {
            if (a.command_id == id && a.result != mao_msg_ACK_ACCEPTED) found = &a;
          }
          return found != nullptr;
        },
        5.0);
    return found;
  }
  bool accepted(std::uint64_t id) const {
    for (const auto& a : acks) {
      if (a.command_id == id && a.result == mao_msg_ACK_ACCEPTED) return true;
    }
    return false;
  }

 private:
  // The services' QoS with a deep history, so polling loses nothing
  // (history depth does not affect writer / reader compatibility).
  template <class T>
  static dds_layer::QosPtr deep() {
    auto q = dds_layer::topic_qos<T>();
    dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1000);
    return q;
  }

  dds_layer::Participant participant_;
  dds_layer::Reader<mao_msg_ControllerTelemetry, 64> telemetry_;
  dds_layer::Reader<mao_msg_SubreflectorState, 64> state_;
  dds_layer::Reader<mao_msg_Disturbance, 64> disturbance_;
  dds_layer::Reader<mao_msg_EplMeasurement, 64> epl_;
  dds_layer::StatusReader status_;  // every service's partition
  dds_layer::Reader<mao_msg_OperatorAck> ack_;
  dds_layer::Writer<mao_msg_OperatorCommand> command_writer_;
  std::uint64_t command_id_ = 1000;
};

// Polls until the four loop services (homology, actuator, controller, sensor
// bridge) have each published a status, or timeout_s.
inline bool loop_services_reported(TestBus& bus, double timeout_s) {
  return bus.poll_until(
      [&] {
        for (const char* c : {"homology", "actuator", "controller", "sensor-bridge"}) {
          if (bus.latest_status(c) == nullptr) return false;
        }
        return true;
      },
      timeout_s);
}

}  // namespace mao::testing
