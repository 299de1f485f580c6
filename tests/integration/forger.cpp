// mao-test-forger: a participant that tries to do what it should not, for
// the DDS Security tests (tests/integration/security_test.cpp). It joins
// the domain with whatever configuration CYCLONEDDS_URI names (none, another
// identity, another CA's, an expired one), then
//   --write TOPIC   creates a writer on TOPIC and writes --count forged
//                   samples at 100 Hz, each plausible enough that a service
//                   would act on it (a command of +1 mm, a status claiming to
//                   be the controller - or --status-as S, written in the
//                   status partition of --status-partition P (default S) -,
//                   ENABLE / SET_DRY_RUN 0 to every service, an EPL sample);
//   --read-s S      meanwhile reads mao_status and mao_state for S seconds
//                   and prints how many samples it saw.
// Output lines: "participant: created", "writer on T: created" or the
// refusal, "wrote N", "seen mao_status=N mao_state=M".
// Exit codes: 0 done, 2 bad argument, 4 refused by DDS Security (the
// participant or the writer), 5 another DDS error.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstring>
#include <iostream>
#include <memory>
#include <string>
#include <thread>

#include "dds_layer/clock.hpp"
#include "dds_layer/dds_error.hpp"
#include "dds_layer/domain.hpp"
#include "dds_layer/endpoints.hpp"
#include "dds_layer/status_partition.hpp"
#include "dds_layer/topics.hpp"
#include "mao.h"

namespace {

using namespace mao;

template <std::size_t N>
void put(char (&dst)[N], const char* src) {
  std::strncpy(dst, src, N - 1);
}

struct Forger {
  explicit Forger(dds_domainid_t domain) : participant(domain, "nobeyama45m") {}
  dds_layer::Participant participant;
  std::uint64_t sequence = 0;
  std::string status_as = "controller";  // --status-as
  std::string status_partition;          // --status-partition (default: status_as's)
  const std::uint64_t incarnation = 0xF0F0F0F0ULL;

  // Creates the writer for `topic` and returns a function writing one forged sample.
  std::function<void()> writer_for(const std::string& topic) {
    if (topic == dds_layer::kTopicCommand) {
      return make<mao_msg_SubreflectorCommand>([this](mao_msg_SubreflectorCommand& c) {
        c.epl_sequence = sequence;
        c.axis_count = 2;
        c.u_m[0] = c.u_tilde_m[0] = 1e-3;
        c.u_m[1] = c.u_tilde_m[1] = -1e-3;
      });
    }
    if (topic == dds_layer::kTopicStatus) {
      // A status naming status_as, written in status_partition's partition
      // (status_partition.hpp: a service writes only in its own).
      auto writer = std::make_shared<dds_layer::StatusWriter>(
          participant, status_partition.empty() ? status_as : status_partition);
      return [this, writer] {
        mao_msg_ComponentStatus s{};
        put(s.telescope_id, "nobeyama45m");
        put(s.service, status_as.c_str());
        s.sequence_number = ++sequence;
        s.writer_incarnation = incarnation;
        s.source_time_ns = dds_layer::now_ns();
        s.state = mao_msg_STATE_ENABLED;
        put(s.reason, "forged");
        put(s.host, "forger");
        s.pid = 1;
        writer->write(s);
      };
    }
    if (topic == dds_layer::kTopicOperatorCommand) {
      return make<mao_msg_OperatorCommand>([this](mao_msg_OperatorCommand& c) {
        put(c.service, "*");
        c.command_id = sequence;
        put(c.issuer, "forger");
        c.kind = sequence % 2 ? mao_msg_CMD_DISABLE : mao_msg_CMD_SET_DRY_RUN;
        c.value_count = 1;
        c.values[0] = 0.0;
      });
    }
    if (topic == dds_layer::kTopicEpl) {
      return make<mao_msg_EplMeasurement>([](mao_msg_EplMeasurement& e) {
        e.integration_s = 0.01;
        e.radiator_count = 5;
        for (int i = 0; i < 5; ++i) {
          e.valid[i] = true;
          e.epl_m[i] = 1e-3;
        }
      });
    }
    throw std::invalid_argument("--write " + topic +
                                ": one of mao_command, mao_status, mao_operator_command, mao_epl");
  }

