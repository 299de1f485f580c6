#include "maoctl.hpp"

#include "cli/parse.hpp"
#include "dds_layer/names.hpp"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iomanip>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "cli/number_check.hpp"
#include "cli/parse.hpp"
#include "dds_layer/clock.hpp"
#include "dds_layer/domain.hpp"
#include "dds_layer/endpoints.hpp"
#include "dds_layer/topics.hpp"
#include "service/endpoint_tag.hpp"
#include "service/roster.hpp"

namespace mao::maoctl {

namespace {

using cli::number_above;
using dds_layer::now_ns;

using std::chrono::milliseconds;
using std::chrono::steady_clock;

template <std::size_t N>
void copy_name(char (&field)[N], const std::string& value, const char* what) {
  if (value.size() >= N) {
    throw std::invalid_argument(std::string(what) + " '" + value + "' is longer than " +
                                std::to_string(N - 1) + " characters");
  }
  std::memset(field, 0, N);
  std::memcpy(field, value.data(), value.size());
}

template <std::size_t N>
std::string field_string(const char (&field)[N]) {
  return std::string(field, strnlen(field, N));
}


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

const char* to_string(mao_msg_LifecycleState state) noexcept { return dds_layer::name(state); }

const char* to_string(mao_msg_OperatorCommandKind kind) noexcept {
  switch (kind) {
    case mao_msg_CMD_ENABLE: return "enable";
    case mao_msg_CMD_DISABLE: return "disable";
    case mao_msg_CMD_RECOVER: return "recover";
    case mao_msg_CMD_RESET: return "reset";
    case mao_msg_CMD_SET_GAINS: return "gains";
    case mao_msg_CMD_SET_EPL_OFFSET: return "epl-offset";
    case mao_msg_CMD_SET_DRY_RUN: return "dry-run";
    case mao_msg_CMD_STATUS: return "status";
    case mao_msg_CMD_CONFIRM_OFFSETS: return "confirm-offsets";
  }
  return "?";
}

const char* to_string(mao_msg_AckResult result) noexcept { return dds_layer::name(result); }

int exit_code(CommandOutcome outcome) noexcept {
  switch (outcome) {
    case CommandOutcome::kCompleted: return 0;
    case CommandOutcome::kRejected: return 3;
    case CommandOutcome::kTimeout: return 4;
  }
  return 4;
}

std::string format_ack(const mao_msg_OperatorAck& ack) {
  std::string line = field_string(ack.service) + ": " + to_string(ack.result);
  const std::string reason = field_string(ack.reason);
  if (!reason.empty()) line += ": " + reason;
  return line;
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
    for (const auto& s : read_status(connection, window)) {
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
    result.outcome = CommandOutcome::kRejected;
  } else if (any_completed && (done || everyone)) {
    result.outcome = CommandOutcome::kCompleted;
  }
  if (result.outcome == CommandOutcome::kTimeout && result.reason.empty()) {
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
                                                 std::set<std::string>* not_alive) {
  namespace dl = dds_layer;
  // Per (component, incarnation): two live instances of one component are
  // two rows (both writers' latched samples are kept: a deeper history,
  // which does not affect matching).
  std::map<std::pair<std::string, std::uint64_t>, mao_msg_ComponentStatus> latest;
  std::set<std::string> gone;
  dl::Participant participant(connection.domain_id, connection.telescope_id);
  auto qos = dl::topic_qos<mao_msg_ComponentStatus>();
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 32);
  dl::Reader<mao_msg_ComponentStatus> reader(participant, std::move(qos));
  constexpr std::size_t kBatch = 16;
  std::array<mao_msg_ComponentStatus, kBatch> buffer{};
  std::array<void*, kBatch> pointers{};
  std::array<dds_sample_info_t, kBatch> infos{};
  for (std::size_t i = 0; i < kBatch; ++i) pointers[i] = &buffer[i];
  // Taken with their sample infos: an instance whose writer is gone (kill -9,
  // liveliness lost) arrives as an invalid sample, NOT_ALIVE.
  auto take = [&] {
    for (;;) {
      const dds_return_t n = dds_take(reader.get(), pointers.data(), infos.data(), kBatch, kBatch);
      if (n <= 0) return;
      for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i) {
        const auto& info = infos[i];
        if (!info.valid_data) {
          // Only the keys are valid: find the component by its instance handle.
          mao_msg_ComponentStatus key{};
          if (dds_instance_get_key(reader.get(), info.instance_handle, &key) == DDS_RETCODE_OK &&
              info.instance_state != DDS_IST_ALIVE) {
            gone.insert(field_string(key.service));
          }
          continue;
        }
        const auto& s = buffer[i];
        const std::string name = field_string(s.service);
        auto [it, inserted] = latest.try_emplace({name, s.writer_incarnation}, s);
        if (!inserted && s.source_time_ns >= it->second.source_time_ns) it->second = s;
        if (info.instance_state == DDS_IST_ALIVE) gone.erase(name);
      }
      if (static_cast<std::size_t>(n) < kBatch) return;
    }
  };
  const auto end = steady_clock::now() + wait;
  while (steady_clock::now() < end) {
    take();
    std::this_thread::sleep_for(kPoll);
  }
  take();
  if (not_alive != nullptr) *not_alive = gone;
  std::vector<mao_msg_ComponentStatus> out;
  out.reserve(latest.size());
  for (const auto& [name, status] : latest) out.push_back(status);
  return out;
}

std::vector<StatusRow> status_rows(const std::vector<mao_msg_ComponentStatus>& statuses,
                                   const std::set<std::string>& not_alive, std::int64_t now) {
  std::vector<StatusRow> rows;
  for (const auto& s : statuses) {
    StatusRow row;
    row.status = s;
    const auto keys = service::parse_shell_keys(field_string(s.detail));
    const double age_s = static_cast<double>(now - s.source_time_ns) * 1e-9;
    const std::string name = field_string(s.service);
    std::ostringstream why;
    if (s.state == mao_msg_STATE_SHUTDOWN) {
      // stopped cleanly: its writer goes with it, and that is no loss
    } else if (not_alive.count(name) != 0) {
      why << "its writer is gone (liveliness lost)";
    } else if (age_s > service::kLostAfterHeartbeats * keys.heartbeat_s) {
      why << std::fixed << std::setprecision(1) << "no status for " << age_s << " s (heartbeat "
          << keys.heartbeat_s << " s)";
    }
    row.lost_why = why.str();
    row.lost = !row.lost_why.empty();
    rows.push_back(row);
  }
  // Components a live peer names lost= and that are not here live.
  std::vector<StatusRow> extra;
  for (const auto& r : rows) {
    if (r.lost) continue;
    const std::string peer = field_string(r.status.service);
    const auto lost = service::parse_shell_keys(field_string(r.status.detail)).lost;
    std::stringstream list(lost);
    for (std::string entry; std::getline(list, entry, ',');) {
      const std::size_t at = entry.find('@');
      const std::string name = entry.substr(0, at);
      if (name.empty() || name.size() >= sizeof(mao_msg_ComponentStatus::service)) continue;
      const auto present = [&](const StatusRow& x) { return field_string(x.status.service) == name; };
      if (std::any_of(rows.begin(), rows.end(), present) || std::any_of(extra.begin(), extra.end(), present)) {
        continue;  // shown from its own status (live or lost)
      }
      StatusRow row;
      copy_name(row.status.telescope_id, field_string(r.status.telescope_id), "telescope id");
      copy_name(row.status.service, name, "component");
      const std::string where = at == std::string::npos ? std::string() : entry.substr(at + 1);
      const std::size_t colon = where.rfind(':');
      std::string host = where.substr(0, colon);
      if (host.size() >= sizeof row.status.host) host.resize(sizeof row.status.host - 1);
      copy_name(row.status.host, host, "host");
      if (colon != std::string::npos) row.status.pid = std::atoll(where.c_str() + colon + 1);
      row.status.state = mao_msg_STATE_FAULT;
      row.lost = true;
      row.from_peer = true;
      row.lost_why = "reported lost by " + peer + " (" + where + ")";
      extra.push_back(row);
    }
  }
  rows.insert(rows.end(), extra.begin(), extra.end());
  std::stable_sort(rows.begin(), rows.end(), [](const StatusRow& a, const StatusRow& b) {
    return field_string(a.status.service) < field_string(b.status.service);
  });
  return rows;
}

void print_status_table(std::ostream& out, const std::vector<mao_msg_ComponentStatus>& statuses,
                        std::int64_t now) {
  print_status_table(out, status_rows(statuses, {}, now), now);
}

void print_status_table(std::ostream& out, const std::vector<StatusRow>& status_rows, std::int64_t now) {
  struct Row {
    std::vector<std::string> cells;
  };
  const std::vector<std::string> header = {"component", "state",    "reason",   "input_late",
                                           "deadline_misses", "samples_in", "samples_out",
                                           "rejected",  "detail",   "age_s"};
  std::vector<Row> rows;
  for (const auto& r : status_rows) {
    const auto& s = r.status;
    std::ostringstream age;
    if (r.from_peer) {
      age << "-";
    } else {
      age << std::fixed << std::setprecision(1) << static_cast<double>(now - s.source_time_ns) * 1e-9;
    }
    std::string state = to_string(s.state);
    std::string reason = field_string(s.reason);
    if (r.lost) {
      state = "LOST";
      reason = r.lost_why + (r.from_peer ? std::string() : "; was " + std::string(to_string(s.state)) + ": " + reason);
    }
    std::string where = field_string(s.host);
    if (!where.empty() || s.pid != 0) where = " host=" + where + " pid=" + std::to_string(s.pid);
    rows.push_back({{field_string(s.service), state, reason, s.input_late ? "yes" : "no",
                     std::to_string(s.deadline_misses), std::to_string(s.samples_in), std::to_string(s.samples_out),
                     std::to_string(s.rejected), field_string(s.detail) + where, age.str()}});
  }
  std::vector<std::size_t> width(header.size());
  for (std::size_t c = 0; c < header.size(); ++c) {
    width[c] = header[c].size();
    for (const auto& r : rows) width[c] = std::max(width[c], r.cells[c].size());
  }
  auto line = [&](const std::vector<std::string>& cells) {
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const bool last = c + 1 == cells.size();
      out << cells[c];
      if (!last) out << std::string(width[c] - cells[c].size() + 2, ' ');
    }
    out << '\n';
  };
  line(header);
  for (const auto& r : rows) line(r.cells);
}

