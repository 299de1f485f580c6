#include "dds_layer/qos.hpp"

namespace mao::dds_layer {

const char* to_string(QosProfile profile) noexcept {
  switch (profile) {
    case QosProfile::kSensorStream: return "sensor-stream";
    case QosProfile::kCommand: return "command";
    case QosProfile::kLatchedState: return "latched-state";
    case QosProfile::kOperatorCommand: return "operator-command";
  }
  return "unknown";
}

QosPtr make_qos(QosProfile profile, std::chrono::nanoseconds deadline) {
  QosPtr qos(dds_create_qos(), &dds_delete_qos);
  switch (profile) {
    case QosProfile::kSensorStream:
      dds_qset_reliability(qos.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
      break;
    case QosProfile::kCommand:
      dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
      break;
    case QosProfile::kLatchedState:
      dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_durability(qos.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
      break;
    case QosProfile::kOperatorCommand:
      dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 32);
      dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
      break;
  }
  if (deadline.count() > 0) dds_qset_deadline(qos.get(), static_cast<dds_duration_t>(deadline.count()));
  return qos;
}

}  // namespace mao::dds_layer
