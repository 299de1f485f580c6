#pragma once
// The clock of every *_time_ns field on the wire: nanoseconds since the Unix
// epoch (UTC), from the system clock.

#include <chrono>
#include <cstdint>

namespace mao::dds_layer {

inline std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace mao::dds_layer
