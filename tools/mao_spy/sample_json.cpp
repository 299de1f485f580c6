#include "sample_json.hpp"

#include <dds/ddsc/dds_opcodes.h>
#include <dds/ddsi/ddsi_xt_typeinfo.h>

#include <cmath>
#include <cstdio>
#include <cstring>

namespace mao::spy {

namespace {

using json = nlohmann::ordered_json;
using Kind = TypeNode::Kind;

[[noreturn]] void unsupported(const char* what, std::uint32_t insn) {
  char text[96];
  std::snprintf(text, sizeof text, "%s (op word 0x%08x)", what, insn);
  throw UnsupportedOps(text);
}

// The schema node for a value of op type `type`, or nullptr when the tree
// says something else (then the value is printed without names).
const TypeNode* expect(const TypeNode* node, std::initializer_list<Kind> kinds) {
  if (node == nullptr) return nullptr;
  for (auto k : kinds) {
    if (node->kind == k) return node;
  }
  return nullptr;
}

template <class T>
T load(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

json floating(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// A primitive of op type nBY / BLN at `p`; `flags`: the op's FP / SGN flags.
json primitive(dds_stream_typecode type, std::uint32_t flags, const char* p, const TypeNode* node) {
  bool fp = (flags & DDS_OP_FLAG_FP) != 0;
  bool sgn = (flags & DDS_OP_FLAG_SGN) != 0;
  // The tree knows better where it has the member: the type builder leaves
  // the FP / SGN flags off union cases (JEQ4), so a double case would read
  // as an integer.
  if (node != nullptr && node->kind == Kind::kPrimitive) {
    const auto tk = node->primitive;
    fp = tk == DDS_XTypes_TK_FLOAT32 || tk == DDS_XTypes_TK_FLOAT64;
    sgn = tk == DDS_XTypes_TK_INT16 || tk == DDS_XTypes_TK_INT32 || tk == DDS_XTypes_TK_INT64;
  }
  switch (type) {
    case DDS_OP_VAL_BLN: return load<std::uint8_t>(p) != 0;
    case DDS_OP_VAL_1BY:
      if (node != nullptr && node->kind == Kind::kPrimitive && node->primitive == DDS_XTypes_TK_CHAR8) {
        return std::string(1, *p);
      }
      if (node != nullptr && node->kind == Kind::kPrimitive && node->primitive == DDS_XTypes_TK_BOOLEAN) {
        return *p != 0;
      }
      return sgn ? json(load<std::int8_t>(p)) : json(load<std::uint8_t>(p));
    case DDS_OP_VAL_2BY: return sgn ? json(load<std::int16_t>(p)) : json(load<std::uint16_t>(p));
    case DDS_OP_VAL_4BY:
      if (fp) return floating(load<float>(p));
      return sgn ? json(load<std::int32_t>(p)) : json(load<std::uint32_t>(p));
    case DDS_OP_VAL_8BY:
      if (fp) return floating(load<double>(p));
      return sgn ? json(load<std::int64_t>(p)) : json(load<std::uint64_t>(p));
    default: unsupported("not a primitive", static_cast<std::uint32_t>(type));
  }
}

// Storage size of an enum / bitmask from the op's size flags.
std::size_t stored_size(std::uint32_t flags) { return DDS_OP_FLAGS_SZ(flags); }

std::uint64_t load_unsigned(const char* p, std::size_t size) {
  switch (size) {
    case 1: return load<std::uint8_t>(p);
    case 2: return load<std::uint16_t>(p);
    case 4: return load<std::uint32_t>(p);
    default: return load<std::uint64_t>(p);
  }
}

json enumerated(std::uint32_t flags, const char* p, const TypeNode* node) {
  // Enums are stored unsigned in Cyclone (values 0..max).
  const auto value = static_cast<std::int64_t>(load_unsigned(p, stored_size(flags)));
  if (node = expect(node, {Kind::kEnum}); node != nullptr) {
    if (auto it = node->literals.find(value); it != node->literals.end()) return it->second;
  }
  return value;
}

json bitmask(std::uint32_t flags, const char* p, const TypeNode* node) {
  const std::uint64_t value = load_unsigned(p, stored_size(flags));
  node = expect(node, {Kind::kBitmask});
  if (node == nullptr) return value;
  json set = json::array();
  for (unsigned bit = 0; bit < 64; ++bit) {
    if ((value >> bit & 1u) == 0) continue;
    auto it = node->literals.find(bit);
    set.push_back(it != node->literals.end() ? json(it->second) : json(bit));
  }
  return set;
}

json text(const char* p, std::size_t max) { return std::string(p, strnlen(p, max)); }

// "m3": a member's name by position (or id) when the tree has none.
std::string positional(std::uint32_t k) {
  std::string name = "m";
  name += std::to_string(k);
  return name;
}

bool is_char(const TypeNode* node) {
  return node != nullptr && node->kind == Kind::kPrimitive && node->primitive == DDS_XTypes_TK_CHAR8;
}

class Walker {
 public:
  // An aggregated type (struct or union) whose ops start at `op`.
  json aggregate(const std::uint32_t* op, const char* data, const TypeNode* node) {
    if (DDS_OP(*op) == DDS_OP_DLC) ++op;
    if (DDS_OP(*op) == DDS_OP_PLC) {
      json obj = json::object();
      mutable_members(op + 1, data, expect(node, {Kind::kStruct}), obj);
      return obj;
    }
    if (DDS_OP(*op) == DDS_OP_ADR && DDS_OP_TYPE(*op) == DDS_OP_VAL_UNI) return union_at(op, data, node);
    json obj = json::object();
    members(op, data, expect(node, {Kind::kStruct}), obj);
    return obj;
  }

 private:
  // Final / appendable struct members from `op` up to RTS, into `obj`.
  void members(const std::uint32_t* op, const char* data, const TypeNode* node, json& obj) {
    // The tree's names apply only if it has as many members as the ops.
    std::size_t own = 0;
    for (const std::uint32_t* p = op; DDS_OP(*p) != DDS_OP_RTS; p += length(p)) {
      if (DDS_OP(*p) != DDS_OP_ADR) unsupported("struct member that is not an ADR", *p);
      if ((*p & DDS_OP_FLAG_BASE) == 0 || DDS_OP_TYPE(*p) != DDS_OP_VAL_EXT) ++own;
    }
    if (node != nullptr && node->members.size() != own) node = nullptr;
    std::size_t k = 0;
    for (; DDS_OP(*op) != DDS_OP_RTS; op += length(op)) {
      if ((*op & DDS_OP_FLAG_BASE) != 0 && DDS_OP_TYPE(*op) == DDS_OP_VAL_EXT) {
        // The base type's members come first, in the same object.
        members(skip_dlc(op + DDS_OP_JUMP(op[2])), data + op[1], node != nullptr ? node->base : nullptr, obj);
        continue;
      }
      const TypeNode::Member* m = node != nullptr ? &node->members[k] : nullptr;
      const std::string name = m != nullptr ? m->name : positional(static_cast<std::uint32_t>(k));
      obj[name] = value(op, data, m != nullptr ? m->type : nullptr);
      ++k;
    }
  }

  // Mutable struct: the PLM list from `op` up to RTS.
  void mutable_members(const std::uint32_t* op, const char* data, const TypeNode* node, json& obj) {
    for (; DDS_OP(*op) != DDS_OP_RTS; op += 2) {
      if (DDS_OP(*op) != DDS_OP_PLM) unsupported("mutable member that is not a PLM", *op);
      const std::uint32_t* target = op + DDS_OP_ADR_PLM(*op);
      if ((DDS_PLM_FLAGS(*op) & DDS_OP_FLAG_BASE) != 0) {
        if (DDS_OP(*target) == DDS_OP_PLC) ++target;  // the base type's PLM list
        mutable_members(target, data, node != nullptr ? node->base : nullptr, obj);
        continue;
      }
      const std::uint32_t id = op[1];
      const TypeNode::Member* m = nullptr;
      if (node != nullptr) {
        for (const auto& candidate : node->members) {
          if (candidate.id == id) m = &candidate;
        }
      }
      obj[m != nullptr ? m->name : positional(id)] = value(target, data, m != nullptr ? m->type : nullptr);
    }
  }

  static const std::uint32_t* skip_dlc(const std::uint32_t* op) { return DDS_OP(*op) == DDS_OP_DLC ? op + 1 : op; }

  // The number of words of the ADR at `op` (to the next member's op).
  static std::size_t length(const std::uint32_t* op) {
    const std::uint32_t insn = *op;
    const auto sub = DDS_OP_SUBTYPE(insn);
    switch (DDS_OP_TYPE(insn)) {
      case DDS_OP_VAL_1BY: case DDS_OP_VAL_2BY: case DDS_OP_VAL_4BY: case DDS_OP_VAL_8BY:
      case DDS_OP_VAL_BLN: case DDS_OP_VAL_STR:
        return 2;
      case DDS_OP_VAL_ENU: case DDS_OP_VAL_BST:
        return 3;
      case DDS_OP_VAL_BMK:
        return 4;
      case DDS_OP_VAL_SEQ:
      case DDS_OP_VAL_BSQ: {
        const std::size_t bounded = DDS_OP_TYPE(insn) == DDS_OP_VAL_BSQ ? 1 : 0;
        switch (sub) {
          case DDS_OP_VAL_1BY: case DDS_OP_VAL_2BY: case DDS_OP_VAL_4BY: case DDS_OP_VAL_8BY:
          case DDS_OP_VAL_BLN: case DDS_OP_VAL_STR:
            return 2 + bounded;
          case DDS_OP_VAL_ENU: case DDS_OP_VAL_BST:
            return 3 + bounded;
          case DDS_OP_VAL_BMK:
            return 4 + bounded;
          default:
            return DDS_OP_ADR_JMP(op[3 + bounded]);
        }
      }
      case DDS_OP_VAL_ARR:
        switch (sub) {
          case DDS_OP_VAL_1BY: case DDS_OP_VAL_2BY: case DDS_OP_VAL_4BY: case DDS_OP_VAL_8BY:
          case DDS_OP_VAL_BLN: case DDS_OP_VAL_STR:
            return 3;
          case DDS_OP_VAL_ENU:
            return 4;
          case DDS_OP_VAL_BMK: case DDS_OP_VAL_BST:
            return 5;
          default:
            return DDS_OP_ADR_JMP(op[3]);
        }
      case DDS_OP_VAL_UNI:
        return DDS_OP_ADR_JMP(op[3]);
      case DDS_OP_VAL_EXT:
        return DDS_OP_ADR_JMP(op[2]);
      default:
        unsupported("unknown ADR type", insn);
    }
  }

  // The member whose ADR is at `op`, in the object at `data`.
  json value(const std::uint32_t* op, const char* data, const TypeNode* node) {
    const std::uint32_t insn = *op;
    const char* p = data + op[1];
    const auto type = DDS_OP_TYPE(insn);
    if ((insn & DDS_OP_FLAG_EXT) != 0 && type != DDS_OP_VAL_STR) {
      p = load<const char*>(p);  // external / optional: held by pointer
      if (p == nullptr) return nullptr;
    }
    const std::uint32_t flags = DDS_OP_FLAGS(insn);
    switch (type) {
      case DDS_OP_VAL_1BY: case DDS_OP_VAL_2BY: case DDS_OP_VAL_4BY: case DDS_OP_VAL_8BY: case DDS_OP_VAL_BLN:
        return primitive(type, flags, p, node);
      case DDS_OP_VAL_ENU: return enumerated(flags, p, node);
      case DDS_OP_VAL_BMK: return bitmask(flags, p, node);
      case DDS_OP_VAL_STR: {
        const char* s = load<const char*>(p);
        return s != nullptr ? json(std::string(s)) : json(nullptr);
      }
      case DDS_OP_VAL_BST: return text(p, op[2]);
      case DDS_OP_VAL_SEQ:
      case DDS_OP_VAL_BSQ: {
        const auto* seq = reinterpret_cast<const dds_sequence_t*>(p);
        const std::size_t bounded = type == DDS_OP_VAL_BSQ ? 1 : 0;
        const TypeNode* seq_node = expect(node, {Kind::kSequence, Kind::kString});
        const TypeNode* element = seq_node != nullptr ? seq_node->element : nullptr;
        return elements(op, 2 + bounded, DDS_OP_SUBTYPE(insn), flags, reinterpret_cast<const char*>(seq->_buffer),
                        seq->_length, element, /*array=*/false);
      }
      case DDS_OP_VAL_ARR: {
        const TypeNode* arr = expect(node, {Kind::kArray});
        return elements(op, 2, DDS_OP_SUBTYPE(insn), flags, p, op[2], arr != nullptr ? arr->element : nullptr,
                        /*array=*/true);
      }
      case DDS_OP_VAL_EXT: return aggregate(op + DDS_OP_JUMP(op[2]), p, node);
      case DDS_OP_VAL_UNI: return union_at(op, data, node);
      default: unsupported("member type", insn);
    }
  }

  // `count` elements of subtype `sub` at `base`; `args`: index of the
  // op's first word after [offset] (and [sbound]) - for arrays, [alen].
  json elements(const std::uint32_t* op, std::size_t args, dds_stream_typecode sub, std::uint32_t flags,
                const char* base, std::uint32_t count, const TypeNode* element, bool array) {
    if (array) ++args;  // past [alen]
    if (sub == DDS_OP_VAL_1BY && is_char(element)) return text(base, count);
    json list = json::array();
    std::size_t size = 0;
    switch (sub) {
      case DDS_OP_VAL_1BY: case DDS_OP_VAL_BLN: size = 1; break;
      case DDS_OP_VAL_2BY: size = 2; break;
      case DDS_OP_VAL_4BY: size = 4; break;
      case DDS_OP_VAL_8BY: size = 8; break;
      case DDS_OP_VAL_STR: size = sizeof(char*); break;
      case DDS_OP_VAL_ENU: case DDS_OP_VAL_BMK: size = stored_size(flags); break;
      case DDS_OP_VAL_BST: size = array ? op[args + 1] : op[args]; break;
      default: break;
    }
    for (std::uint32_t i = 0; i < count; ++i) {
      switch (sub) {
        case DDS_OP_VAL_1BY: case DDS_OP_VAL_2BY: case DDS_OP_VAL_4BY: case DDS_OP_VAL_8BY: case DDS_OP_VAL_BLN:
          list.push_back(primitive(sub, flags, base + i * size, element));
          break;
        case DDS_OP_VAL_ENU: list.push_back(enumerated(flags, base + i * size, element)); break;
        case DDS_OP_VAL_BMK: list.push_back(bitmask(flags, base + i * size, element)); break;
        case DDS_OP_VAL_STR: {
          const char* s = load<const char*>(base + i * size);
          list.push_back(s != nullptr ? json(std::string(s)) : json(nullptr));
          break;
        }
        case DDS_OP_VAL_BST: list.push_back(text(base + i * size, size)); break;
        case DDS_OP_VAL_STU: case DDS_OP_VAL_UNI: case DDS_OP_VAL_SEQ: case DDS_OP_VAL_BSQ: case DDS_OP_VAL_ARR: {
          // sequences: [elem-size] [next-insn, elem-insn]; arrays: [next-insn, elem-insn] [elem-size]
          const std::uint32_t elem_size = array ? op[args + 1] : op[args];
          const std::uint32_t jumps = array ? op[args] : op[args + 1];
          const std::uint32_t* elem_ops = op + DDS_OP_JUMP(jumps);
          const char* e = base + static_cast<std::size_t>(i) * elem_size;
          if (sub == DDS_OP_VAL_STU || sub == DDS_OP_VAL_UNI) {
            list.push_back(aggregate(elem_ops, e, element));
          } else {
            list.push_back(value(elem_ops, e, element));  // a nested collection: one ADR at offset 0
          }
          break;
        }
        default: unsupported("collection element type", *op);
      }
    }
    return list;
  }

  // [ADR, UNI, d, z] [disc offset] [cases] [next-insn, case-list] ([max]),
  // then the JEQ4 case labels: [JEQ4 | type, case-insn] [label] [offset] [x].
  json union_at(const std::uint32_t* op, const char* data, const TypeNode* node) {
    node = expect(node, {Kind::kUnion});
    const std::uint32_t insn = *op;
    const auto disc_type = DDS_OP_SUBTYPE(insn);
    const char* disc_p = data + op[1];
    std::int64_t disc = 0;
    switch (disc_type) {
      case DDS_OP_VAL_BLN: case DDS_OP_VAL_1BY: disc = (insn & DDS_OP_FLAG_SGN) ? load<std::int8_t>(disc_p) : load<std::uint8_t>(disc_p); break;
      case DDS_OP_VAL_2BY: disc = (insn & DDS_OP_FLAG_SGN) ? load<std::int16_t>(disc_p) : load<std::uint16_t>(disc_p); break;
      case DDS_OP_VAL_4BY: disc = (insn & DDS_OP_FLAG_SGN) ? load<std::int32_t>(disc_p) : load<std::uint32_t>(disc_p); break;
      case DDS_OP_VAL_ENU: disc = static_cast<std::int64_t>(load_unsigned(disc_p, stored_size(insn))); break;
      default: unsupported("union discriminator", insn);
    }
    json obj = json::object();
    obj["discriminator"] = disc_type == DDS_OP_VAL_ENU
                               ? enumerated(insn, disc_p, node != nullptr ? node->discriminator : nullptr)
                               : json(disc);
    const std::uint32_t cases = op[2];
    const std::uint32_t* labels = op + DDS_OP_JUMP(op[3]);
    const std::uint32_t* hit = nullptr;
    for (std::uint32_t c = 0; c < cases; ++c) {
      const std::uint32_t* jeq = labels + 4 * c;
      if (static_cast<std::int32_t>(jeq[1]) == static_cast<std::int32_t>(disc)) hit = jeq;
    }
    if (hit == nullptr && (insn & DDS_OP_FLAG_DEF) != 0 && cases > 0) hit = labels + 4 * (cases - 1);
    if (hit == nullptr) return obj;  // no case selected
    // The case's name: the tree's member with this label (or the default one).
    const TypeNode::Member* m = nullptr;
    if (node != nullptr) {
      for (const auto& candidate : node->members) {
        for (auto label : candidate.labels) {
          if (label == static_cast<std::int32_t>(disc)) m = &candidate;
        }
      }
      if (m == nullptr) {
        for (const auto& candidate : node->members) {
          if (candidate.is_default) m = &candidate;
        }
      }
    }
    const std::string name = m != nullptr ? m->name : "case";
    const TypeNode* case_node = m != nullptr ? m->type : nullptr;
    const std::uint32_t jeq = hit[0];
    const auto case_type = DDS_JEQ_TYPE(jeq);
    const char* p = data + hit[2];
    if ((jeq & DDS_OP_FLAG_EXT) != 0 && case_type != DDS_OP_VAL_STR) p = load<const char*>(p);
    const std::uint32_t* case_ops = hit + DDS_OP_JUMP(jeq);
    switch (case_type) {
      case DDS_OP_VAL_1BY: case DDS_OP_VAL_2BY: case DDS_OP_VAL_4BY: case DDS_OP_VAL_8BY: case DDS_OP_VAL_BLN:
        obj[name] = primitive(case_type, DDS_OP_FLAGS(jeq), p, case_node);
        break;
      case DDS_OP_VAL_ENU: obj[name] = enumerated(DDS_OP_FLAGS(jeq), p, case_node); break;
      case DDS_OP_VAL_STR: {
        const char* s = load<const char*>(p);
        obj[name] = s != nullptr ? json(std::string(s)) : json(nullptr);
        break;
      }
      case DDS_OP_VAL_STU: case DDS_OP_VAL_UNI: obj[name] = aggregate(case_ops, p, case_node); break;
      default: obj[name] = value(case_ops, p, case_node); break;  // inline ADR at offset 0
    }
    return obj;
  }
};

}  // namespace

nlohmann::ordered_json sample_to_json(const std::uint32_t* ops, const void* sample, const TypeNode* type) {
  return Walker().aggregate(ops, static_cast<const char*>(sample), type);
}

}  // namespace mao::spy
