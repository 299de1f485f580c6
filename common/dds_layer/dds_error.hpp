#pragma once
// Errors from the Cyclone DDS C API as exceptions carrying dds_strretcode's
// text. Only creation and configuration throw; the data path returns codes.

#include <dds/dds.h>

#include <stdexcept>
#include <string>

namespace mao::dds_layer {

class DdsError : public std::runtime_error {
 public:
  DdsError(const std::string& what, dds_return_t code);
  dds_return_t code() const noexcept { return code_; }

 private:
  dds_return_t code_;
};

// Returns `result` when it is a valid entity / non-negative code, else throws
// DdsError "<what>: <dds_strretcode>". DDS_RETCODE_NOT_ALLOWED_BY_SECURITY
// (-13: the participant's signed permissions do not grant this topic, or its
// identity was refused) says so in words, with where to look.
dds_entity_t check(dds_entity_t result, const std::string& what);

// True for an error DDS Security refused (a service then exits
// kExitRefusedBySecurity, not "bad configuration").
bool refused_by_security(const DdsError& e) noexcept;

}  // namespace mao::dds_layer
