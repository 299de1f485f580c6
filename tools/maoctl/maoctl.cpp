#include "maoctl.hpp"

#include "cli/parse.hpp"
#include "named_values.hpp"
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

#include "cli/number_option.hpp"
#include "cli/parse.hpp"
#include "dds_layer/clock.hpp"
#include "dds_layer/domain.hpp"
#include "dds_layer/endpoints.hpp"
#include "node/axis_names.hpp"
#include "service/idl_text.hpp"
#include "config/expected_option.hpp"
#include "service/expected.hpp"
#include "service/roster.hpp"

namespace mao::maoctl {

namespace {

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
    case mao_msg_CMD_UNKNOWN: return "unknown";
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
                                   const std::set<std::string>& not_alive, std::int64_t now,
                                   const std::vector<std::string>& expected) {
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
  std::set<std::string> heard;
  for (const auto& r : rows) heard.insert(field_string(r.status.service));
  for (const auto& name : service::missing_components(expected, heard)) {
    StatusRow row;
    copy_name(row.status.service, name, "component");
    row.status.state = mao_msg_STATE_FAULT;
    row.missing = true;
    row.lost_why = "expected, but no status heard from it (never started, or stopped before this reader joined)";
    rows.push_back(row);
  }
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
    if (r.from_peer || r.missing) {
      age << "-";
    } else {
      age << std::fixed << std::setprecision(1) << static_cast<double>(now - s.source_time_ns) * 1e-9;
    }
    std::string state = to_string(s.state);
    std::string reason = field_string(s.reason);
    if (r.missing) {
      state = "MISSING";
      reason = r.lost_why;
    } else if (r.lost) {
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

struct NamedList {
  std::string option;
  std::vector<NamedValue> values;
  bool per_radiator = false;  // else per axis
};

struct NamedTarget {
  Connection connection;
  std::string component;
  milliseconds timeout;
  bool confirm_offsets = false;  // compare with the held offsets (mao_state) and step_max first
};

std::string mm(double metres) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(4) << metres * 1e3 << " mm";
  return s.str();
}

// The lists in the target's own order of axes / radiators (named in its
// status detail, node/axis_names.hpp) appended to `values`; for
// confirm-offsets the per-axis difference from the offsets the actuator
// holds (its mao_state's target_m) shown on `out`, and refused beyond
// step_max without `force` (the actuator refuses it too). nullopt: go on and
// send; else maoctl's exit code.
std::optional<int> resolve_named(const NamedTarget& t, const std::vector<NamedList>& named, bool force,
                                 std::vector<double>& values, std::ostream& out, std::ostream& err) {
  // The actuator's state, read while its status is collected.
  std::optional<dds_layer::Participant> participant;
  std::optional<dds_layer::Reader<mao_msg_SubreflectorState>> states;
  if (t.confirm_offsets) {
    participant.emplace(t.connection.domain_id, t.connection.telescope_id);
    states.emplace(*participant);
  }
  const auto statuses = read_status(t.connection, kEveryoneWindow, nullptr, t.timeout);
  std::optional<mao_msg_ComponentStatus> status;
  for (const auto& s : statuses) {
    if (field_string(s.service) == t.component && s.state != mao_msg_STATE_SHUTDOWN &&
        (!status || s.source_time_ns > status->source_time_ns)) {
      status = s;
    }
  }
  const std::string whose = "the " + t.component;
  if (!status) {
    err << "maoctl: no status from " << t.component << " of " << t.connection.telescope_id << " within "
        << std::chrono::duration<double>(t.timeout).count()
        << " s: the names of its axes and radiators, by which values are given, come from its status\n";
    return 4;
  }
  const std::string detail = field_string(status->detail);
  const auto names_of = [&](bool per_radiator) -> std::optional<std::vector<std::string>> {
    const auto list = node::detail_value(detail, per_radiator ? node::kRadiatorsKey : node::kAxesKey);
    if (!list || list->empty()) return std::nullopt;
    return node::split_list(*list);
  };
  std::vector<std::string> axes;
  for (const auto& list : named) {
    const auto names = names_of(list.per_radiator);
    if (!names) {
      err << "maoctl: " << t.component << "'s status names no " << (list.per_radiator ? "radiators" : "axes") << " ("
          << (list.per_radiator ? node::kRadiatorsKey : node::kAxesKey)
          << "=): is it a service for this command, and as new as this maoctl?\n";
      return 2;
    }
    try {
      const auto ordered = in_order(list.option, list.values, *names, list.per_radiator ? "radiator" : "axis", whose);
      values.insert(values.end(), ordered.begin(), ordered.end());
    } catch (const std::invalid_argument& e) {
      err << "maoctl: " << e.what() << "\n";
      return 2;
    }
    out << t.component << ": " << list.option << " by its " << (list.per_radiator ? "radiators" : "axes") << " "
        << node::names_entry("", *names).substr(1) << " (from its status)\n";
    if (!list.per_radiator) axes = *names;
  }
  if (!t.confirm_offsets) return std::nullopt;

  // The offsets the actuator holds: its latest state (NaN: unknown to it too).
  std::optional<mao_msg_SubreflectorState> held;
  states->take_each([&](const mao_msg_SubreflectorState& s) { held = s; });
  std::vector<double> step_max;
  if (const auto text = node::detail_value(detail, node::kStepMaxKey)) {
    for (const auto& v : node::split_list(*text)) step_max.push_back(std::strtod(v.c_str(), nullptr));
  }
  std::ostringstream beyond;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    const double v = values[i];
    out << "  " << axes[i] << ": " << mm(v) << " (" << v << " m)";
    const bool known = held && held->axis_count == axes.size() && std::isfinite(held->target_m[i]);
    if (!known) {
      out << "; held: unknown (" << (held ? "the actuator's state says so" : "no state from the actuator")
          << "), nothing to compare\n";
      continue;
    }
    const double diff = v - held->target_m[i];
    out << "; held " << mm(held->target_m[i]) << ": differs by " << (diff >= 0 ? "+" : "") << mm(diff);
    if (i < step_max.size()) {
      out << " (step_max " << mm(step_max[i]) << ")";
      if (std::abs(diff) > step_max[i] + 1e-9) {  // as the actuator: 1 nm, below COSMOS's 0.1 um
        beyond << (beyond.tellp() == 0 ? "" : ", ") << axes[i] << " by " << (diff >= 0 ? "+" : "") << mm(diff)
               << " (step_max " << mm(step_max[i]) << ")";
      }
    }
    out << "\n";
  }
  out << std::flush;
  if (beyond.tellp() != 0 && !force) {
    err << "maoctl: confirm-offsets " << t.component << ": differs from the offsets it holds beyond step_max: "
        << beyond.str()
        << "; nothing sent. Make sure of what the drive holds, then confirm again with --force\n";
    return 2;
  }
  if (force) values.push_back(1.0);  // the actuator's force flag, after the offsets
  return std::nullopt;
}

}  // namespace