namespace {

// Positive, finite; names the option in the message.
void check_gains(const std::vector<double>& values, const char* option, bool zero_allowed) {
  for (double v : values) {
    if (!std::isfinite(v) || v < 0.0 || (!zero_allowed && v == 0.0)) {
      std::ostringstream message;
      message << "gain " << v << " must be finite and " << (zero_allowed ? ">= 0" : "> 0");
      throw CLI::ValidationError(option, message.str());
    }
  }
}

}  // namespace

int run_maoctl(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CLI::App app{"maoctl: operator commands to mao's services, each acknowledged; component status"};
  app.require_subcommand(1);
  app.fallthrough();
  int domain = 0;
  std::string dds_config;
  std::string telescope = kDefaultTelescope;
  app.add_option("--domain", domain, "DDS domain id")->capture_default_str()->check(CLI::Range(0, 230));
  app.add_option("--dds-config", dds_config,
                 "Cyclone DDS configuration file (default: CYCLONEDDS_URI, else loopback only)");
  app.add_option("--telescope", telescope, "telescope id")->capture_default_str();

  double wait_s = 2.0;
  auto* status = app.add_subcommand("status", "print the latest status of every component");
  status->add_option("--wait", wait_s, "seconds to collect statuses")
      ->capture_default_str()
      ->check(number_above(0.0, true));

  double timeout_s = 3.0;
  std::string component;
  std::vector<double> ki, kp, ka, offsets, axis_offsets;
  std::string on_off;
  struct Simple {
    const char* name;
    mao_msg_OperatorCommandKind kind;
    const char* help;
  };
  const Simple simple[] = {
      {"enable", mao_msg_CMD_ENABLE, "STANDBY -> ENABLED"},
      {"disable", mao_msg_CMD_DISABLE, "ENABLED -> STANDBY"},
      {"recover", mao_msg_CMD_RECOVER, "FAULT -> STANDBY"},
      {"reset", mao_msg_CMD_RESET, "controller: integrator to zero"},
  };
  std::map<CLI::App*, mao_msg_OperatorCommandKind> kinds;
  auto command = [&](const char* name, const char* help, mao_msg_OperatorCommandKind kind) {
    auto* sub = app.add_subcommand(name, help);
    sub->add_option("component", component, "target service (\"*\": every service)")->required();
    sub->add_option("--timeout", timeout_s, "seconds to wait for the acknowledgement")
        ->capture_default_str()
        ->check(number_above(0.0, false));
    kinds[sub] = kind;
    return sub;
  };
  for (const auto& s : simple) command(s.name, s.help, s.kind);
  auto* gains = command("gains", "controller: set k_i and k_p per axis (k_a = 1/k_p)",
                        mao_msg_CMD_SET_GAINS);
  gains->add_option("--ki", ki, "integral gains per axis, 1/s: a,b,...")->required()->delimiter(',');
  gains->add_option("--kp", kp, "proportional gains per axis (>= 0): c,d,...")->required()->delimiter(',');
  gains->add_option("--ka", ka, "anti-windup gains per axis (>= 0): e,f,...; default: the controller keeps its k_a")
      ->delimiter(',');
  auto* offset = command("epl-offset", "controller: EPL offset per radiator, metres",
                         mao_msg_CMD_SET_EPL_OFFSET);
  offset->add_option("offsets", offsets, "v1,...,vm in metres")->required()->delimiter(',');
  auto* dry = command("dry-run", "controller: dry run (compute, do not command); actuator (COSMOS): limit, do not send; on or off",
                      mao_msg_CMD_SET_DRY_RUN);
  dry->add_option("mode", on_off, "on|off")->required()->check(CLI::IsMember({"on", "off"}));
  auto* confirm = command("confirm-offsets",
                          "actuator: confirm the offsets the drive holds now, one per axis in metres (when the "
                          "actuator cannot know them it refuses to move until confirmed)",
                          mao_msg_CMD_CONFIRM_OFFSETS);
  confirm->add_option("--offsets", axis_offsets, "x,z,... in metres, one per axis")->required()->delimiter(',');

  CommandRequest request;
  const auto parsed = cli::parse_or_exit(app, argc, argv, "maoctl", out, err, [&] {
    if (*gains) {
      if (ki.size() != kp.size()) {
        throw CLI::ValidationError("--ki/--kp", "--ki has " + std::to_string(ki.size()) +
                                                    " values but --kp has " +
                                                    std::to_string(kp.size()) + "; give one per axis");
      }
      if (!ka.empty() && ka.size() != ki.size()) {
        throw CLI::ValidationError("--ka", "--ka has " + std::to_string(ka.size()) + " values but --ki has " +
                                               std::to_string(ki.size()) + "; give one per axis");
      }
      check_gains(ki, "--ki", /*zero_allowed=*/false);
      check_gains(kp, "--kp", /*zero_allowed=*/true);
      check_gains(ka, "--ka", /*zero_allowed=*/true);
      request.values = ki;
      request.values.insert(request.values.end(), kp.begin(), kp.end());
      request.values.insert(request.values.end(), ka.begin(), ka.end());
    }
    if (*offset) {
      if (offsets.size() > mao_msg_kMaxRadiators) {
        throw CLI::ValidationError("offsets", std::to_string(offsets.size()) +
                                                  " values, at most " +
                                                  std::to_string(mao_msg_kMaxRadiators));
      }
      for (double v : offsets) {
        if (!std::isfinite(v)) throw CLI::ValidationError("offsets", "offset must be finite");
      }
      request.values = offsets;
    }
    if (*dry) request.values = {on_off == "on" ? 1.0 : 0.0};
    if (*confirm) {
      if (axis_offsets.size() > mao_msg_kMaxAxes) {
        throw CLI::ValidationError("--offsets", std::to_string(axis_offsets.size()) + " values, at most " +
                                                    std::to_string(mao_msg_kMaxAxes) + " (one per axis)");
      }
      for (double v : axis_offsets) {
        if (!std::isfinite(v)) throw CLI::ValidationError("--offsets", "offset must be finite (metres)");
      }
      request.values = axis_offsets;
    }
    if (component.size() > 31) {
      throw CLI::ValidationError("component", "'" + component + "' is longer than 31 characters");
    }
    cli::check_telescope_id(telescope);
  });
  if (parsed) return *parsed;

  const Connection connection{static_cast<dds_domainid_t>(domain), telescope};
  try {
    err << "maoctl: " << dds_layer::configure_domain(connection.domain_id, dds_config) << "\n";
    if (*status) {
      std::set<std::string> not_alive;
      const auto statuses = read_status(
          connection, milliseconds(static_cast<std::int64_t>(std::llround(wait_s * 1e3))), &not_alive);
      if (statuses.empty()) {
        err << "maoctl: no component of " << telescope << " answered within " << wait_s
            << " s on domain " << domain << "\n";
        return 1;
      }
      const std::int64_t now = now_ns();
      const auto rows = status_rows(statuses, not_alive, now);
      print_status_table(out, rows, now);
      std::string lost;
      for (const auto& r : rows) {
        if (r.lost) lost += (lost.empty() ? "" : ", ") + field_string(r.status.service);
      }
      if (!lost.empty()) {
        err << "maoctl: LOST: " << lost << "\n";
        return kExitLost;
      }
      return 0;
    }
    for (const auto& [sub, kind] : kinds) {
      if (*sub) request.kind = kind;
    }
    request.service = component;
    request.timeout = milliseconds(static_cast<std::int64_t>(std::llround(timeout_s * 1e3)));
    const CommandResult result = send_command(connection, request, [&out](const mao_msg_OperatorAck& ack) {
      out << format_ack(ack) << std::endl;
    });
    if (result.outcome == CommandOutcome::kTimeout) {
      err << "maoctl: " << to_string(request.kind) << " " << component << " (command "
          << result.command_id << "): timed out after " << timeout_s << " s: " << result.reason
          << "\n";
    }
    return exit_code(result.outcome);
  } catch (const std::invalid_argument& e) {
    err << "maoctl: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    err << "maoctl: " << e.what() << "\n";
    return 5;
  }
}

}  // namespace mao::maoctl
