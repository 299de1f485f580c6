#include "services/mao_actuator/actuator_service.hpp"

#include <cmath>
#include <cstring>
#include <sstream>

#include "config/loader.hpp"
#include "stats/latency.hpp"
#include "dds_layer/clock.hpp"
#include "service/publish.hpp"

namespace mao::services {

using service::seconds_ns;
using std::chrono::duration_cast;

ActuatorService::ActuatorService(service::ServiceShell& shell, const control::TelescopeProfile& profile,
                                 ActuatorSettings settings, std::unique_ptr<DriveBackend> drive)
    : shell_(shell),
      profile_(profile),
      settings_(validated(node::with_heartbeat(settings, shell.options().heartbeat_s), profile)),
      drive_(std::move(drive)),
      log_sink_(shell.log()),
      node_(profile_, settings_, shell.options().max_clock_skew_s, config::metres_per_unit(profile.length_unit), *drive_,
            service::node_now(), log_sink_,
            [this](const std::string& why) { shell_.set_input_late(!why.empty(), why, /*update_reason=*/true); }),
      command_reader_(shell.dds(),
                      {.sample = [this](const mao_msg_SubreflectorCommand& c) { on_command(c); },
                       .deadline_missed =
                           [this](std::uint32_t total) {
                             shell_.counters().deadline_misses = total;
                             node_.hold("commands late: DDS deadline missed, holding position", enabled());
                           },
                       .incompatible_qos =
                           [this](std::uint32_t policy) {
                             shell_.log().error("command reader: incompatible QoS with a writer (policy id {})", policy);
                           }},
                      dds_layer::topic_qos<mao_msg_SubreflectorCommand>(seconds_ns(settings_.command_deadline_s))),
      state_writer_(shell.participant()),
      weather_writer_(shell.participant()),
      timer_(shell.io()),
      fault_feed_(shell, profile, drive_->applies_faults() ? service::FaultFeed::Use::kApply : service::FaultFeed::Use::kObserve,
                  drive_->applies_faults() ? "simulated drive" : std::string(drive_->kind()) + " (a real drive)",
                  scenario::FaultApplier::kDrive) {
  node_.set_writer_evidence(&shell_);
  if (drive_->applies_faults()) {
    fault_feed_.set_on_change([this] {
      drive_->set_faults(fault_feed_.faults(), [this] { return fault_feed_.scenario_time(service::now_ns()); });
    });
  }
  if (settings_.publish_elevation) {
    elevation_writer_.emplace(shell.participant());
  }
  drive_->set_weather_sink([this](const cosmos::Weather& w) { on_weather(w); });
  shell_.set_command_handler([this](const mao_msg_OperatorCommand& c) { return on_operator(c); });
  shell_.set_state_hook([this](service::State, service::State to) {
    node_.set_enabled(to == service::State::kEnabled, service::node_now());
  });
  shell_.set_detail([this] { return detail(); });
  shell_.log().info("actuator: {} axes, {}, drive {} Hz, state {} Hz, command deadline {} s{}",
                    profile_.axis_count(), drive_->kind(), settings_.drive_rate_hz, settings_.state_rate_hz,
                    settings_.command_deadline_s, settings_.publish_elevation ? ", publishing elevation" : "");
  next_tick_ = std::chrono::steady_clock::now();
  tick();
}

std::string ActuatorService::detail() const {
  std::ostringstream s;
  s << node_.detail(service::now_ns());
  if (const auto faults = fault_feed_.detail(); !faults.empty()) {
    s << " " << faults;
    if (drive_->applies_faults()) s << " commands_lost=" << node_.commands_lost();
  }
  return s.str();
}

std::optional<service::CommandOutcome> ActuatorService::on_operator(const mao_msg_OperatorCommand& c) {
  const std::span<const double> values(c.values, std::min<std::size_t>(c.value_count, std::size(c.values)));
  node::Reply r;
  if (c.kind == mao_msg_CMD_CONFIRM_OFFSETS) {
    r = node_.confirm_offsets(std::string(c.issuer, strnlen(c.issuer, sizeof c.issuer)) + "#" + std::to_string(c.command_id),
                              values);
  } else if (c.kind == mao_msg_CMD_SET_DRY_RUN) {
    r = node_.set_dry_run(values);
  } else {
    return std::nullopt;
  }
  if (r.changed) shell_.publish_status();
  return service::CommandOutcome{r.ok, r.reason};
}

void ActuatorService::on_weather(const cosmos::Weather& w) {
  mao_msg_Weather s{};
  service::stamp(s, shell_.options().telescope_id, ++weather_sequence_, w.time_utc_ns);
  s.wind_m_per_s = w.wind_m_per_s;
  s.temperature_c = w.temperature_c;
  s.elevation_deg = w.elevation_deg;
  service::copy_name(s.source, std::string("cosmos"));
  service::write_counted(shell_, weather_writer_, s, "weather");
  if (!elevation_writer_) return;
  mao_msg_Elevation e{};
  service::stamp(e, shell_.options().telescope_id, ++elevation_sequence_, w.time_utc_ns);
  e.elevation_deg = w.elevation_deg;
  service::write_counted(shell_, *elevation_writer_, e, "elevation");
}

ActuatorService::~ActuatorService() {
  if (!latency_.empty()) {
    shell_.log().info("latency EPL sample -> command applied {}", stats::latency_text(latency_.summary(), "commands"));
  }
}

void ActuatorService::on_command(const mao_msg_SubreflectorCommand& c) {
  auto& counters = shell_.counters();
  ++counters.samples_in;
  const node::CommandInput in{{c.writer_incarnation, c.sequence_number, c.source_time_ns},
                              c.epl_sequence,
                              c.axis_count,
                              std::span<const double>(c.u_m)};
  switch (node_.on_command(in, service::node_now(), shell_.may_act())) {
    case node::CommandVerdict::kRefusedShape:
    case node::CommandVerdict::kRefusedGate:
      ++counters.rejected;
      return;
    case node::CommandVerdict::kIgnored:
    case node::CommandVerdict::kLost:
      return;
    case node::CommandVerdict::kApplied:
      break;
  }
  node_.state(state_);
  latency_.record(state_.command_applied_time_ns - c.source_time_ns);
  publish_state(state_.command_applied_time_ns);
}

void ActuatorService::tick() {
  const auto now = service::node_now();
  // COSMOS is talked to only by the one actuator that may be live: not while
  // this one listens for another at start, not in FAULT (a second instance),
  // not at shutdown.
  const service::State state = shell_.lifecycle().state();
  drive_->set_link(!shell_.listening() && state != service::State::kFault && state != service::State::kShutdown);
  if (node_.tick(now, enabled())) publish_state(now.host_ns);
  const auto steady = std::chrono::steady_clock::time_point(std::chrono::nanoseconds(now.steady_ns));
  next_tick_ += duration_cast<std::chrono::steady_clock::duration>(seconds_ns(1.0 / settings_.drive_rate_hz));
  if (next_tick_ < steady) next_tick_ = steady;  // fell behind: do not try to catch up in a burst
  timer_.expires_at(next_tick_);
  timer_.async_wait(shell_.guarded([this](const boost::system::error_code& ec) {
    if (!ec) tick();
  }));
}

void ActuatorService::publish_state(std::int64_t now) {
  node_.state(state_);
  mao_msg_SubreflectorState s{};
  service::stamp(s, shell_.options().telescope_id, ++state_sequence_, now);
  s.command_sequence = state_.command_sequence;
  s.epl_sequence = state_.epl_sequence;
  s.command_applied_time_ns = state_.command_applied_time_ns;
  s.axis_count = static_cast<std::uint16_t>(profile_.axis_count());
  for (Eigen::Index i = 0; i < state_.p_m.size(); ++i) {
    s.p_m[i] = state_.p_m(i);
    s.target_m[i] = state_.target_m(i);
  }
  s.holding = state_.holding;
  service::write_counted(shell_, state_writer_, s, "state");
}

}  // namespace mao::services
