#pragma once
// The lifecycle every mao service shares (pure):
//
//   STANDBY --enable--> ENABLED --disable--> STANDBY
//      any  --fault(reason)--> FAULT --recover--> STANDBY
//
// Transitions that do not apply are refused with the reason, and the state
// is unchanged.

#include <string>

namespace mao::service {

enum class State { kStandby, kEnabled, kFault, kShutdown };

const char* to_string(State s) noexcept;

class Lifecycle {
 public:
  State state() const noexcept { return state_; }
  const std::string& reason() const noexcept { return reason_; }

  // Each returns an empty string on success, else why it was refused.
  std::string enable();
  std::string disable();
  std::string recover();
  void fault(std::string reason);
  void shutdown();

 private:
  State state_ = State::kStandby;
  std::string reason_ = "started";
};

}  // namespace mao::service
