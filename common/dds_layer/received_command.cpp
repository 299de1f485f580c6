#include "dds_layer/received_command.hpp"

#include <dds/ddsi/ddsi_cdrstream.h>

#include <cstddef>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace mao::dds_layer {

namespace {

dds_topic_descriptor_t any_kind_descriptor() {
  const dds_topic_descriptor_t& generated = mao_msg_OperatorCommand_desc;
  const std::uint32_t words = dds_stream_countops(generated.m_ops, generated.m_nkeys, generated.m_keys);
  static std::vector<std::uint32_t> ops;  // for the process (Cyclone copies ops into each topic it makes)
  ops.assign(generated.m_ops, generated.m_ops + words);
  int found = 0;
  // An enum member is three words: ADR | ENU, its offset, its largest value.
  for (std::size_t i = 0; i + 2 < ops.size(); ++i) {
    if (DDS_OP(ops[i]) == DDS_OP_ADR && DDS_OP_TYPE(ops[i]) == DDS_OP_VAL_ENU &&
        ops[i + 1] == offsetof(mao_msg_OperatorCommand, kind)) {
      ops[i + 2] = UINT32_MAX;
      ++found;
    }
  }
  if (found != 1) {
    throw std::logic_error("mao::msg::OperatorCommand's generated ops: expected one enum instruction for kind, found " +
                           std::to_string(found));
  }
  dds_topic_descriptor_t d = generated;
  d.m_ops = ops.data();
  return d;
}

}  // namespace

const dds_topic_descriptor_t& ReceivedCommandTraits::descriptor() {
  static const dds_topic_descriptor_t d = any_kind_descriptor();
  return d;
}

std::uint32_t received_kind(const mao_msg_OperatorCommand& command) noexcept {
  static_assert(sizeof command.kind == sizeof(std::uint32_t), "an IDL enum is 32 bits");
  std::uint32_t value = 0;
  std::memcpy(&value, &command.kind, sizeof value);
  return value;
}

bool is_command_kind(std::uint32_t value) noexcept { return value <= kLastCommandKind; }

}  // namespace mao::dds_layer
