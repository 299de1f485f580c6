#pragma once
// The shape of a discovered type, read from its complete XTypes TypeObject:
// member names, enum literals, bitmask flags, element types. Cyclone 0.10.2's
// public C API hands out TypeObjects (dds_get_typeobj, dds.h "xtypes"), whose
// C layout is the installed dds/ddsi/ddsi_xt_typeinfo.h; 0.10 has no dynamic
// type API (DynamicType / DynamicData came in 0.11), so this walks the
// TypeObject itself. Only the COMPLETE representation carries names; a peer
// that sends only MINIMAL type information (names as 4-byte hashes) leaves
// the tree empty and samples are printed with positional member names.

#include <dds/dds.h>

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

struct DDS_XTypes_TypeIdentifier;

namespace mao::spy {

struct TypeNode {
  enum class Kind { kPrimitive, kString, kEnum, kBitmask, kStruct, kUnion, kSequence, kArray, kUnsupported };
  struct Member {
    std::string name;
    std::uint32_t id = 0;
    const TypeNode* type = nullptr;
    bool is_key = false;
    bool is_optional = false;
    std::vector<std::int32_t> labels;  // union cases
    bool is_default = false;           // union default case
  };
  Kind kind = Kind::kUnsupported;
  std::uint8_t primitive = 0;        // DDS_XTypes_TK_* for kPrimitive
  std::uint32_t bound = 0;           // strings, sequences (0: unbounded)
  std::vector<std::uint32_t> dims;   // arrays
  std::string name;                  // structs, unions, enums, bitmasks
  std::string extensibility;         // structs, unions: "final", "appendable", "mutable"
  std::vector<Member> members;       // structs (own members, base first), unions
  const TypeNode* base = nullptr;    // struct inheritance
  const TypeNode* element = nullptr; // sequences, arrays
  const TypeNode* discriminator = nullptr;
  std::map<std::int64_t, std::string> literals;  // enum value / bitmask position -> name
  std::string why;                   // kUnsupported: what it is
};

// Resolves TypeIdentifiers into TypeNodes, asking Cyclone for TypeObjects of
// hashed identifiers (dds_get_typeobj on `entity`, waiting up to `timeout`).
// Owns the nodes; a type met twice (or recursively) is one node.
class TypeTree {
 public:
  TypeTree(dds_entity_t entity, dds_duration_t timeout) : entity_(entity), timeout_(timeout) {}
  // The complete type of `type_info` (an endpoint's), or nullptr with
  // error() saying why (no complete identifier, lookup failed, ...).
  const TypeNode* resolve_top(const dds_typeinfo_t* type_info);
  const std::string& error() const noexcept { return error_; }

 private:
  const TypeNode* resolve(const DDS_XTypes_TypeIdentifier& id);
  TypeNode* make(TypeNode::Kind kind);
  const TypeNode* string_node(std::uint32_t bound);
  template <class Defn>
  const TypeNode* plain_sequence(const Defn& d);  // DDS_XTypes_PlainSequence{S,L}ElemDefn
  template <class Defn>
  const TypeNode* plain_array(const Defn& d);     // DDS_XTypes_PlainArray{S,L}ElemDefn

  dds_entity_t entity_;
  dds_duration_t timeout_;
  std::vector<std::unique_ptr<TypeNode>> nodes_;
  std::map<std::string, const TypeNode*> by_hash_;
  std::string error_;
};

// The type as JSON: {"kind":"struct","name":..,"members":[{"name":..,"type":{..}},..]}.
nlohmann::ordered_json describe(const TypeNode& node);

}  // namespace mao::spy
