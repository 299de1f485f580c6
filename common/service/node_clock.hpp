#pragma once
// The time a service passes to its node (common/node): this host's clock and
// the steady clock, read now.

#include <chrono>

#include "node/node_types.hpp"
#include "service/service_shell.hpp"

namespace mao::service {

inline node::Instant node_now() {
  return {.host_ns = now_ns(),
          .steady_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                           std::chrono::steady_clock::now().time_since_epoch())
                           .count()};
}

}  // namespace mao::service
