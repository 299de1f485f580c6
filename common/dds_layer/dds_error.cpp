#include "dds_layer/dds_error.hpp"

namespace mao::dds_layer {

DdsError::DdsError(const std::string& what, dds_return_t code)
    : std::runtime_error(what + ": " + dds_strretcode(code)), code_(code) {}

dds_entity_t check(dds_entity_t result, const std::string& what) {
  if (result < 0) throw DdsError(what, result);
  return result;
}

}  // namespace mao::dds_layer
