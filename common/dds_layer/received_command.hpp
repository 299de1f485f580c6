#pragma once
// mao_operator_command as the services' command reader receives it: the
// generated OperatorCommand type (same name, same type information, so it
// matches exactly the writers the generated type matches) whose deserialiser
// takes any 32-bit value of `kind`. Cyclone (0.10) drops a sample whose enum
// value lies beyond the type's last literal before any application sees it
// ("deserialization ... failed"), so a foreign writer's out-of-range kind
// went unanswered; received, the shell answers it REJECTED naming the value
// (service_shell.hpp). Writers keep the generated type, which refuses to
// write such a value (DDS_RETCODE_BAD_PARAMETER).
//
// Whoever reads `kind` from a sample of this reader reads it as an integer
// first (received_kind): the enum may hold a value it has no literal for.

#include <dds/dds.h>

#include <cstdint>

#include "dds_layer/topic_traits.hpp"
#include "mao.h"

namespace mao::dds_layer {

struct ReceivedCommandTraits {
  static constexpr const char* kName = TopicTraits<mao_msg_OperatorCommand>::kName;
  static constexpr QosProfile kProfile = TopicTraits<mao_msg_OperatorCommand>::kProfile;
  // The generated descriptor with the limit of `kind`'s values raised to
  // 2^32 - 1; throws std::logic_error if the generated ops do not have the
  // one enum instruction for `kind` this expects.
  static const dds_topic_descriptor_t& descriptor();
};

// The value of `kind` as received, whether or not it names a kind.
std::uint32_t received_kind(const mao_msg_OperatorCommand& command) noexcept;
// Whether `value` is one of OperatorCommandKind's literals.
// The last kind of idl/mao.idl's OperatorCommandKind (the kinds are 0 to it).
inline constexpr std::uint32_t kLastCommandKind = mao_msg_CMD_ACCEPT_WRITER;
bool is_command_kind(std::uint32_t value) noexcept;

}  // namespace mao::dds_layer
