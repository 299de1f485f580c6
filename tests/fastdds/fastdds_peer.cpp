// A Fast DDS 2.9 participant for the interoperability tests: a second DDS
// vendor reading and writing mao's topics with types fastddsgen generated
// from idl/mao.idl (nothing of mao's Cyclone code is linked). Its
// participant comes from deploy/fastdds-loopback.xml (loopback only, no
// multicast; --participant-id overrides its participantID 58, so that two
// peers can run at once).
//
// Both modes take [--keystore DIR --identity NAME]: the participant then runs
// DDS Security (Fast DDS's builtin PKI-DH, Access-Permissions, AES-GCM-GMAC)
// under identity NAME of a deploy/mao-keystore keystore, with the keystore's
// CA, governance and the identity's signed permissions. The participant's
// GUID prefix (under security the one derived from the certificate's
// subject name) is printed to stderr as `guid <hex>` once it exists.
//
//   fastdds_peer read    --domain D --telescope T --seconds S [--participant-id N]
//                        [--keystore DIR --identity NAME]
//     subscribes to every mao topic (best effort, so it matches every
//     writer) and prints each sample as one line:
//       <topic>\t<field>=<value>\t...
//     with the field names of mao-record's CSV columns (arrays as name1..nameN
//     up to their count; enums as their number; doubles in shortest
//     round-trip form).
//   fastdds_peer command --domain D --telescope T --service S --kind K
//                        --id N [--value X ...] --seconds S [--participant-id N]
//                        [--min-readers R]
//     writes one OperatorCommand (issuer "fastdds-peer") once R readers
//     (default 1) have matched, re-sends it each second until S's ack COMPLETED or REJECTED
//     arrives, prints every ack as a line as above; exit 0 on COMPLETED,
//     3 on REJECTED, 4 on no answer in time, 2 on a bad argument.
//
// Threading: Fast DDS calls the listeners on its own threads; every line is
// printed under one mutex, and the command mode's state is behind another.

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include <array>
#include <atomic>
#include <charconv>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstring>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "mao.h"  // fastddsgen's, from idl/mao.idl
#include "maoPubSubTypes.h"

namespace fdds = eprosima::fastdds::dds;
namespace m = mao::msg;

namespace {

std::mutex g_print;

// One output line: <topic>\t<field>=<value>...
class Line {
 public:
  explicit Line(const char* topic) : text_(topic) {}
  template <std::size_t N>
  void text(const char* f, const eprosima::fastrtps::fixed_string<N>& v) {
    put(f, v.to_string());
  }
  template <std::size_t N>
  void text(const char* f, const std::array<char, N>& v) {
    put(f, std::string(v.data(), strnlen(v.data(), N)));
  }
  void scalar(const char* f, double v) {
    char b[32];
    put(f, std::string(b, std::to_chars(b, b + sizeof b, v).ptr));
  }
  template <class I, std::enable_if_t<std::is_integral_v<I> || std::is_enum_v<I>, int> = 0>
  void scalar(const char* f, I v) {
    if constexpr (std::is_enum_v<I>) {
      put(f, std::to_string(static_cast<long long>(v)));
    } else if constexpr (std::is_same_v<I, bool>) {
      put(f, v ? "1" : "0");
    } else {
      put(f, std::to_string(v));
    }
  }
  template <class E, std::size_t N>
  void array(const char* f, const std::array<E, N>& a, std::size_t count) {
    for (std::size_t i = 0; i < std::min(count, N); ++i) scalar((std::string(f) + std::to_string(i + 1)).c_str(), a[i]);
  }
  void print() {
    std::lock_guard<std::mutex> lock(g_print);
    std::cout << text_ << '\n' << std::flush;
  }