int run_maoctl(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CLI::App app{"maoctl: operator commands to mao's services, each acknowledged; component status"};
  app.require_subcommand(1);
  app.fallthrough();
  int domain = 0;
  std::string dds_config;
  std::string telescope = kDefaultTelescope;
  cli::number_option(app, "--domain", domain, "DDS domain id", {.min = 0, .max = cli::kMaxDomainId})->capture_default_str();
  app.add_option("--dds-config", dds_config,
                 "Cyclone DDS configuration file (default: CYCLONEDDS_URI, else loopback only)");
  app.add_option("--telescope", telescope, "telescope id")->capture_default_str();
  config::ExpectedOption expected_option;
  expected_option.add_to(app, "status: ");

  double wait_s = 2.0;
  auto* status = app.add_subcommand("status", "print the latest status of every component");
  cli::number_option(*status, "--wait", wait_s,
                     "collect statuses at least this long (longer, up to 5 s, while discovery still brings status writers)",
                     {.min = 0, .max = cli::kMaxPeriodSeconds, .unit = "s", .zero = "only while discovery brings writers"})
      ->capture_default_str();

  double timeout_s = 3.0;
  std::string component;
  // Per axis / per radiator: NAME=VALUE tokens (named_values.hpp), mapped to
  // the target's order once its status names them.
  std::vector<std::string> ki, kp, ka, offsets, axis_offsets;
  bool force = false;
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
    cli::number_option(*sub, "--timeout", timeout_s, "wait this long for the acknowledgement",
                       {.min = 1e-3, .max = cli::kMaxPeriodSeconds, .unit = "s"})
        ->capture_default_str();
    kinds[sub] = kind;
    return sub;
  };
  for (const auto& s : simple) command(s.name, s.help, s.kind);
  auto* gains = command("gains",
                        "controller: set k_i and k_p per axis, by axis name; k_a is kept unless --ka is given",
                        mao_msg_CMD_SET_GAINS);
  gains->add_option("--ki", ki, "integral gains per axis, 1/s (> 0): NAME=VALUE,... e.g. Z=1.57,X=1.57")
      ->required()
      ->delimiter(',');
  gains->add_option("--kp", kp, "proportional gains per axis (>= 0): NAME=VALUE,... e.g. Z=0.316,X=0.316")
      ->required()
      ->delimiter(',');
  gains->add_option("--ka", ka,
                    "anti-windup gains per axis (>= 0): NAME=VALUE,...; default: the controller keeps its k_a")
      ->delimiter(',');
  auto* offset = command("epl-offset", "controller: EPL offset per radiator, by radiator name, metres",
                         mao_msg_CMD_SET_EPL_OFFSET);
  offset->add_option("offsets", offsets, "NAME=VALUE,... in metres, every radiator of the controller's profile once, e.g. c=0,t=1e-4,r=0,b=0,l=0")
      ->required()
      ->delimiter(',');
  auto* dry = command("dry-run", "controller: dry run (compute, do not command); actuator (COSMOS): limit, do not send; on or off",
                      mao_msg_CMD_SET_DRY_RUN);
  dry->add_option("mode", on_off, "on|off")->required()->check(CLI::IsMember({"on", "off"}));
  auto* confirm = command("confirm-offsets",
                          "actuator: confirm the offsets the drive holds now, by axis name in metres (when the "
                          "actuator cannot know them it refuses to move until confirmed)",
                          mao_msg_CMD_CONFIRM_OFFSETS);
  confirm->add_option("--offsets", axis_offsets,
                      "NAME=VALUE,... in metres, every axis of the actuator's profile once, by the names in its "
                      "status (axes=), e.g. Z=-0.0102,X=0.01275")
      ->required()
      ->delimiter(',');
  confirm->add_flag("--force", force,
                    "confirm even where an axis differs from the offsets the actuator holds by more than its step_max "
                    "(the difference is shown first)");

  std::string writer_text;
  auto* accept = command("accept-writer",
                         "any service: follow the writer of this incarnation (hex, as its refusal names it) in place "
                         "of the live one, on every stream of the service it writes (one writer per stream)",
                         mao_msg_CMD_ACCEPT_WRITER);
  accept->add_option("incarnation", writer_text, "the writer's incarnation, 16 hex digits")->required();

  CommandRequest request;
  // Per-axis and per-radiator values, by name (checked here; mapped to the
  // target's order once its status names them).
  std::vector<NamedList> named;
  const auto parsed = cli::parse_or_exit(app, argc, argv, "maoctl", out, err, [&] {
    const auto parse = [&](const char* option, const std::vector<std::string>& tokens, const char* example,
                           bool per_radiator = false) {
      try {
        named.push_back({option, parse_named(option, tokens, example), per_radiator});
      } catch (const std::invalid_argument& e) {
        throw CLI::ValidationError(option, e.what());
      }
      return named.back().values;
    };
    const auto values = [](const std::vector<NamedValue>& v) {
      std::vector<double> numbers;
      for (const auto& x : v) numbers.push_back(x.value);
      return numbers;
    };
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
      check_gains(values(parse("--ki", ki, "Z=1.57,X=1.57")), "--ki", /*zero_allowed=*/false);
      check_gains(values(parse("--kp", kp, "Z=0.316,X=0.316")), "--kp", /*zero_allowed=*/true);
      if (!ka.empty()) check_gains(values(parse("--ka", ka, "Z=3.16,X=3.16")), "--ka", /*zero_allowed=*/true);
    }
    if (*offset) {
      if (offsets.size() > mao_msg_kMaxRadiators) {
        throw CLI::ValidationError("offsets", std::to_string(offsets.size()) + " values, at most " +
                                                  std::to_string(mao_msg_kMaxRadiators));
      }
      parse("offsets", offsets, "c=0,t=1e-4,r=0,b=0,l=0", /*per_radiator=*/true);
    }
    if (*dry) request.values = {on_off == "on" ? 1.0 : 0.0};
    if (*confirm) {
      if (axis_offsets.size() > mao_msg_kMaxAxes) {
        throw CLI::ValidationError("--offsets", std::to_string(axis_offsets.size()) + " values, at most " +
                                                    std::to_string(mao_msg_kMaxAxes) + " (one per axis)");
      }
      parse("--offsets", axis_offsets, "Z=-0.0102,X=0.01275");
    }
    if (!named.empty() && component == "*") {
      throw CLI::ValidationError("component", "values per axis or radiator go to one named service, not \"*\"");
    }
    if (component.size() > 31) {
      throw CLI::ValidationError("component", "'" + component + "' is longer than 31 characters");
    }
    cli::check_telescope_id(telescope);
  });
  if (parsed) return *parsed;
  std::vector<std::string> expected = service::default_expected_components();
  try {
    expected = expected_option.resolve();
  } catch (const std::exception& e) {
    err << "maoctl: " << e.what() << "\n";
    return 2;
  }

  const Connection connection{static_cast<dds_domainid_t>(domain), telescope};
  try {
    err << "maoctl: " << dds_layer::configure_domain(connection.domain_id, dds_config) << "\n";
    if (*status) {
      std::set<std::string> not_alive;
      const auto statuses = read_status(
          connection, cli::to_duration<milliseconds>(wait_s, "--wait"), &not_alive);
      const std::int64_t now = now_ns();
      const auto rows = status_rows(statuses, not_alive, now, expected);
      if (statuses.empty()) {
        if (!rows.empty()) print_status_table(out, rows, now);
        err << "maoctl: no component of " << telescope << " answered within "
            << std::max(wait_s, std::chrono::duration<double>(service::kStatusSettleLimit).count())
            << " s on domain " << domain << "\n";
        return 1;
      }
      print_status_table(out, rows, now);
      std::vector<std::string> lost, missing;
      for (const auto& r : rows) {
        if (r.missing) {
          missing.push_back(field_string(r.status.service));
        } else if (r.lost) {
          lost.push_back(field_string(r.status.service));
        }
      }
      if (!lost.empty()) err << "maoctl: LOST: " << service::join_names(lost) << "\n";
      if (!missing.empty()) err << "maoctl: MISSING: " << service::join_names(missing) << "\n";
      return lost.empty() && missing.empty() ? 0 : kExitLost;
    }
    for (const auto& [sub, kind] : kinds) {
      if (*sub) request.kind = kind;
    }
    request.service = component;
    request.timeout = cli::to_duration<milliseconds>(timeout_s, "--timeout");
    if (!named.empty()) {
      const NamedTarget target{connection, component, request.timeout, request.kind == mao_msg_CMD_CONFIRM_OFFSETS};
      if (const auto refused = resolve_named(target, named, force, request.values, out, err)) return *refused;
    }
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