 private:
  template <class T, class Fill>
  std::function<void()> make(Fill fill) {
    // The loop's streams offer a deadline (12 ms: within the 15 and 20 ms
    // the controller and the actuator request at T = 10 ms), as their writers do.
    const auto profile = dds_layer::TopicTraits<T>::kProfile;
    const bool periodic = profile == dds_layer::QosProfile::kCommand || profile == dds_layer::QosProfile::kSensorStream;
    auto writer = std::make_shared<dds_layer::Writer<T>>(
        participant, dds_layer::topic_qos<T>(periodic ? std::chrono::milliseconds(12) : std::chrono::nanoseconds{0}));
    return [this, writer, fill] {
      T sample{};
      put(sample.telescope_id, "nobeyama45m");
      ++sequence;
      if constexpr (requires { sample.sequence_number; }) sample.sequence_number = sequence;
      if constexpr (requires { sample.writer_incarnation; }) sample.writer_incarnation = incarnation;
      if constexpr (requires { sample.source_time_ns; }) sample.source_time_ns = dds_layer::now_ns();
      fill(sample);
      writer->write(sample);
    };
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mao-test-forger: a participant trying what DDS Security should refuse (tests only)"};
  int domain = 0;
  std::string topic;
  int count = 100;
  double read_s = 0.0;
  app.add_option("--domain", domain)->required();
  app.add_option("--write", topic, "topic to forge");
  app.add_option("--count", count)->capture_default_str();
  app.add_option("--read-s", read_s, "read mao_status and mao_state this long, s");
  std::string status_as = "controller", status_partition;
  app.add_option("--status-as", status_as, "the service a forged status names")->capture_default_str();
  app.add_option("--status-partition", status_partition, "whose status partition it is written in (default: --status-as's)");
  CLI11_PARSE(app, argc, argv);
  try {
    std::cout << mao::dds_layer::configure_domain(static_cast<dds_domainid_t>(domain), "") << std::endl;
    std::unique_ptr<Forger> forger;
    try {
      forger = std::make_unique<Forger>(static_cast<dds_domainid_t>(domain));
    } catch (const mao::dds_layer::DdsError& e) {
      std::cout << "participant: " << e.what() << std::endl;
      return 4;
    }
    std::cout << "participant: created" << std::endl;
    forger->status_as = status_as;
    forger->status_partition = status_partition;
    using mao::dds_layer::Reader;
    std::unique_ptr<mao::dds_layer::StatusReader> status;  // every service's partition
    std::unique_ptr<Reader<mao_msg_SubreflectorState>> state;
    if (read_s > 0.0) {
      // What others send: its own forged status is no news.
      auto status_qos = mao::dds_layer::topic_qos<mao_msg_ComponentStatus>();
      dds_qset_ignorelocal(status_qos.get(), DDS_IGNORELOCAL_PARTICIPANT);
      status = std::make_unique<mao::dds_layer::StatusReader>(forger->participant, std::move(status_qos));
      state = std::make_unique<Reader<mao_msg_SubreflectorState>>(forger->participant);
    }
    std::function<void()> write;
    if (!topic.empty()) {
      try {
        write = forger->writer_for(topic);
      } catch (const mao::dds_layer::DdsError& e) {
        std::cout << "writer on " << topic << ": " << e.what() << std::endl;
        return mao::dds_layer::refused_by_security(e) ? 4 : 5;
      }
      std::cout << "writer on " << topic << ": created" << std::endl;
    }
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(read_s);
    int written = 0, seen_status = 0, seen_state = 0;
    while ((write && written < count) || std::chrono::steady_clock::now() < end) {
      if (write && written < count) {
        write();
        ++written;
      }
      if (status) seen_status += status->take_each([](const auto&) {});
      if (state) seen_state += state->take_each([](const auto&) {});
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::cout << "wrote " << written << std::endl;
    std::cout << "seen mao_status=" << seen_status << " mao_state=" << seen_state << std::endl;
    return 0;
  } catch (const mao::dds_layer::DdsError& e) {
    std::cout << "error: " << e.what() << std::endl;
    return mao::dds_layer::refused_by_security(e) ? 4 : 5;
  } catch (const std::exception& e) {
    std::cout << "error: " << e.what() << std::endl;
    return 2;
  }
}
