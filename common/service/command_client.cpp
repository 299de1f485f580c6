#include "service/command_client.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstring>
#include <iostream>
#include <map>
#include <stdexcept>
#include <thread>

#include "dds_layer/endpoints.hpp"
#include "dds_layer/status_partition.hpp"
#include "dds_layer/topics.hpp"
#include "service/endpoint_tag.hpp"
#include "service/idl_text.hpp"

namespace mao::service {

namespace {

using std::chrono::milliseconds;
using std::chrono::steady_clock;

}  // namespace

std::uint64_t next_command_id() {
  static std::atomic<std::uint32_t> counter{0};
  const auto pid = static_cast<std::uint64_t>(static_cast<std::uint32_t>(::getpid()));
  return pid << 32 | static_cast<std::uint64_t>(++counter);
}

std::string default_issuer() {
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0) std::strcpy(host, "unknown");
  std::string issuer = std::string("maoctl@") + host;
  if (issuer.size() > 31) issuer.resize(31);  // OperatorCommand.issuer is a string<31>
  return issuer;
}

namespace {

// Whether `qos` carries `telescope`'s endpoint tag for one of `components`;
// the component named, else "".
std::string tagged_component(const dds_qos_t* qos, const std::string& telescope,
                             const std::vector<std::string>& components) {
  void* value = nullptr;
  std::size_t size = 0;
  if (qos == nullptr || !dds_qget_userdata(qos, &value, &size) || value == nullptr) return {};
  const std::string data(static_cast<const char*>(value), size);
  dds_free(value);
  for (const auto& c : components) {
    if (service::is_endpoint_tag(data, telescope, c)) return c;
  }
  return {};
}

// The components among `components` whose tagged endpoint is matched by
// `entity`: its matched readers (a writer) or matched writers (a reader).
std::set<std::string> matched_components(dds_entity_t entity, bool entity_is_writer, const std::string& telescope,
                                         const std::vector<std::string>& components) {
  std::set<std::string> found;
  std::array<dds_instance_handle_t, 256> handles{};
  const dds_return_t n = entity_is_writer ? dds_get_matched_subscriptions(entity, handles.data(), handles.size())
                                          : dds_get_matched_publications(entity, handles.data(), handles.size());
  if (n <= 0) return found;
  for (std::size_t i = 0; i < std::min<std::size_t>(static_cast<std::size_t>(n), handles.size()); ++i) {
    dds_builtintopic_endpoint_t* ep = entity_is_writer ? dds_get_matched_subscription_data(entity, handles[i])
                                                       : dds_get_matched_publication_data(entity, handles[i]);
    if (ep == nullptr) continue;
    const std::string c = tagged_component(ep->qos, telescope, components);
    if (!c.empty()) found.insert(c);
    dds_builtintopic_free_endpoint(ep);
  }
  return found;
}

}  // namespace

