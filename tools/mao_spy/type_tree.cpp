#include "type_tree.hpp"

// The XTypes structs (generated C, installed by cyclonedds-dev). The public
// dds_typeinfo_t / dds_typeobj_t / dds_typeid_t are, in the installed
// dds/ddsi/ddsi_xt_impl.h, single-member wrappers of them
// (struct ddsi_typeinfo { DDS_XTypes_TypeInformation x; } and likewise);
// that header does not compile from C++ (internal list macros), so the
// wrappers are reached through their one member at offset 0.
#include <dds/ddsi/ddsi_xt_typeinfo.h>

#include <cstdio>

namespace mao::spy {

namespace {

std::string hash_key(const DDS_XTypes_TypeIdentifier& id) {
  std::string key(1, static_cast<char>(id._d));
  key.append(reinterpret_cast<const char*>(id._u.equivalence_hash), sizeof id._u.equivalence_hash);
  return key;
}

std::string extensibility(std::uint16_t flags) {
  if (flags & DDS_XTypes_IS_MUTABLE) return "mutable";
  if (flags & DDS_XTypes_IS_APPENDABLE) return "appendable";
  return "final";
}

const char* primitive_name(std::uint8_t tk) {
  switch (tk) {
    case DDS_XTypes_TK_BOOLEAN: return "boolean";
    case DDS_XTypes_TK_BYTE: return "octet";
    case DDS_XTypes_TK_INT16: return "int16";
    case DDS_XTypes_TK_INT32: return "int32";
    case DDS_XTypes_TK_INT64: return "int64";
    case DDS_XTypes_TK_UINT16: return "uint16";
    case DDS_XTypes_TK_UINT32: return "uint32";
    case DDS_XTypes_TK_UINT64: return "uint64";
    case DDS_XTypes_TK_FLOAT32: return "float32";
    case DDS_XTypes_TK_FLOAT64: return "float64";
    case DDS_XTypes_TK_FLOAT128: return "float128";
    case DDS_XTypes_TK_CHAR8: return "char8";
    case DDS_XTypes_TK_CHAR16: return "char16";
    default: return "?";
  }
}

// A struct's or union's kind, name and extensibility.
void aggregate(TypeNode& n, TypeNode::Kind kind, const char* name, std::uint16_t flags) {
  n.kind = kind;
  n.name = name;
  n.extensibility = extensibility(flags);
}

// A struct member or union case from its TypeObject entry.
TypeNode::Member member(const char* name, std::uint32_t id, std::uint16_t flags, const TypeNode* type) {
  TypeNode::Member m;
  m.name = name;
  m.id = id;
  m.type = type;
  m.is_key = (flags & DDS_XTypes_IS_KEY) != 0;
  m.is_optional = (flags & DDS_XTypes_IS_OPTIONAL) != 0;
  m.is_default = (flags & DDS_XTypes_IS_DEFAULT) != 0;
  return m;
}

// An enum's literals or a bitmask's flags: value (position) -> name.
template <class Seq, class ValueOf>
void named_values(TypeNode& n, TypeNode::Kind kind, const char* name, const Seq& seq, ValueOf value_of) {
  n.kind = kind;
  n.name = name;
  for (uint32_t i = 0; i < seq._length; ++i) n.literals[value_of(seq._buffer[i])] = seq._buffer[i].detail.name;
}

}  // namespace

TypeNode* TypeTree::make(TypeNode::Kind kind) {
  nodes_.push_back(std::make_unique<TypeNode>());
  nodes_.back()->kind = kind;
  return nodes_.back().get();
}

const TypeNode* TypeTree::string_node(std::uint32_t bound) {
  auto* n = make(TypeNode::Kind::kString);
  n->bound = bound;
  return n;
}

template <class Defn>
const TypeNode* TypeTree::plain_sequence(const Defn& d) {
  auto* n = make(TypeNode::Kind::kSequence);
  n->bound = d.bound;
  n->element = resolve(*d.element_identifier);
  return n;
}

template <class Defn>
const TypeNode* TypeTree::plain_array(const Defn& d) {
  auto* n = make(TypeNode::Kind::kArray);
  for (uint32_t i = 0; i < d.array_bound_seq._length; ++i) n->dims.push_back(d.array_bound_seq._buffer[i]);
  n->element = resolve(*d.element_identifier);
  return n;
}

const TypeNode* TypeTree::resolve_top(const dds_typeinfo_t* type_info) {
  if (type_info == nullptr) {
    error_ = "the endpoint sent no type information";
    return nullptr;
  }
  const auto& info = *reinterpret_cast<const DDS_XTypes_TypeInformation*>(type_info);
  const auto& complete = info.complete.typeid_with_size.type_id;
  if (complete._d != DDS_XTypes_EK_COMPLETE) {
    error_ = "the endpoint's type information has no COMPLETE type identifier (only MINIMAL, whose member "
             "names are 4-byte hashes)";
    return nullptr;
  }
  const TypeNode* node = resolve(complete);
  return node != nullptr && node->kind != TypeNode::Kind::kUnsupported ? node : nullptr;
}

const TypeNode* TypeTree::resolve(const DDS_XTypes_TypeIdentifier& id) {
  using Kind = TypeNode::Kind;
  switch (id._d) {
    case DDS_XTypes_TK_BOOLEAN: case DDS_XTypes_TK_BYTE: case DDS_XTypes_TK_INT16: case DDS_XTypes_TK_INT32:
    case DDS_XTypes_TK_INT64: case DDS_XTypes_TK_UINT16: case DDS_XTypes_TK_UINT32: case DDS_XTypes_TK_UINT64:
    case DDS_XTypes_TK_FLOAT32: case DDS_XTypes_TK_FLOAT64: case DDS_XTypes_TK_FLOAT128: case DDS_XTypes_TK_CHAR8:
    case DDS_XTypes_TK_CHAR16: {
      auto* n = make(Kind::kPrimitive);
      n->primitive = id._d;
      n->name = primitive_name(id._d);
      return n;
    }
    // The SMALL and LARGE forms differ only in the width of their bounds.
    case DDS_XTypes_TI_STRING8_SMALL: return string_node(id._u.string_sdefn.bound);
    case DDS_XTypes_TI_STRING8_LARGE: return string_node(id._u.string_ldefn.bound);
    case DDS_XTypes_TI_PLAIN_SEQUENCE_SMALL: return plain_sequence(id._u.seq_sdefn);
    case DDS_XTypes_TI_PLAIN_SEQUENCE_LARGE: return plain_sequence(id._u.seq_ldefn);
    case DDS_XTypes_TI_PLAIN_ARRAY_SMALL: return plain_array(id._u.array_sdefn);
    case DDS_XTypes_TI_PLAIN_ARRAY_LARGE: return plain_array(id._u.array_ldefn);
    case DDS_XTypes_EK_COMPLETE:
      break;
    default: {
      auto* n = make(Kind::kUnsupported);
      char why[64];
      std::snprintf(why, sizeof why, "type identifier kind %u", static_cast<unsigned>(id._d));
      n->why = why;
      if (error_.empty()) error_ = std::string("cannot describe a ") + why;
      return n;
    }
  }

  const std::string key = hash_key(id);
  if (auto it = by_hash_.find(key); it != by_hash_.end()) return it->second;
  dds_typeobj_t* object = nullptr;
  const dds_return_t rc =
      dds_get_typeobj(entity_, reinterpret_cast<const dds_typeid_t*>(&id), timeout_, &object);
  if (rc != DDS_RETCODE_OK || object == nullptr) {
    auto* n = make(Kind::kUnsupported);
    n->why = std::string("dds_get_typeobj: ") + dds_strretcode(rc);
    if (error_.empty()) error_ = n->why;
    by_hash_[key] = n;
    return n;
  }
  const auto& to = *reinterpret_cast<const DDS_XTypes_TypeObject*>(object);
  TypeNode* n = make(Kind::kUnsupported);
  by_hash_[key] = n;  // before the members: a recursive type refers to itself
  if (to._d != DDS_XTypes_EK_COMPLETE) {
    n->why = "not a COMPLETE TypeObject";
  } else {
    const auto& c = to._u.complete;
    switch (c._d) {
      case DDS_XTypes_TK_ALIAS: {
        // Aliases are transparent: the node takes the related type's shape.
        const TypeNode* related = resolve(c._u.alias_type.body.common.related_type);
        if (related != nullptr) *n = *related;
        break;
      }
      case DDS_XTypes_TK_STRUCTURE: {
        const auto& s = c._u.struct_type;
        aggregate(*n, Kind::kStruct, s.header.detail.type_name, s.struct_flags);
        if (s.header.base_type._d != DDS_XTypes_TK_NONE) n->base = resolve(s.header.base_type);
        for (uint32_t i = 0; i < s.member_seq._length; ++i) {
          const auto& m = s.member_seq._buffer[i];
          n->members.push_back(
              member(m.detail.name, m.common.member_id, m.common.member_flags, resolve(m.common.member_type_id)));
        }
        break;
      }
      case DDS_XTypes_TK_UNION: {
        const auto& u = c._u.union_type;
        aggregate(*n, Kind::kUnion, u.header.detail.type_name, u.union_flags);
        n->discriminator = resolve(u.discriminator.common.type_id);
        for (uint32_t i = 0; i < u.member_seq._length; ++i) {
          const auto& m = u.member_seq._buffer[i];
          auto c_member = member(m.detail.name, m.common.member_id, m.common.member_flags, resolve(m.common.type_id));
          for (uint32_t l = 0; l < m.common.label_seq._length; ++l) c_member.labels.push_back(m.common.label_seq._buffer[l]);
          n->members.push_back(std::move(c_member));
        }
        break;
      }
      case DDS_XTypes_TK_ENUM:
        named_values(*n, Kind::kEnum, c._u.enumerated_type.header.detail.type_name,
                     c._u.enumerated_type.literal_seq, [](const auto& l) { return std::int64_t{l.common.value}; });
        break;
      case DDS_XTypes_TK_BITMASK:
        named_values(*n, Kind::kBitmask, c._u.bitmask_type.header.detail.type_name, c._u.bitmask_type.flag_seq,
                     [](const auto& f) { return std::int64_t{f.common.position}; });
        break;
      case DDS_XTypes_TK_SEQUENCE: {
        n->kind = Kind::kSequence;
        n->bound = c._u.sequence_type.header.common.bound;
        n->element = resolve(c._u.sequence_type.element.common.type);
        break;
      }
      case DDS_XTypes_TK_ARRAY: {
        n->kind = Kind::kArray;
        const auto& bounds = c._u.array_type.header.common.bound_seq;
        for (uint32_t i = 0; i < bounds._length; ++i) n->dims.push_back(bounds._buffer[i]);
        n->element = resolve(c._u.array_type.element.common.type);
        break;
      }
      default: {
        char why[64];
        std::snprintf(why, sizeof why, "type kind %u (map, bitset, ...)", static_cast<unsigned>(c._d));
        n->why = why;
        break;
      }
    }
  }
  dds_free_typeobj(object);
  if (n->kind == Kind::kUnsupported && error_.empty()) error_ = n->why;
  return n;
}

nlohmann::ordered_json describe(const TypeNode& node) {
  using Kind = TypeNode::Kind;
  nlohmann::ordered_json j;
  switch (node.kind) {
    case Kind::kPrimitive: return node.name;
    case Kind::kString: return node.bound == 0 ? std::string("string") : "string<" + std::to_string(node.bound) + ">";
    case Kind::kEnum:
    case Kind::kBitmask: {
      j["kind"] = node.kind == Kind::kEnum ? "enum" : "bitmask";
      j["name"] = node.name;
      auto& literals = j["literals"] = nlohmann::ordered_json::object();
      for (const auto& [value, name] : node.literals) literals[name] = value;
      return j;
    }
    case Kind::kStruct:
    case Kind::kUnion: {
      j["kind"] = node.kind == Kind::kStruct ? "struct" : "union";
      j["name"] = node.name;
      j["extensibility"] = node.extensibility;
      if (node.base != nullptr) j["base"] = node.base->name;
      if (node.discriminator != nullptr) j["discriminator"] = describe(*node.discriminator);
      auto& members = j["members"] = nlohmann::ordered_json::array();
      for (const auto& m : node.members) {
        nlohmann::ordered_json member;
        member["name"] = m.name;
        // A struct member's type by name only: the tree may be recursive.
        if (m.type == nullptr) {
          member["type"] = nullptr;
        } else if (m.type->kind == Kind::kStruct || m.type->kind == Kind::kUnion) {
          member["type"] = m.type->name;
        } else {
          member["type"] = describe(*m.type);
        }
        if (m.is_key) member["key"] = true;
        if (m.is_optional) member["optional"] = true;
        if (node.kind == Kind::kUnion) member["labels"] = m.labels;
        if (m.is_default) member["default"] = true;
        members.push_back(std::move(member));
      }
      return j;
    }
    case Kind::kSequence:
    case Kind::kArray: {
      j["kind"] = node.kind == Kind::kSequence ? "sequence" : "array";
      if (node.kind == Kind::kSequence && node.bound != 0) j["bound"] = node.bound;
      if (node.kind == Kind::kArray) j["dims"] = node.dims;
      if (node.element == nullptr) {
        j["element"] = nullptr;
      } else if (node.element->kind == Kind::kStruct || node.element->kind == Kind::kUnion) {
        j["element"] = node.element->name;
      } else {
        j["element"] = describe(*node.element);
      }
      return j;
    }
    case Kind::kUnsupported:
      j["kind"] = "unsupported";
      j["why"] = node.why;
      return j;
  }
  return j;
}

}  // namespace mao::spy
