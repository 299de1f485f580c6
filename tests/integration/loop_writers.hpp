#pragma once
// The test as a writer on the loop's topics: EplFeeder plays the sensor
// bridge and the homology model of a controller (g = 0 at elevation 45 deg,
// EPL samples stamped now, about 100 Hz); CommandWriter plays a controller
// for an actuator. Each has its own writer incarnation, and can stamp its
// samples off this host's clock, to play a restarted, second or skewed
// writer.

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "dds_layer/clock.hpp"
#include "dds_layer/endpoints.hpp"
#include "mao.h"
#include "test_bus.hpp"

namespace mao::testing {

class EplFeeder {
 public:
  explicit EplFeeder(TestBus& bus, std::uint64_t incarnation = 0x1111)
      : bus_(bus),
        incarnation_(incarnation),
        epl_writer_(bus.participant(), dds_layer::topic_qos<mao_msg_EplMeasurement>(std::chrono::milliseconds(12))),
        homology_writer_(bus.participant()) {
    // Discovery: until a reader of another participant (the service under
    // test) has matched the EPL writer (bounded), then 0.5 s for that reader
    // to match the writer in turn (its side cannot be seen from here): a
    // sample written before is delivered late, and refused as too old.
    bus_.poll_until([&] { return other_readers(epl_writer_.get()) > 0; }, 10.0);
    bus_.poll_for(0.5);
  }
  // `samples` samples of y (metres), radiators with valid[i] false sent as
  // NaN, one every 10 ms.
  void publish(const Eigen::VectorXd& y, const std::vector<bool>& valid, int samples) {
    for (int k = 0; k < samples; ++k) {
      write_one(y, valid, 0);
      bus_.poll_for(0.01);
    }
  }
  // One homology correction (stamped now) and one EPL sample stamped now +
  // epl_time_offset_ns; returns the EPL sample's sequence number.
  std::uint64_t write_one(const Eigen::VectorXd& y, const std::vector<bool>& valid, std::int64_t epl_time_offset_ns) {
    const auto now = dds_layer::now_ns();
    mao_msg_HomologyCorrection h{};
    std::strncpy(h.telescope_id, "nobeyama45m", sizeof h.telescope_id - 1);
    h.sequence_number = ++sequence_;
    h.writer_incarnation = incarnation_;
    h.source_time_ns = now;
    h.elevation_deg = 45.0;
    h.radiator_count = static_cast<std::uint16_t>(y.size());
    h.in_range = true;
    if (homology_) homology_writer_.write(h);
    mao_msg_EplMeasurement e{};
    std::strncpy(e.telescope_id, "nobeyama45m", sizeof e.telescope_id - 1);
    e.sequence_number = sequence_;
    e.writer_incarnation = incarnation_;
    e.source_time_ns = now + epl_time_offset_ns;
    e.integration_s = 0.01;
    e.radiator_count = static_cast<std::uint16_t>(y.size());
    for (Eigen::Index i = 0; i < y.size(); ++i) {
      e.valid[i] = valid[static_cast<std::size_t>(i)];
      e.epl_m[i] = e.valid[i] ? y(i) : std::numeric_limits<double>::quiet_NaN();
    }
    epl_writer_.write(e);
    return sequence_;
  }
  // A second feeder beside the first writes EPL only (one homology model).
  void without_homology() { homology_ = false; }

 private:
  // Readers matched by `writer` outside the bus's own participant.
  int other_readers(dds_entity_t writer) const {
    dds_guid_t own{};
    dds_get_guid(bus_.participant().get(), &own);
    std::array<dds_instance_handle_t, 16> handles{};
    const dds_return_t n = dds_get_matched_subscriptions(writer, handles.data(), handles.size());
    int others = 0;
    for (dds_return_t k = 0; k < std::min<dds_return_t>(n, static_cast<dds_return_t>(handles.size())); ++k) {
      dds_builtintopic_endpoint_t* e = dds_get_matched_subscription_data(writer, handles[static_cast<std::size_t>(k)]);
      if (e == nullptr) continue;
      if (std::memcmp(e->participant_key.v, own.v, sizeof own.v) != 0) ++others;
      dds_builtintopic_free_endpoint(e);
    }
    return others;
  }

  TestBus& bus_;
  std::uint64_t incarnation_;
  dds_layer::Writer<mao_msg_EplMeasurement> epl_writer_;
  dds_layer::Writer<mao_msg_HomologyCorrection> homology_writer_;
  std::uint64_t sequence_ = 0;
  bool homology_ = true;
};

// Commands for an actuator, as a controller writes them (reliable, the
// actuator's deadline offered).
class CommandWriter {
 public:
  CommandWriter(TestBus& bus, std::uint64_t incarnation, std::chrono::nanoseconds deadline)
      : incarnation_(incarnation),
        writer_(bus.participant(), dds_layer::topic_qos<mao_msg_SubreflectorCommand>(deadline)) {}
  // u per axis, metres; stamped now + time_offset_ns.
  void write(const std::vector<double>& u_m, std::int64_t time_offset_ns = 0) {
    mao_msg_SubreflectorCommand c{};
    std::strncpy(c.telescope_id, "nobeyama45m", sizeof c.telescope_id - 1);
    c.sequence_number = ++sequence_;
    c.writer_incarnation = incarnation_;
    c.source_time_ns = dds_layer::now_ns() + time_offset_ns;
    c.epl_sequence = sequence_;
    c.axis_count = static_cast<std::uint16_t>(u_m.size());
    for (std::size_t i = 0; i < u_m.size(); ++i) c.u_m[i] = c.u_tilde_m[i] = u_m[i];
    writer_.write(c);
  }
  std::uint64_t sequence() const noexcept { return sequence_; }

 private:
  std::uint64_t incarnation_;
  dds_layer::Writer<mao_msg_SubreflectorCommand> writer_;
  std::uint64_t sequence_ = 0;
};

}  // namespace mao::testing
