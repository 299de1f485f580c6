#include "services/mao_controller/controller_service.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstring>
#include <sstream>

#include "config/loader.hpp"
#include "dds_layer/clock.hpp"
#include "service/publish.hpp"

namespace mao::services {

using service::seconds_ns;

ControllerService::ControllerService(service::ServiceShell& shell, control::TelescopeProfile profile,
                                     ControllerSettings settings)
    : shell_(shell),
      profile_(std::move(profile)),
      settings_(validated(node::with_heartbeat(std::move(settings), shell.options().heartbeat_s), profile_)),
      log_sink_(shell.log()),
      node_(profile_, settings_, shell.options().max_clock_skew_s, config::metres_per_unit(profile_.length_unit),
            shell.lifecycle().state() == service::State::kEnabled, service::node_now(), log_sink_),
      epl_reader_(shell.dds(),
                  {.sample = [this](const mao_msg_EplMeasurement& epl) { handle(epl); },
                   .deadline_missed =
                       [this](std::uint32_t total) {
                         shell_.counters().deadline_misses = total;
                         node_.deadline_missed();
                         shell_.set_input_late(true, "EPL samples late: DDS deadline missed, integrator frozen, command held");
                       },
                   .incompatible_qos =
                       [this](std::uint32_t policy) {
                         shell_.log().error("EPL reader: incompatible QoS with a writer (policy id {})", policy);
                       }},
                  dds_layer::topic_qos<mao_msg_EplMeasurement>(seconds_ns(settings_.epl_deadline_s))),
      homology_reader_(shell.dds(),
                       {.sample = [this](const mao_msg_HomologyCorrection& h) { on_homology(h); },
                        .incompatible_qos =
                            [this](std::uint32_t policy) {
                              shell_.log().error("homology reader: incompatible QoS (policy id {})", policy);
                            }}),
      state_reader_(shell.dds(),
                    {.sample = [this](const mao_msg_SubreflectorState& st) { on_state(st); },
                     .incompatible_qos =
                         [this](std::uint32_t policy) {
                           shell_.log().error("actuator state reader: incompatible QoS (policy id {})", policy);
                         }}),
      command_writer_(shell.dds(),
                      {.incompatible_qos =
                           [this](std::uint32_t policy) {
                             shell_.log().error("command writer: incompatible QoS with a reader (policy id {})", policy);
                           }},
                      dds_layer::topic_qos<mao_msg_SubreflectorCommand>(seconds_ns(settings_.epl_deadline_s))),
      telemetry_writer_(shell.participant()),
      peer_status_reader_(shell.dds(), {.sample = [this](const mao_msg_ComponentStatus& s) { on_peer_status(s); }},
                          dds_layer::make_qos(dds_layer::QosProfile::kLatchedState)),
      watchdog_timer_(shell.io()),
      fault_feed_(shell, profile_, service::FaultFeed::Use::kObserve, "controller") {
  node_.set_writer_evidence(&shell_);
  shell_.set_state_hook(
      [this](service::State, service::State to) { node_.set_enabled(to == service::State::kEnabled, service::node_now()); });
  shell_.set_command_handler([this](const mao_msg_OperatorCommand& c) { return on_command(c); });
  shell_.set_detail([this] { return detail(); });
  shell_.log().info("controller: profile {} ({}), m = {}, n = {}, EPL deadline {} s, homology max age {} s, "
                    "take-over after {} s (EPL), {} s (state), {} s (homology), "
                    "at least {} valid radiators, clock skew bound {} s, {} scheduled EPL offsets{}",
                    profile_.name, profile_.source, profile_.radiator_count(), profile_.axis_count(),
                    settings_.epl_deadline_s, settings_.homology_max_age_s, settings_.epl_takeover_s,
                    settings_.state_takeover_s, settings_.homology_takeover_s, settings_.min_radiators,
                    shell.options().max_clock_skew_s, settings_.offset_schedule.size(),
                    settings_.dry_run ? ", DRY RUN" : "");
  watchdog();
}

std::string ControllerService::detail() const {
  std::string s = node_.detail(service::now_ns());
  if (const auto faults = fault_feed_.detail(); !faults.empty()) s += " " + faults;
  return s;
}

ControllerService::~ControllerService() {
  if (received_.empty()) return;
  shell_.log().info("latency EPL sample -> received {}", stats::latency_text(received_.summary(), "samples"));
  if (!commanded_.empty()) {
    shell_.log().info("latency EPL sample -> command written {}", stats::latency_text(commanded_.summary(), "commands"));
  }
}

void ControllerService::watchdog() {
  const auto now = service::node_now();
  const auto w = node_.watchdog(now, shell_.lifecycle().state() == service::State::kEnabled,
                                shell_.counters().input_late);
  if (w.late) shell_.set_input_late(true, *w.late);
  // Wakes when the latest sample's deadline runs out (plus 0.1 ms), so a
  // silence is seen right at the deadline while the timer fires about once
  // per deadline, not once per check interval; when already late or not
  // enabled, a coarse deadline / 3 (capped at 50 ms).
  watchdog_timer_.expires_at(std::chrono::steady_clock::time_point(std::chrono::nanoseconds(w.next_steady_ns)));
  watchdog_timer_.async_wait(shell_.guarded([this](const boost::system::error_code& ec) {
    if (!ec) watchdog();
  }));
}

void ControllerService::on_homology(const mao_msg_HomologyCorrection& h) {
  node::HomologyInput in{{h.writer_incarnation, h.sequence_number, h.source_time_ns}, h.radiator_count,
                         std::span<const double>(h.g_m)};
  if (!node_.on_homology(in, service::node_now())) ++shell_.counters().rejected;
}

void ControllerService::on_state(const mao_msg_SubreflectorState& st) {
  node::ActuatorStateInput in{{st.writer_incarnation, st.sequence_number, st.source_time_ns}, st.axis_count,
                              std::span<const double>(st.target_m)};
  node_.on_actuator_state(in, service::node_now());
}

namespace {
std::string text_of(const char* fixed, std::size_t size) { return {fixed, strnlen(fixed, size)}; }

const char* state_name(mao_msg_LifecycleState s) {
  switch (s) {
    case mao_msg_STATE_STANDBY: return "STANDBY";
    case mao_msg_STATE_ENABLED: return "ENABLED";
    case mao_msg_STATE_FAULT: return "FAULT";
    case mao_msg_STATE_SHUTDOWN: return "SHUTDOWN";
  }
  return "in an unknown state";
}

// dry_run=1 among the service's own keys (before the shell's heartbeat_s=).
bool says_dry_run(std::string_view detail) {
  detail = detail.substr(0, detail.rfind("heartbeat_s="));
  for (std::size_t at = detail.find("dry_run=1"); at != std::string_view::npos; at = detail.find("dry_run=1", at + 1)) {
    const bool starts = at == 0 || detail[at - 1] == ' ';
    const std::size_t end = at + std::strlen("dry_run=1");
    if (starts && (end == detail.size() || detail[end] == ' ')) return true;
  }
  return false;
}
}  // namespace

void ControllerService::on_peer_status(const mao_msg_ComponentStatus& s) {
  if (text_of(s.service, sizeof s.service) != "actuator") return;
  auto it = std::find_if(actuators_.begin(), actuators_.end(),
                         [&](const ActuatorStatus& a) { return a.incarnation == s.writer_incarnation; });
  if (it == actuators_.end()) {
    if (actuators_.size() >= kActuatorsKept) actuators_.erase(actuators_.begin());
    actuators_.push_back({s.writer_incarnation, {}});
    it = actuators_.end() - 1;
  }
  auto& v = it->view;
  v.heard = true;
  v.enabled = s.state == mao_msg_STATE_ENABLED;
  v.state = state_name(s.state);
  v.reason = text_of(s.reason, sizeof s.reason);
  v.dry_run = says_dry_run(text_of(s.detail, sizeof s.detail));
}

std::string ControllerService::actuator_not_acting() const {
  const std::uint64_t incarnation = node_.actuator_incarnation();
  if (incarnation == 0) return {};  // no state yet: the node holds for that
  node::ActuatorStatusView view;
  for (const auto& a : actuators_) {
    if (a.incarnation == incarnation) view = a.view;
  }
  const std::int64_t now = service::now_ns();
  for (const auto& i : shell_.roster().instances()) {
    if (i.service == "actuator" && i.incarnation == incarnation && shell_.roster().lost(i, now)) view.lost = true;
  }
  return node::actuator_not_acting(view);
}

node::ControllerContext ControllerService::context() const {
  // ENABLED, and no other controller instance is live (README, "Safety").
  return {.now = service::node_now(),
          .may_act = shell_.may_act(),
          .fault = shell_.lifecycle().state() == service::State::kFault,
          .actuator_not_acting = actuator_not_acting()};
}

void ControllerService::handle(const mao_msg_EplMeasurement& epl) {
  received_.record(service::now_ns() - epl.source_time_ns);
  auto& counters = shell_.counters();
  ++counters.samples_in;
  const node::EplInput in{{epl.writer_incarnation, epl.sequence_number, epl.source_time_ns},
                          epl.radiator_count,
                          std::span<const double>(epl.epl_m),
                          std::span<const bool>(epl.valid)};
  const bool was_held_for_actuator = node_.held_for_actuator();
  const auto& out = node_.on_epl(in, context());
  if (out.accepted && counters.input_late) shell_.set_input_late(false, "");
  // A hold for the actuator begins or ends: say so now, not at the next heartbeat.
  if (node_.held_for_actuator() != was_held_for_actuator) shell_.publish_status();
  if (out.refused) {
    ++counters.rejected;
    return;
  }
  publish(epl, out);
}

namespace {
mao_msg_ControllerMode to_idl(node::ControllerMode mode) {
  switch (mode) {
    case node::ControllerMode::kClosedLoop: return mao_msg_MODE_CLOSED_LOOP;
    case node::ControllerMode::kHold: return mao_msg_MODE_HOLD;
    case node::ControllerMode::kDryRun: return mao_msg_MODE_DRY_RUN;
    case node::ControllerMode::kFault: return mao_msg_MODE_FAULT;
    case node::ControllerMode::kStandby: break;
  }
  return mao_msg_MODE_STANDBY;
}
}  // namespace

void ControllerService::publish(const mao_msg_EplMeasurement& epl, const node::ControllerOutput& out) {
  const Eigen::Index m = out.q_hat_m.size();
  const Eigen::Index n = out.u_m.size();
  if (out.mode == node::ControllerMode::kClosedLoop) {
    mao_msg_SubreflectorCommand c{};
    service::stamp(c, epl.telescope_id, ++command_sequence_, epl.source_time_ns);
    c.epl_sequence = epl.sequence_number;
    c.axis_count = static_cast<std::uint16_t>(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      c.u_m[i] = out.u_m(i);
      c.u_tilde_m[i] = out.u_tilde_m(i);
      c.saturated[i] = out.saturation(i) > 0   ? mao_msg_SATURATION_UPPER
                       : out.saturation(i) < 0 ? mao_msg_SATURATION_LOWER
                                               : mao_msg_SATURATION_NONE;
    }
    if (service::write_counted(shell_, command_writer_, c, "command")) {
      commanded_.record(service::now_ns() - epl.source_time_ns);
    }
  }
  mao_msg_ControllerTelemetry t{};
  service::stamp(t, epl.telescope_id, ++telemetry_sequence_, epl.source_time_ns);
  t.epl_sequence = epl.sequence_number;
  t.mode = to_idl(out.mode);
  t.interval_s = out.interval_s;
  t.radiator_count = static_cast<std::uint16_t>(m);
  t.axis_count = static_cast<std::uint16_t>(n);
  for (Eigen::Index i = 0; i < m; ++i) {
    t.q_hat_m[i] = out.q_hat_m(i);
    t.g_m[i] = out.g_m(i);
    t.epl_offset_m[i] = out.epl_offset_m(i);
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    t.xi_hat_m[i] = out.xi_hat_m(i);
    t.v_m_times_s[i] = out.v_m_times_s(i);
    t.u_tilde_m[i] = out.u_tilde_m(i);
    t.u_m[i] = out.u_m(i);
  }
  if (telemetry_writer_.write(t) < 0) shell_.log().warn("telemetry write failed");
}

std::optional<service::CommandOutcome> ControllerService::on_command(const mao_msg_OperatorCommand& cmd) {
  const std::span<const double> values(cmd.values, std::min<std::size_t>(cmd.value_count, std::size(cmd.values)));
  node::Reply r;
  switch (cmd.kind) {
    case mao_msg_CMD_SET_GAINS: r = node_.set_gains(values); break;
    case mao_msg_CMD_SET_EPL_OFFSET: r = node_.set_epl_offset(values); break;
    case mao_msg_CMD_SET_DRY_RUN: r = node_.set_dry_run(values); break;
    case mao_msg_CMD_RESET: r = node_.reset(shell_.lifecycle().state() == service::State::kEnabled); break;
    default: return std::nullopt;
  }
  if (r.changed) shell_.publish_status();
  return service::CommandOutcome{r.ok, r.reason};
}

}  // namespace mao::services
