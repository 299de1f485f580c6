#pragma once
// Text into the IDL's fixed-size strings (bounded, so samples stay fixed-size).

#include <algorithm>
#include <cstddef>
#include <string>

namespace mao::dds_layer {

// Copies text into a fixed-size IDL string, truncating.
template <std::size_t N>
void copy_name(char (&dst)[N], const std::string& src) {
  const std::size_t n = std::min(src.size(), N - 1);
  src.copy(dst, n);
  dst[n] = '\0';
}

}  // namespace mao::dds_layer