 private:
  void put(const char* f, std::string v) {
    for (char& c : v) {
      if (c == '\t' || c == '\n') c = ' ';
    }
    text_.append("\t").append(f).append("=").append(v);
  }
  std::string text_;
};

// The fields as mao-record names its CSV columns (tools/mao_record/record_core.cpp).
void fields(Line& l, const m::EplMeasurement& s) {
  l.text("telescope_id", s.telescope_id());
  l.scalar("sequence_number", s.sequence_number());
  l.scalar("source_time_ns", s.source_time_ns());
  l.scalar("integration_s", s.integration_s());
  l.scalar("radiator_count", s.radiator_count());
  l.array("epl_m", s.epl_m(), s.radiator_count());
  l.array("valid", s.valid(), s.radiator_count());
  l.array("quality", s.quality(), s.radiator_count());
  l.text("source", s.source());
}
void fields(Line& l, const m::Elevation& s) {
  l.text("telescope_id", s.telescope_id());
  l.scalar("sequence_number", s.sequence_number());
  l.scalar("source_time_ns", s.source_time_ns());
  l.scalar("elevation_deg", s.elevation_deg());
}
void fields(Line& l, const m::Weather& s) {
  l.text("telescope_id", s.telescope_id());
  l.scalar("sequence_number", s.sequence_number());
  l.scalar("source_time_ns", s.source_time_ns());
  l.scalar("wind_m_per_s", s.wind_m_per_s());
  l.scalar("temperature_c", s.temperature_c());
  l.scalar("elevation_deg", s.elevation_deg());
  l.text("source", s.source());
}
void fields(Line& l, const m::HomologyCorrection& s) {
  l.text("telescope_id", s.telescope_id());
  l.scalar("sequence_number", s.sequence_number());
  l.scalar("source_time_ns", s.source_time_ns());
  l.scalar("elevation_sequence", s.elevation_sequence());
  l.scalar("elevation_deg", s.elevation_deg());
  l.text("model_id", s.model_id());
  l.scalar("radiator_count", s.radiator_count());
  l.array("g_m", s.g_m(), s.radiator_count());
  l.scalar("in_range", s.in_range());
}
void fields(Line& l, const m::Disturbance& s) {
  l.text("telescope_id", s.telescope_id());
  l.scalar("sequence_number", s.sequence_number());
  l.scalar("source_time_ns", s.source_time_ns());
  l.scalar("scenario_time_s", s.scenario_time_s());
  l.scalar("radiator_count", s.radiator_count());
  l.array("w_m", s.w_m(), s.radiator_count());
}
void fields(Line& l, const m::SubreflectorCommand& s) {
  l.text("telescope_id", s.telescope_id());
  l.scalar("sequence_number", s.sequence_number());
  l.scalar("source_time_ns", s.source_time_ns());
  l.scalar("epl_sequence", s.epl_sequence());
  l.scalar("axis_count", s.axis_count());
  l.array("u_m", s.u_m(), s.axis_count());
  l.array("u_tilde_m", s.u_tilde_m(), s.axis_count());
  l.array("saturated", s.saturated(), s.axis_count());
}
void fields(Line& l, const m::SubreflectorState& s) {
  l.text("telescope_id", s.telescope_id());
  l.scalar("sequence_number", s.sequence_number());
  l.scalar("source_time_ns", s.source_time_ns());
  l.scalar("command_sequence", s.command_sequence());
  l.scalar("epl_sequence", s.epl_sequence());
  l.scalar("command_applied_time_ns", s.command_applied_time_ns());
  l.scalar("axis_count", s.axis_count());
  l.array("p_m", s.p_m(), s.axis_count());
  l.array("target_m", s.target_m(), s.axis_count());
  l.scalar("holding", s.holding());
}
void fields(Line& l, const m::ControllerTelemetry& s) {
  l.text("telescope_id", s.telescope_id());
  l.scalar("sequence_number", s.sequence_number());
  l.scalar("source_time_ns", s.source_time_ns());
  l.scalar("epl_sequence", s.epl_sequence());
  l.scalar("mode", s.mode());
  l.scalar("interval_s", s.interval_s());
  l.scalar("radiator_count", s.radiator_count());
  l.scalar("axis_count", s.axis_count());
  l.array("q_hat_m", s.q_hat_m(), s.radiator_count());
  l.array("g_m", s.g_m(), s.radiator_count());
  l.array("epl_offset_m", s.epl_offset_m(), s.radiator_count());
  l.array("xi_hat_m", s.xi_hat_m(), s.axis_count());
  l.array("v_m_times_s", s.v_m_times_s(), s.axis_count());
  l.array("u_tilde_m", s.u_tilde_m(), s.axis_count());
  l.array("u_m", s.u_m(), s.axis_count());
}
void fields(Line& l, const m::ComponentStatus& s) {
  l.text("telescope_id", s.telescope_id());
  l.text("service", s.service());
  l.scalar("sequence_number", s.sequence_number());
  l.scalar("source_time_ns", s.source_time_ns());
  l.scalar("state", s.state());
  l.text("reason", s.reason());
  l.scalar("input_late", s.input_late());
  l.scalar("deadline_misses", s.deadline_misses());
  l.scalar("samples_in", s.samples_in());
  l.scalar("samples_out", s.samples_out());
  l.scalar("rejected", s.rejected());
  l.text("detail", s.detail());
}
void fields(Line& l, const m::OperatorCommand& s) {
  l.text("telescope_id", s.telescope_id());
  l.text("service", s.service());
  l.scalar("command_id", s.command_id());
  l.text("issuer", s.issuer());
  l.scalar("kind", s.kind());
  l.scalar("value_count", s.value_count());
  l.array("value", s.values(), s.values().size());
}
void fields(Line& l, const m::OperatorAck& s) {
  l.text("telescope_id", s.telescope_id());
  l.text("service", s.service());
  l.scalar("command_id", s.command_id());
  l.text("issuer", s.issuer());
  l.scalar("result", s.result());
  l.text("reason", s.reason());
  l.scalar("kind", s.kind());
  l.scalar("value_count", s.value_count());
  l.array("value", s.values(), s.values().size());
}

// A reader of one topic that prints every valid sample and hands it to `on_sample`.
template <class T>
class Printer : public fdds::DataReaderListener {
 public:
  Printer(const char* topic, std::function<void(const T&)> on_sample = {})
      : topic_(topic), on_sample_(std::move(on_sample)) {}
  void on_data_available(fdds::DataReader* reader) override {
    T sample;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      Line line(topic_);
      fields(line, sample);
      line.print();
      if (on_sample_) on_sample_(sample);
    }
  }
  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& s) override {
    matched = s.current_count;
  }
  std::atomic<int> matched{0};

 private:
  const char* topic_;
  std::function<void(const T&)> on_sample_;
};

