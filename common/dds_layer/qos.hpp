#pragma once
// The QoS profiles of every mao topic, in one place. Named for their use; the
// README's QoS table lists them with the reasons. A reader's requested
// deadline is never shorter than the writer's offered one: readers request
// the topic's deadline, writers offer the same value.

#include <dds/dds.h>

#include <chrono>
#include <memory>

namespace mao::dds_layer {

using QosPtr = std::unique_ptr<dds_qos_t, decltype(&dds_delete_qos)>;

enum class QosProfile {
  // Periodic measurements (EPL, elevation, homology, disturbance, telemetry,
  // state): best effort, keep last 1, volatile. A late sample is worthless,
  // a newer one replaces it; no retransmission delay on the control path.
  kSensorStream,
  // Subreflector commands: reliable, keep last 1, volatile. The newest
  // command must arrive; older ones are obsolete.
  kCommand,
  // Component status / heartbeat: reliable, keep last 1 per instance,
  // transient-local so a late-joining maoctl or monitor sees every
  // component's latest state at once.
  kLatchedState,
  // Operator commands and acknowledgements: reliable, keep last 32,
  // volatile. Each one matters; none may be dropped behind another.
  kOperatorCommand,
};

const char* to_string(QosProfile profile) noexcept;

// The QoS for `profile` with `deadline` (0: none; Cyclone 0.10 has crashed on
// a deadline of exactly 0, so 0 here means "infinite" and is never passed).
QosPtr make_qos(QosProfile profile, std::chrono::nanoseconds deadline = std::chrono::nanoseconds{0});

}  // namespace mao::dds_layer