CommandResult send_command(const Connection& connection, const CommandRequest& request,
                           const std::function<void(const mao_msg_OperatorAck&)>& on_ack) {
  namespace dl = dds_layer;
  constexpr std::size_t kMaxValues = sizeof(mao_msg_OperatorCommand::values) / sizeof(double);
  if (request.values.size() > kMaxValues) {
    throw std::invalid_argument("at most " + std::to_string(kMaxValues) + " values, got " +
                                std::to_string(request.values.size()));
  }
  mao_msg_OperatorCommand command{};
  copy_name(command.telescope_id, connection.telescope_id, "telescope id");
  copy_name(command.service, request.service, "component");
  copy_name(command.issuer, request.issuer.empty() ? default_issuer() : request.issuer, "issuer");
  command.command_id = request.command_id != 0 ? request.command_id : next_command_id();
  command.kind = request.kind;
  command.value_count = static_cast<std::uint16_t>(request.values.size());
  std::copy(request.values.begin(), request.values.end(), command.values);

  CommandResult result;
  result.command_id = command.command_id;
  const bool everyone = request.service == "*";
  const auto start = steady_clock::now();
  const auto end = start + request.timeout;

  dl::Participant participant(connection.domain_id, connection.telescope_id);
  // The ack reader first: it is announced no later than the command writer,
  // so a service that sees the command already knows where to send the ack.
  dl::Reader<mao_msg_OperatorAck> ack_reader(participant);
  dl::Writer<mao_msg_OperatorCommand> writer(participant);

  // The targets: the one named, or (for "*") every component of the
  // telescope in mao_status, collected for kEveryoneWindow first.
  std::vector<std::string> targets;
  if (everyone) {
    const auto window = std::min<milliseconds>(kEveryoneWindow, request.timeout / 2);
    for (const auto& s : read_status(connection, window, nullptr, request.timeout / 2)) {
      const std::string name = field_string(s.service);
      if (s.state != mao_msg_STATE_SHUTDOWN && std::find(targets.begin(), targets.end(), name) == targets.end()) {
        targets.push_back(name);
      }
    }
  } else {
    targets.push_back(request.service);
  }
  std::set<std::string> finished;       // targets whose COMPLETED / REJECTED arrived
  std::set<std::string> readers_seen;   // targets whose command reader matched
  std::set<std::string> writers_seen;   // targets whose ack writer matched
  auto last_send = steady_clock::time_point{};
  bool done = false;

  auto take_acks = [&] {
    ack_reader.take_each([&](const mao_msg_OperatorAck& ack) {
      if (done || ack.command_id != command.command_id) return;
      const std::string who = field_string(ack.service);
      if (std::find(targets.begin(), targets.end(), who) == targets.end()) return;
      if (finished.count(who) != 0) return;  // answers to a re-sent copy
      const bool final = ack.result != mao_msg_ACK_ACCEPTED;
      const bool repeated_accept =
          !final && std::any_of(result.acks.begin(), result.acks.end(), [&](const mao_msg_OperatorAck& a) {
            return field_string(a.service) == who && a.result == mao_msg_ACK_ACCEPTED;
          });
      if (repeated_accept) return;
      result.acks.push_back(ack);
      if (on_ack) on_ack(ack);
      if (final) finished.insert(who);
    });
    done = !targets.empty() && finished.size() == targets.size();
  };

  while (!done && steady_clock::now() < end) {
    const auto now = steady_clock::now();
    if (!targets.empty()) {
      for (const auto& c : matched_components(writer.get(), true, connection.telescope_id, targets)) {
        readers_seen.insert(c);
      }
      for (const auto& c : matched_components(ack_reader.get(), false, connection.telescope_id, targets)) {
        writers_seen.insert(c);
      }
    }
    const bool ready = !targets.empty() && readers_seen.size() == targets.size() &&
                       writers_seen.size() == targets.size();
    if (ready && (!result.sent || now - last_send >= kResendInterval)) {
      const dds_return_t rc = writer.write(command);
      if (rc != DDS_RETCODE_OK) {
        result.reason = std::string("writing the command failed: ") + dds_strretcode(rc);
        break;
      }
      if (result.sent) ++result.resends;
      result.sent = true;
      last_send = now;
    }
    take_acks();
    if (!done) std::this_thread::sleep_for(kPoll);
  }
  if (!done) take_acks();  // anything that arrived with the timeout

  bool any_rejected = false, any_completed = false;
  for (const auto& ack : result.acks) {
    if (ack.result == mao_msg_ACK_REJECTED && !any_rejected) {
      any_rejected = true;
      result.reason = everyone ? field_string(ack.service) + ": " + field_string(ack.reason)
                               : field_string(ack.reason);
    }
    if (ack.result == mao_msg_ACK_COMPLETED) {
      any_completed = true;
      if (!everyone) result.reason = field_string(ack.reason);
    }
  }
  if (any_rejected) {
    result.outcome = SendOutcome::kRejected;
  } else if (any_completed && (done || everyone)) {
    result.outcome = SendOutcome::kCompleted;
  }
  if (result.outcome == SendOutcome::kTimeout && result.reason.empty()) {
    auto missing = [&](const std::set<std::string>& seen) {
      std::string m;
      for (const auto& t : targets) {
        if (seen.count(t) == 0) m += (m.empty() ? "" : ", ") + t;
      }
      return m;
    };
    if (targets.empty()) {
      result.reason = "no component of " + connection.telescope_id + " in " + std::string(dl::kTopicStatus);
    } else if (!result.sent) {
      const std::string readers = missing(readers_seen);
      result.reason = !readers.empty()
                          ? "no " + std::string(dl::kTopicOperatorCommand) + " reader of " + readers + " matched"
                          : "no " + std::string(dl::kTopicOperatorAck) + " writer of " + missing(writers_seen) +
                                " matched";
    } else if (result.acks.empty()) {
      result.reason = "no acknowledgement from " + request.service;
    } else {
      result.reason = "no COMPLETED from " + (everyone ? missing(finished) : request.service);
    }
  }
  return result;
}

