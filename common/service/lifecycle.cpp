#include "service/lifecycle.hpp"

namespace mao::service {

const char* to_string(State s) noexcept {
  switch (s) {
    case State::kStandby: return "STANDBY";
    case State::kEnabled: return "ENABLED";
    case State::kFault: return "FAULT";
    case State::kShutdown: return "SHUTDOWN";
  }
  return "unknown";
}

std::string Lifecycle::enable() {
  if (state_ == State::kFault) return "in FAULT (" + reason_ + "): recover first";
  if (state_ == State::kShutdown) return "shutting down";
  if (state_ == State::kEnabled) return "already ENABLED";
  state_ = State::kEnabled;
  reason_ = "enabled by operator";
  return {};
}

std::string Lifecycle::disable() {
  if (state_ != State::kEnabled) return std::string("not ENABLED (") + to_string(state_) + ")";
  state_ = State::kStandby;
  reason_ = "disabled by operator";
  return {};
}

std::string Lifecycle::recover() {
  if (state_ != State::kFault) return std::string("not in FAULT (") + to_string(state_) + ")";
  state_ = State::kStandby;
  reason_ = "recovered by operator";
  return {};
}

void Lifecycle::fault(std::string reason) {
  if (state_ == State::kShutdown) return;
  state_ = State::kFault;
  reason_ = std::move(reason);
}

void Lifecycle::shutdown() {
  state_ = State::kShutdown;
  reason_ = "shutting down";
}

}  // namespace mao::service
