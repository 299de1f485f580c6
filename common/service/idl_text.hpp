#pragma once
// The IDL's fixed-size strings (char arrays) as text and back, refusing text
// that does not fit (the operator tools name the value; the shell truncates
// with dds_layer::copy_name instead). Pure (std only).

#include <cstddef>
#include <cstring>
#include <stdexcept>
#include <string>

namespace mao::service {

// Copies `value` into `field`, NUL-padded; throws std::invalid_argument
// "<what> '<value>' is longer than <N-1> characters" when it does not fit.
template <std::size_t N>
void copy_name(char (&field)[N], const std::string& value, const char* what) {
  if (value.size() >= N) {
    throw std::invalid_argument(std::string(what) + " '" + value + "' is longer than " +
                                std::to_string(N - 1) + " characters");
  }
  std::memset(field, 0, N);
  std::memcpy(field, value.data(), value.size());
}

// The text of `field`, up to its first NUL (or all N characters).
template <std::size_t N>
std::string field_string(const char (&field)[N]) {
  return std::string(field, strnlen(field, N));
}

}  // namespace mao::service