std::vector<mao_msg_ComponentStatus> read_status(const Connection& connection, std::chrono::milliseconds wait,
                                                 std::set<std::string>* not_alive, std::chrono::milliseconds limit) {
  namespace dl = dds_layer;
  // Per (component, incarnation): two live instances of one component are
  // two rows (both writers' latched samples are kept: a deeper history,
  // which does not affect matching).
  std::map<std::pair<std::string, std::uint64_t>, mao_msg_ComponentStatus> latest;
  std::set<std::string> gone;
  std::set<dds_instance_handle_t> delivered;  // status writers a sample came from
  dl::Participant participant(connection.domain_id, connection.telescope_id);
  auto qos = dl::topic_qos<mao_msg_ComponentStatus>();
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 32);
  dl::StatusReader readers(participant, std::move(qos));  // one per service's partition
  constexpr std::size_t kBatch = 16;
  std::array<mao_msg_ComponentStatus, kBatch> buffer{};
  std::array<void*, kBatch> pointers{};
  std::array<dds_sample_info_t, kBatch> infos{};
  for (std::size_t i = 0; i < kBatch; ++i) pointers[i] = &buffer[i];
  // Taken with their sample infos: an instance whose writer is gone (kill -9,
  // liveliness lost) arrives as an invalid sample, NOT_ALIVE.
  auto take_part = [&](const dl::StatusReader::Part& part) {
    const dds_entity_t reader = part.reader->get();
    for (;;) {
      const dds_return_t n = dds_take(reader, pointers.data(), infos.data(), kBatch, kBatch);
      if (n <= 0) return;
      for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i) {
        const auto& info = infos[i];
        delivered.insert(info.publication_handle);
        if (!info.valid_data) {
          // Only the keys are valid: find the component by its instance handle.
          mao_msg_ComponentStatus key{};
          if (dds_instance_get_key(reader, info.instance_handle, &key) == DDS_RETCODE_OK &&
              info.instance_state != DDS_IST_ALIVE) {
            gone.insert(field_string(key.service));
          }
          continue;
        }
        const auto& s = buffer[i];
        if (!dl::StatusReader::names(s, part.service)) {
          readers.refuse(part, s);
          continue;
        }
        const std::string name = field_string(s.service);
        auto [it, inserted] = latest.try_emplace({name, s.writer_incarnation}, s);
        if (!inserted && s.source_time_ns >= it->second.source_time_ns) it->second = s;
        if (info.instance_state == DDS_IST_ALIVE) gone.erase(name);
      }
      if (static_cast<std::size_t>(n) < kBatch) return;
    }
  };
  auto take = [&] {
    for (const auto& part : readers.parts()) take_part(*part);
  };
  // Discovery has settled when every matched status writer has delivered and
  // the matched set has not grown for `wait`.
  std::set<dds_instance_handle_t> matched;
  auto settled = [&] {
    bool all_delivered = true;
    bool grew = false;
    for (const auto& part : readers.parts()) {
      std::array<dds_instance_handle_t, 64> handles{};
      const dds_return_t n = dds_get_matched_publications(part->reader->get(), handles.data(), handles.size());
      for (dds_return_t k = 0; k < std::min<dds_return_t>(n, static_cast<dds_return_t>(handles.size())); ++k) {
        grew = matched.insert(handles[static_cast<std::size_t>(k)]).second || grew;
        all_delivered = all_delivered && delivered.count(handles[static_cast<std::size_t>(k)]) != 0;
      }
    }
    return std::pair{all_delivered, grew};
  };
  const auto start = steady_clock::now();
  const auto hard_end = start + std::max(wait, limit);
  auto last_growth = start;
  for (;;) {
    take();
    const auto now = steady_clock::now();
    const auto [all_delivered, grew] = settled();
    if (grew) last_growth = now;
    if (now >= hard_end) break;
    // Nothing matched yet: discovery may be slow, so wait on to the limit.
    if (now - start >= wait && !matched.empty() && all_delivered && now - last_growth >= wait) break;
    std::this_thread::sleep_for(kPoll);
  }
  take();
  if (readers.refusals() > 0) {
    std::cerr << "maoctl: " << readers.refusals() << " status sample(s) refused; the last: " << readers.last_refusal()
              << std::endl;
  }
  if (not_alive != nullptr) *not_alive = gone;
  std::vector<mao_msg_ComponentStatus> out;
  out.reserve(latest.size());
  for (const auto& [name, status] : latest) out.push_back(status);
  return out;
}

}  // namespace mao::service
