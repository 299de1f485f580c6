#include "dds_layer/dds_error.hpp"

namespace mao::dds_layer {

DdsError::DdsError(const std::string& what, dds_return_t code)
    : std::runtime_error(what + ": " + dds_strretcode(code)), code_(code) {}

dds_entity_t check(dds_entity_t result, const std::string& what) {
  if (result == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) {
    throw DdsError(what + ": refused by DDS Security (DDS_RETCODE_NOT_ALLOWED_BY_SECURITY): this participant's "
                          "identity is not granted it (its signed permissions, from deploy/security/policy.toml, "
                          "or its certificate; Cyclone's log says which)",
                   result);
  }
  if (result < 0) throw DdsError(what, result);
  return result;
}

bool refused_by_security(const DdsError& e) noexcept { return e.code() == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY; }

}  // namespace mao::dds_layer