struct WriterMatch : public fdds::DataWriterListener {
  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& s) override {
    matched = s.current_count;
  }
  std::atomic<int> matched{0};
};

// The participant with the loopback profile, its publisher and subscriber in
// the telescope's partition, and every topic/reader/writer made through it.
class Peer {
 public:
  // participant_id < 0: the profile's. keystore empty: no DDS Security.
  Peer(int domain, const std::string& telescope, int participant_id, const std::string& keystore,
       const std::string& identity) {
    const std::string profile = std::string(MAO_SOURCE_DIR) + "/deploy/fastdds-loopback.xml";
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    if (factory->load_XML_profiles_file(profile) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("cannot load " + profile);
    }
    fdds::DomainParticipantQos qos;
    if (factory->get_participant_qos_from_profile("mao_loopback", qos) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("no profile mao_loopback in " + profile);
    }
    if (participant_id >= 0) qos.wire_protocol().participant_id = participant_id;
    if (!keystore.empty()) secure(qos, keystore, identity);
    participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(domain), qos);
    if (participant_ == nullptr) throw std::runtime_error("cannot create the Fast DDS participant");
    {
      std::ostringstream guid;
      guid << participant_->guid().guidPrefix;
      std::lock_guard<std::mutex> lock(g_print);
      std::cerr << "guid " << guid.str() << "\n" << std::flush;
    }
    fdds::PublisherQos pq;
    pq.partition().push_back(telescope.c_str());
    publisher_ = participant_->create_publisher(pq);
    fdds::SubscriberQos sq;
    sq.partition().push_back(telescope.c_str());
    // Each service's status is in a partition of its own (common/dds_layer/status_partition.hpp).
    for (const char* service : {"controller", "actuator", "sensor-bridge", "homology", "scenario-player"}) {
      sq.partition().push_back((telescope + ".status." + service).c_str());
    }
    subscriber_ = participant_->create_subscriber(sq);
    if (publisher_ == nullptr || subscriber_ == nullptr) throw std::runtime_error("cannot create publisher/subscriber");
  }
  ~Peer() {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  Peer(const Peer&) = delete;
  Peer& operator=(const Peer&) = delete;

  // The DDS Security properties of identity `name` in `keystore` (the files
  // deploy/mao-keystore writes for the Cyclone fragment KEYSTORE/<name>.xml).
  static void secure(fdds::DomainParticipantQos& qos, const std::string& keystore, const std::string& name) {
    const std::string ks = keystore + "/";
    const std::string id = ks + "identities/" + name + "/";
    for (const std::string& f : {ks + "ca/ca.cert.pem", id + "cert.pem", id + "key.pem", ks + "governance.p7s",
                                 id + "permissions.p7s"}) {
      if (!std::ifstream(f)) throw std::runtime_error("identity " + name + ": cannot read " + f);
    }
    auto& p = qos.properties().properties();
    const std::string auth = "dds.sec.auth.builtin.PKI-DH.", access = "dds.sec.access.builtin.Access-Permissions.";
    p.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
    p.emplace_back(auth + "identity_ca", "file://" + ks + "ca/ca.cert.pem");
    p.emplace_back(auth + "identity_certificate", "file://" + id + "cert.pem");
    p.emplace_back(auth + "private_key", "file://" + id + "key.pem");
    p.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
    p.emplace_back(access + "permissions_ca", "file://" + ks + "ca/ca.cert.pem");
    p.emplace_back(access + "governance", "file://" + ks + "governance.p7s");
    p.emplace_back(access + "permissions", "file://" + id + "permissions.p7s");
    p.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  }

  template <class PubSub>
  fdds::Topic* topic(const char* name) {
    fdds::TypeSupport type(new PubSub());
    type.register_type(participant_);
    fdds::Topic* t = participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (t == nullptr) throw std::runtime_error(std::string("cannot create topic ") + name);
    return t;
  }
  template <class T, class PubSub>
  Printer<T>* read(const char* name, bool reliable, std::function<void(const T&)> on_sample = {}) {
    auto printer = std::make_unique<Printer<T>>(name, std::move(on_sample));
    fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
    q.reliability().kind = reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
    q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = 64;
    if (subscriber_->create_datareader(topic<PubSub>(name), q, printer.get()) == nullptr) {
      throw std::runtime_error(std::string("cannot create a reader of ") + name);
    }
    Printer<T>* raw = printer.get();
    listeners_.push_back(std::move(printer));
    return raw;
  }
  fdds::DataWriter* write(fdds::Topic* t, WriterMatch* listener) {
    fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
    q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = 32;
    fdds::DataWriter* w = publisher_->create_datawriter(t, q, listener);
    if (w == nullptr) throw std::runtime_error("cannot create a writer");
    return w;
  }

 private:
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::vector<std::unique_ptr<fdds::DataReaderListener>> listeners_;  // outlive the readers (deleted first)
};

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_signal(int) { g_stop = 1; }

