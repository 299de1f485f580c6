#include "dds_layer/names.hpp"

namespace mao::dds_layer {

const char* name(mao_msg_LifecycleState v) noexcept {
  switch (v) {
    case mao_msg_STATE_STANDBY: return "STANDBY";
    case mao_msg_STATE_ENABLED: return "ENABLED";
    case mao_msg_STATE_FAULT: return "FAULT";
    case mao_msg_STATE_SHUTDOWN: return "SHUTDOWN";
  }
  return "?";
}
const char* name(mao_msg_ControllerMode v) noexcept {
  switch (v) {
    case mao_msg_MODE_STANDBY: return "STANDBY";
    case mao_msg_MODE_CLOSED_LOOP: return "CLOSED_LOOP";
    case mao_msg_MODE_DRY_RUN: return "DRY_RUN";
    case mao_msg_MODE_HOLD: return "HOLD";
    case mao_msg_MODE_FAULT: return "FAULT";
  }
  return "?";
}
const char* name(mao_msg_OperatorCommandKind v) noexcept {
  switch (v) {
    case mao_msg_CMD_ENABLE: return "ENABLE";
    case mao_msg_CMD_DISABLE: return "DISABLE";
    case mao_msg_CMD_RECOVER: return "RECOVER";
    case mao_msg_CMD_RESET: return "RESET";
    case mao_msg_CMD_SET_GAINS: return "SET_GAINS";
    case mao_msg_CMD_SET_EPL_OFFSET: return "SET_EPL_OFFSET";
    case mao_msg_CMD_SET_DRY_RUN: return "SET_DRY_RUN";
    case mao_msg_CMD_STATUS: return "STATUS";
    case mao_msg_CMD_CONFIRM_OFFSETS: return "CONFIRM_OFFSETS";
    case mao_msg_CMD_ACCEPT_WRITER: return "ACCEPT_WRITER";
    case mao_msg_CMD_UNKNOWN: return "UNKNOWN";
  }
  return "?";
}
const char* name(mao_msg_AckResult v) noexcept {
  switch (v) {
    case mao_msg_ACK_ACCEPTED: return "ACCEPTED";
    case mao_msg_ACK_REJECTED: return "REJECTED";
    case mao_msg_ACK_COMPLETED: return "COMPLETED";
  }
  return "?";
}
const char* name(mao_msg_FaultState v) noexcept {
  switch (v) {
    case mao_msg_FAULT_PENDING: return "PENDING";
    case mao_msg_FAULT_ACTIVE: return "ACTIVE";
    case mao_msg_FAULT_CLEARED: return "CLEARED";
  }
  return "UNKNOWN";  // as mao-record has always written it
}

}  // namespace mao::dds_layer
