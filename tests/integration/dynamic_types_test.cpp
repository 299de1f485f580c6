// Every mao type can be rebuilt from the type information it carries on the
// wire, as a generic DDS tool (mao-spy) does it: a writer of each type runs in
// another process; this process, which never registers a mao type, discovers
// each writer from the DCPSPublication builtin topic, asks Cyclone for a
// topic descriptor from the endpoint's type information
// (dds_create_topic_descriptor: Cyclone 0.10.2 refuses a type keyed by a
// bounded string), creates a reader with it and decodes one sample. The
// sample decoded through the rebuilt type must equal, byte for byte, the
// sample the writer wrote through idlc's type (both zero-filled first, so
// padding compares equal). Domain 142.

#include <gtest/gtest.h>

#include <dds/dds.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "dds_layer/entity.hpp"
#include "dds_layer/qos.hpp"
#include "dds_layer/topics.hpp"
#include "mao.h"
#include "service_process.hpp"

namespace mao::testing {
namespace {

namespace dl = dds_layer;
using namespace std::chrono_literals;

constexpr int kDomain = 142;
constexpr const char* kTelescope = "nobeyama45m";

template <std::size_t N>
void set(char (&field)[N], const char* text) {
  std::strncpy(field, text, N - 1);
}

// The fields an OperatorCommand and its OperatorAck share.
template <class T>
void operator_header(T& s, const char* service) {
  set(s.telescope_id, kTelescope);
  set(s.service, service);
  s.command_id = 20;
  set(s.issuer, "maoctl@obs1");
}

// One sample of each type, every field given a distinct value (deterministic:
// the writer process and this one build the same bytes).
struct Case {
  const char* topic;
  const dds_topic_descriptor_t* descriptor;
  std::size_t size;
  std::function<void(void*)> fill;
};

template <class T>
Case make_case(const char* topic, const dds_topic_descriptor_t& d, std::function<void(T&)> fill) {
  return {topic, &d, sizeof(T), [fill](void* p) {
            std::memset(p, 0, sizeof(T));
            fill(*static_cast<T*>(p));
          }};
}

std::vector<Case> cases() {
  std::vector<Case> c;
  c.push_back(make_case<mao_msg_EplMeasurement>(dl::kTopicEpl, mao_msg_EplMeasurement_desc, [](auto& s) {
    set(s.telescope_id, kTelescope);
    s.sequence_number = 11;
    s.writer_incarnation = 0xabcdef;
    s.source_time_ns = 1'700'000'000'123'456'789;
    s.integration_s = 0.5;
    s.radiator_count = 5;
    for (int i = 0; i < 5; ++i) {
      s.epl_m[i] = 1e-4 * (i + 1);
      s.valid[i] = i != 2;
      s.quality[i] = 1e-6 * i;
    }
    set(s.source, "correlator");
  }));
  c.push_back(make_case<mao_msg_Elevation>(dl::kTopicElevation, mao_msg_Elevation_desc, [](auto& s) {
    set(s.telescope_id, kTelescope);
    s.sequence_number = 12;
    s.source_time_ns = 5;
    s.elevation_deg = 45.25;
  }));
  c.push_back(make_case<mao_msg_HomologyCorrection>(dl::kTopicHomology, mao_msg_HomologyCorrection_desc, [](auto& s) {
    set(s.telescope_id, kTelescope);
    s.sequence_number = 13;
    s.elevation_sequence = 12;
    s.elevation_deg = 45.25;
    set(s.model_id, "homology-2024");
    s.radiator_count = 5;
    for (int i = 0; i < 5; ++i) s.g_m[i] = -2e-5 * i;
    s.in_range = true;
  }));
  c.push_back(make_case<mao_msg_Disturbance>(dl::kTopicDisturbance, mao_msg_Disturbance_desc, [](auto& s) {
    set(s.telescope_id, kTelescope);
    s.sequence_number = 14;
    s.scenario_time_s = 12.5;
    s.radiator_count = 5;
    for (int i = 0; i < 5; ++i) s.w_m[i] = 3e-4 * i;
  }));
  c.push_back(make_case<mao_msg_SubreflectorCommand>(dl::kTopicCommand, mao_msg_SubreflectorCommand_desc, [](auto& s) {
    set(s.telescope_id, kTelescope);
    s.sequence_number = 15;
    s.epl_sequence = 11;
    s.axis_count = 2;
    s.u_m[0] = 0.002;
    s.u_m[1] = -0.001;
    s.u_tilde_m[0] = 0.003;
    s.u_tilde_m[1] = -0.001;
    s.saturated[0] = mao_msg_SATURATION_UPPER;
    s.saturated[1] = mao_msg_SATURATION_NONE;
  }));
  c.push_back(make_case<mao_msg_SubreflectorState>(dl::kTopicState, mao_msg_SubreflectorState_desc, [](auto& s) {
    set(s.telescope_id, kTelescope);
    s.sequence_number = 16;
    s.command_sequence = 15;
    s.epl_sequence = 11;
    s.command_applied_time_ns = 77;
    s.axis_count = 2;
    s.p_m[0] = 0.0019;
    s.target_m[0] = 0.002;
    s.holding = true;
  }));
  c.push_back(make_case<mao_msg_Weather>(dl::kTopicWeather, mao_msg_Weather_desc, [](auto& s) {
    set(s.telescope_id, kTelescope);
    s.sequence_number = 17;
    s.wind_m_per_s = 2.5;
    s.temperature_c = -3.25;
    s.elevation_deg = 60.0;
    set(s.source, "cosmos");
  }));
  c.push_back(make_case<mao_msg_ControllerTelemetry>(dl::kTopicTelemetry, mao_msg_ControllerTelemetry_desc, [](auto& s) {
    set(s.telescope_id, kTelescope);
    s.sequence_number = 18;
    s.epl_sequence = 11;
    s.mode = mao_msg_MODE_DRY_RUN;
    s.interval_s = 0.5;
    s.radiator_count = 5;
    s.axis_count = 2;
    for (int i = 0; i < 5; ++i) s.q_hat_m[i] = 1e-5 * i;
    s.v_m_times_s[1] = 4e-4;
    s.u_m[0] = 0.002;
  }));
  c.push_back(make_case<mao_msg_ComponentStatus>(dl::kTopicStatus, mao_msg_ComponentStatus_desc, [](auto& s) {
    set(s.telescope_id, kTelescope);
    set(s.service, "controller");
    s.sequence_number = 19;
    s.state = mao_msg_STATE_ENABLED;
    set(s.reason, "enabled by operator");
    s.input_late = true;
    s.deadline_misses = 3;
    s.samples_in = 1200;
    set(s.detail, "mode=closed_loop period_s=0.5");
    set(s.host, "obs1");
    s.pid = 4321;
  }));
  c.push_back(make_case<mao_msg_OperatorCommand>(dl::kTopicOperatorCommand, mao_msg_OperatorCommand_desc, [](auto& s) {
    operator_header(s, "*");
    s.kind = mao_msg_CMD_SET_GAINS;
    s.value_count = 4;
    for (int i = 0; i < 4; ++i) s.values[i] = 0.25 * (i + 1);
  }));
  c.push_back(make_case<mao_msg_OperatorAck>(dl::kTopicOperatorAck, mao_msg_OperatorAck_desc, [](auto& s) {
    operator_header(s, "controller");
    s.result = mao_msg_ACK_COMPLETED;
    set(s.reason, "done");
    s.kind = mao_msg_CMD_SET_EPL_OFFSET;  // the command answered
    s.value_count = 3;
    for (int i = 0; i < 3; ++i) s.values[i] = -1e-6 * (i + 1);
  }));
  return c;
}

// The writer process: a writer of every type (transient-local, so a late
// reader gets the sample), each written once; then it waits to be killed
// (at most 30 s).
[[noreturn]] void run_writers() {
  alarm(30);
  try {
    dl::Participant participant(kDomain, kTelescope);
    const auto qos = dl::make_qos(dl::QosProfile::kLatchedState);
    std::vector<std::unique_ptr<dl::Topic>> topics;
    std::vector<dl::Entity> writers;
    std::vector<unsigned char> buffer;
    for (const auto& c : cases()) {
      topics.push_back(std::make_unique<dl::Topic>(participant, *c.descriptor, c.topic));
      writers.emplace_back(dl::check(dds_create_writer(participant.publisher(), topics.back()->get(), qos.get(), nullptr),
                                     std::string("writer of ") + c.topic));
      buffer.assign(c.size, 0);
      c.fill(buffer.data());
      if (dds_write(writers.back().get(), buffer.data()) < 0) _exit(3);
    }
    for (;;) pause();
  } catch (...) {
    _exit(2);
  }
}

TEST(DynamicTypes, EveryMaoTypeIsRebuiltFromItsDiscoveredTypeInformationAndDecodesASample) {
  use_loopback_dds();
  const pid_t writer = fork();
  ASSERT_GE(writer, 0);
  if (writer == 0) run_writers();
  struct Reap {
    pid_t pid;
    ~Reap() {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, nullptr, 0);
    }
  } reap{writer};

