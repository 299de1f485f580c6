#pragma once
// A sample as JSON, from its in-memory form alone: the topic descriptor's
// serialization ops (dds_opcodes.h: each member's kind, size, signedness and
// offset - what Cyclone's dds_create_topic_descriptor builds from discovered
// type information) say where every value lives and how wide it is; the
// TypeNode tree from the complete TypeObject (type_tree.hpp), when there is
// one, gives the member names, enum literals, bitmask flags and which octet
// arrays are char text. Without a tree (or where it disagrees with the ops)
// members are named by position: "m0", "m1", ... (mutable types: "m<id>").
//
// Values: integers as JSON integers (exact, up to 64 bits), floats in the
// shortest form that reads back to the same double (NaN and infinities,
// which JSON lacks, as null), booleans, strings (bounded and unbounded; a
// char array as a string up to its first NUL), enums as their literal's
// name (or the integer when it has none), bitmasks as the list of set
// flags, sequences and arrays as lists (a multi-dimensional array as one
// flat list), unions as {"discriminator": d, "<case>": value}, an optional
// member that is absent as null.

#include <dds/dds.h>

#include <nlohmann/json.hpp>
#include <stdexcept>

#include "type_tree.hpp"

namespace mao::spy {

// Thrown for ops this decoder does not know (it names the op word).
class UnsupportedOps : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// `ops`: the descriptor's m_ops (the top-level type starts at ops[0]);
// `sample`: a sample in the descriptor's memory layout; `type`: the
// top-level TypeNode or nullptr.
nlohmann::ordered_json sample_to_json(const std::uint32_t* ops, const void* sample, const TypeNode* type);

}  // namespace mao::spy