void sleep_until(std::chrono::steady_clock::time_point end, const std::function<bool()>& done) {
  while (!g_stop && std::chrono::steady_clock::now() < end && !done()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

int run_read(Peer& peer, double seconds) {
  peer.read<m::EplMeasurement, m::EplMeasurementPubSubType>("mao_epl", false);
  peer.read<m::Elevation, m::ElevationPubSubType>("mao_elevation", false);
  peer.read<m::HomologyCorrection, m::HomologyCorrectionPubSubType>("mao_homology", false);
  peer.read<m::Disturbance, m::DisturbancePubSubType>("mao_disturbance", false);
  peer.read<m::SubreflectorCommand, m::SubreflectorCommandPubSubType>("mao_command", false);
  peer.read<m::SubreflectorState, m::SubreflectorStatePubSubType>("mao_state", false);
  peer.read<m::ControllerTelemetry, m::ControllerTelemetryPubSubType>("mao_telemetry", false);
  peer.read<m::Weather, m::WeatherPubSubType>("mao_weather", false);
  peer.read<m::ComponentStatus, m::ComponentStatusPubSubType>("mao_status", false);
  peer.read<m::OperatorCommand, m::OperatorCommandPubSubType>("mao_operator_command", false);
  peer.read<m::OperatorAck, m::OperatorAckPubSubType>("mao_operator_ack", false);
  {
    std::lock_guard<std::mutex> lock(g_print);
    std::cout << "ready\n" << std::flush;
  }
  sleep_until(std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                       std::chrono::duration<double>(seconds)),
              [] { return false; });
  return 0;
}

int run_command(Peer& peer, const std::string& telescope, const std::string& service, int kind, unsigned long long id,
                const std::vector<double>& values, double seconds, int min_readers) {
  std::mutex mutex;
  int result = -1;  // AckResult of the final ack, -1 none yet
  peer.read<m::OperatorAck, m::OperatorAckPubSubType>("mao_operator_ack", true, [&](const m::OperatorAck& a) {
    if (a.command_id() != id || std::string(a.service().data(), strnlen(a.service().data(), a.service().size())) != service) {
      return;
    }
    if (a.result() == m::ACK_COMPLETED || a.result() == m::ACK_REJECTED) {
      std::lock_guard<std::mutex> lock(mutex);
      result = static_cast<int>(a.result());
    }
  });
  WriterMatch match;
  fdds::DataWriter* writer = peer.write(peer.topic<m::OperatorCommandPubSubType>("mao_operator_command"), &match);
  m::OperatorCommand c;
  c.telescope_id(telescope);
  std::array<char, m::kNameLength + 1> target{};
  std::strncpy(target.data(), service.c_str(), m::kNameLength);
  c.service(target);
  c.command_id(id);
  c.issuer("fastdds-peer");
  c.kind(static_cast<m::OperatorCommandKind>(kind));
  c.value_count(static_cast<uint16_t>(values.size()));
  for (std::size_t i = 0; i < values.size() && i < c.values().size(); ++i) c.values()[i] = values[i];
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                           std::chrono::duration<double>(seconds));
  const auto answered = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    return result >= 0;
  };
  while (!g_stop && std::chrono::steady_clock::now() < end && !answered()) {
    if (match.matched >= min_readers) writer->write(&c);  // re-sent with the same id: done once
    sleep_until(std::min(end, std::chrono::steady_clock::now() + std::chrono::seconds(1)), answered);
  }
  std::lock_guard<std::mutex> lock(mutex);
  if (result == m::ACK_COMPLETED) return 0;
  if (result == m::ACK_REJECTED) return 3;
  std::cerr << "fastdds_peer: no answer from " << service << " within " << seconds << " s (writer matched "
            << match.matched << ")\n";
  return 4;
}

}  // namespace

