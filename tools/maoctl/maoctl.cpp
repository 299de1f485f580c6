#include "maoctl.hpp"

#include "cli/parse.hpp"
#include "dds_layer/names.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <charconv>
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

#include "cli/number_check.hpp"
#include "cli/parse.hpp"
#include "dds_layer/clock.hpp"
#include "dds_layer/domain.hpp"
#include "service/idl_text.hpp"
#include "service/roster.hpp"

namespace mao::maoctl {

namespace {

using cli::number_above;
using dds_layer::now_ns;

using std::chrono::milliseconds;
using service::copy_name;
using service::field_string;

}  // namespace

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
    case mao_msg_CMD_ACCEPT_WRITER: return "accept-writer";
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
  status->add_option("--wait", wait_s, "seconds to collect statuses at least (longer, up to 5 s, while discovery still brings status writers)")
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

  std::string writer_text;
  auto* accept = command("accept-writer",
                         "any service: follow the writer of this incarnation (hex, as its refusal names it) in place "
                         "of the live one, on every stream of the service it writes (one writer per stream)",
                         mao_msg_CMD_ACCEPT_WRITER);
  accept->add_option("incarnation", writer_text, "the writer's incarnation, 16 hex digits")->required();

  CommandRequest request;
  const auto parsed = cli::parse_or_exit(app, argc, argv, "maoctl", out, err, [&] {
    if (*accept) {
      std::uint64_t incarnation = 0;
      const auto* first = writer_text.data();
      const auto* last = first + writer_text.size();
      const auto r = std::from_chars(first, last, incarnation, 16);
      if (writer_text.empty() || writer_text.size() > 16 || r.ec != std::errc() || r.ptr != last) {
        throw CLI::ValidationError("incarnation", "\"" + writer_text + "\": must be 1-16 hex digits");
      }
      request.values = {static_cast<double>(incarnation >> 32U), static_cast<double>(incarnation & 0xffffffffULL)};
    }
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
        err << "maoctl: no component of " << telescope << " answered within "
            << std::max(wait_s, std::chrono::duration<double>(service::kStatusSettleLimit).count())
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