  dl::Participant participant(kDomain, kTelescope);
  const dds_entity_t publications = dds_create_reader(participant.get(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr);
  ASSERT_GT(publications, 0);
  const auto all = cases();
  std::map<std::string, const Case*> wanted;
  for (const auto& c : all) wanted[c.topic] = &c;

  std::map<std::string, std::string> outcome;  // topic -> "" (decoded equal) or what failed
  const auto end = std::chrono::steady_clock::now() + 20s;
  std::vector<dds_topic_descriptor_t*> descriptors;
  std::vector<dl::Entity> entities;  // topics and readers made from rebuilt types (deleted before descriptors)
  while (outcome.size() < wanted.size() && std::chrono::steady_clock::now() < end) {
    void* samples[8] = {};
    dds_sample_info_t infos[8];
    const dds_return_t n = dds_take(publications, samples, infos, 8, 8);
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      auto* ep = static_cast<dds_builtintopic_endpoint_t*>(samples[i]);
      const auto it = wanted.find(ep->topic_name);
      if (it == wanted.end() || outcome.count(ep->topic_name)) continue;
      const Case& c = *it->second;
      const dds_typeinfo_t* type_info = nullptr;
      if (dds_builtintopic_get_endpoint_type_info(ep, &type_info) != DDS_RETCODE_OK || type_info == nullptr) {
        outcome[c.topic] = "no type information on the wire";
        continue;
      }
      dds_topic_descriptor_t* d = nullptr;
      const dds_return_t rc =
          dds_create_topic_descriptor(DDS_FIND_SCOPE_GLOBAL, participant.get(), type_info, DDS_SECS(5), &d);
      if (rc != DDS_RETCODE_OK) {
        outcome[c.topic] = std::string("dds_create_topic_descriptor: ") + dds_strretcode(rc);
        continue;
      }
      descriptors.push_back(d);
      if (d->m_size != c.size) {
        outcome[c.topic] = "rebuilt size " + std::to_string(d->m_size) + " != idlc's " + std::to_string(c.size);
        continue;
      }
      const dds_entity_t topic = dds_create_topic(participant.get(), d, c.topic, nullptr, nullptr);
      if (topic < 0) {
        outcome[c.topic] = std::string("dds_create_topic: ") + dds_strretcode(topic);
        continue;
      }
      entities.emplace_back(topic);
      const auto qos = dl::make_qos(dl::QosProfile::kLatchedState);
      const dds_entity_t reader = dds_create_reader(participant.subscriber(), topic, qos.get(), nullptr);
      entities.emplace_back(reader);
      std::vector<unsigned char> got(c.size, 0), expected(c.size, 0);
      c.fill(expected.data());
      void* p = got.data();
      dds_sample_info_t info{};
      bool decoded = false;
      for (int k = 0; k < 400 && !decoded; ++k) {
        decoded = dds_take(reader, &p, &info, 1, 1) == 1 && info.valid_data;
        if (!decoded) std::this_thread::sleep_for(10ms);
      }
      outcome[c.topic] = !decoded                 ? "no sample decoded through the rebuilt type"
                         : got == expected        ? ""
                                                  : "the decoded sample differs from the one written";
    }
    if (n > 0) dds_return_loan(publications, samples, n);
    std::this_thread::sleep_for(20ms);
  }
  entities.clear();
  for (auto* d : descriptors) dds_delete_topic_descriptor(d);
  for (const auto& c : all) {
    const auto it = outcome.find(c.topic);
    ASSERT_NE(it, outcome.end()) << c.topic << ": its writer was not discovered";
    EXPECT_EQ(it->second, "") << c.topic;
  }
}

}  // namespace
}  // namespace mao::testing