int main(int argc, char** argv) {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  if (argc < 2) {
    std::cerr << "usage: fastdds_peer read|command [options]\n";
    return 2;
  }
  const std::string mode = argv[1];
  int domain = 0, kind = -1, participant_id = -1, min_readers = 1;
  unsigned long long id = 1;
  double seconds = 10.0;
  std::string telescope = "nobeyama45m", service, keystore, identity;
  std::vector<double> values;
  try {
    for (int i = 2; i < argc; ++i) {
      const std::string a = argv[i];
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      const std::string v = argv[++i];
      if (a == "--domain") domain = std::stoi(v);
      else if (a == "--telescope") telescope = v;
      else if (a == "--seconds") seconds = std::stod(v);
      else if (a == "--service") service = v;
      else if (a == "--kind") kind = std::stoi(v);
      else if (a == "--participant-id") participant_id = std::stoi(v);
      else if (a == "--min-readers") min_readers = std::stoi(v);
      else if (a == "--id") id = std::stoull(v);
      else if (a == "--keystore") keystore = v;
      else if (a == "--identity") identity = v;
      else if (a == "--value") values.push_back(std::stod(v));
      else throw std::invalid_argument("unknown option " + a);
    }
    if (mode != "read" && mode != "command") throw std::invalid_argument("unknown mode " + mode);
    if (mode == "command" && (service.empty() || kind < 0)) throw std::invalid_argument("command needs --service and --kind");
    if (keystore.empty() != identity.empty()) throw std::invalid_argument("--keystore and --identity go together");
  } catch (const std::exception& e) {
    std::cerr << "fastdds_peer: " << e.what() << "\n";
    return 2;
  }
  try {
    Peer peer(domain, telescope, participant_id, keystore, identity);
    return mode == "read" ? run_read(peer, seconds) : run_command(peer, telescope, service, kind, id, values, seconds, min_readers);
  } catch (const std::exception& e) {
    std::cerr << "fastdds_peer: " << e.what() << "\n";
    return 5;
  }
}
