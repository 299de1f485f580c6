#include "dds_layer/clock.hpp"

#include <random>

namespace mao::dds_layer {

std::uint64_t process_incarnation() {
  // Drawn once (thread-safe static initialisation); random_device is the
  // kernel's entropy, mixed with the start time in case it is a fixed
  // sequence on some platform.
  static const std::uint64_t incarnation = [] {
    std::random_device device;
    std::uint64_t r = (std::uint64_t{device()} << 32) ^ device();
    r ^= static_cast<std::uint64_t>(now_ns()) * 0x9e3779b97f4a7c15ULL;
    return r == 0 ? 1 : r;
  }();
  return incarnation;
}

}  // namespace mao::dds_layer
