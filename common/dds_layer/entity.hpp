#pragma once
// RAII ownership of Cyclone DDS entities (C API). Each type is move-only and
// deletes its entity in the destructor (never throwing). Readers and writers
// are endpoints.hpp's Reader<T> / Writer<T>, which own their topic.

#include <dds/dds.h>

#include <cstdint>
#include <string>
#include <utility>

#include "dds_layer/dds_error.hpp"
#include "dds_layer/qos.hpp"

namespace mao::dds_layer {

class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t handle) : handle_(handle) {}
  ~Entity() { reset(); }
  Entity(Entity&& other) noexcept : handle_(std::exchange(other.handle_, 0)) {}
  Entity& operator=(Entity&& other) noexcept {
    if (this != &other) {
      reset();
      handle_ = std::exchange(other.handle_, 0);
    }
    return *this;
  }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;

  dds_entity_t get() const noexcept { return handle_; }
  explicit operator bool() const noexcept { return handle_ > 0; }
  void reset() noexcept {
    if (handle_ > 0) dds_delete(handle_);
    handle_ = 0;
  }

 private:
  dds_entity_t handle_ = 0;
};

// A domain participant on `domain_id`, configured as domain.hpp describes,
// with no publisher or subscriber of its own (a tool such as mao-spy, whose
// readers choose their partitions). Every participant of this process is one
// of these (Participant below is one too): the last on a domain deletes it,
// so no Cyclone or OpenSSL thread outlives main() into the exit handlers
// (under DDS Security, Cyclone's crypto thread crashed in them: SIGSEGV at
// exit, the buffered output lost); the next participant re-creates it with
// the same configuration (domain.hpp, domain.cpp: never Cyclone's). A
// program makes its participants from this type only, never with
// dds_create_participant, and lets them go before main() returns.
class DomainParticipant : public Entity {
 public:
  explicit DomainParticipant(dds_domainid_t domain_id);
  DomainParticipant(DomainParticipant&&) noexcept = default;
  DomainParticipant& operator=(DomainParticipant&&) = delete;
  ~DomainParticipant();
  dds_domainid_t domain_id() const noexcept { return domain_id_; }

 private:
  dds_domainid_t domain_id_;
};

// A DomainParticipant with one publisher and one subscriber in the partition
// `telescope_id`: every Writer and Reader made from it is in that partition
// only, so telescopes sharing a domain never match each other's endpoints
// (idl/mao.idl, "Telescopes are separated by DDS partitions"). Its publisher
// and subscriber are members, deleted before the participant (the base).
class Participant : public DomainParticipant {
 public:
  Participant(dds_domainid_t domain_id, const std::string& telescope_id);
  Participant(Participant&&) noexcept = default;
  Participant& operator=(Participant&&) = delete;
  const std::string& partition() const noexcept { return partition_; }
  dds_entity_t publisher() const noexcept { return publisher_.get(); }
  dds_entity_t subscriber() const noexcept { return subscriber_.get(); }

 private:
  std::string partition_;
  Entity publisher_;   // children of this participant: members, so deleted before it
  Entity subscriber_;
};

class Topic : public Entity {
 public:
  Topic(const Participant& participant, const dds_topic_descriptor_t& descriptor,
        const std::string& name, const dds_qos_t* qos = nullptr)
      : Entity(check(dds_create_topic(participant.get(), &descriptor, name.c_str(), qos, nullptr),
                     "creating topic " + name)),
        name_(name) {}
  const std::string& name() const noexcept { return name_; }

 private:
  std::string name_;
};

}  // namespace mao::dds_layer
