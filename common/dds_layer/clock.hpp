#pragma once
// The clock of every *_time_ns field on the wire: nanoseconds since the Unix
// epoch (UTC), from the system clock; and the incarnation every writer puts
// beside its sequence numbers (idl/mao.idl).

#include <chrono>
#include <cstdint>

namespace mao::dds_layer {

inline std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// This process's incarnation: a random non-zero 64-bit number drawn once,
// the first time it is asked for. A restarted writer has a new one, so its
// sequence numbers (from 1 again) are told apart from the old writer's.
std::uint64_t process_incarnation();

}  // namespace mao::dds_layer
