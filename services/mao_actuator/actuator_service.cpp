#include "services/mao_actuator/actuator_service.hpp"

#include <cmath>
#include <cstring>
#include <sstream>

#include "config/loader.hpp"
#include "stats/latency.hpp"
#include "dds_layer/clock.hpp"

namespace mao::services {

namespace {
using std::chrono::duration_cast;
using std::chrono::nanoseconds;
using service::seconds_ns;

// CONFIRM_OFFSETS values (metres, one per axis in the profile's order) in the
// profile unit, or why they are refused.
std::string offsets_from(const mao_msg_OperatorCommand& c, const control::TelescopeProfile& p, double metres_per_unit,
                         Eigen::VectorXd& offsets) {
  const Eigen::Index n = p.axis_count();
  std::string axes;
  for (const auto& a : p.axis_names) axes += (axes.empty() ? "" : ", ") + a;
  if (c.value_count != n) {
    return "expected " + std::to_string(n) + " values (the offsets in m, axes " + axes + "), got " +
           std::to_string(c.value_count);
  }
  offsets.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double v = c.values[i];
    const double travel_m = p.travel_limit(i) * metres_per_unit;
    if (!std::isfinite(v) || std::abs(v) > travel_m) {
      std::ostringstream why;
      why << "axis " << p.axis_names[static_cast<std::size_t>(i)] << " offset " << v << " m: "
          << (std::isfinite(v) ? "beyond the travel limit " : "not finite (travel limit ") << travel_m << " m"
          << (std::isfinite(v) ? "" : ")");
      return why.str();
    }
    offsets(i) = v / metres_per_unit;
  }
  return {};
}

}  // namespace

ActuatorSettings validated(ActuatorSettings s, const control::TelescopeProfile& p) {
  if (s.command_deadline_s == 0.0) s.command_deadline_s = 2.0 * p.sample_interval_s;
  service::require_positive(s.drive_rate_hz, "--drive-rate");
  service::require_positive(s.state_rate_hz, "--state-rate");
  service::require_positive(s.command_deadline_s, "--command-deadline");
  if (s.state_rate_hz > s.drive_rate_hz) {
    throw std::invalid_argument("--state-rate " + std::to_string(s.state_rate_hz) +
                                ": must not exceed --drive-rate " + std::to_string(s.drive_rate_hz));
  }
  return s;
}

ActuatorService::ActuatorService(service::ServiceShell& shell, const control::TelescopeProfile& profile,
                                 ActuatorSettings settings, std::unique_ptr<DriveBackend> drive)
    : shell_(shell),
      profile_(profile),
      settings_(validated(settings, profile)),
      metres_per_unit_(config::metres_per_unit(profile.length_unit)),
      drive_(std::move(drive)),
      limiter_(profile.travel_limit, profile.step_min, profile.step_max, profile.slew_limit_per_s),
      requested_(Eigen::VectorXd::Zero(profile.axis_count())),
      command_gate_("command", "command",
                    {.max_future_s = shell.options().max_clock_skew_s,
                     .max_age_s = settings_.command_deadline_s + shell.options().max_clock_skew_s,
                     .writer_silence_s = settings_.command_deadline_s},
                    shell.log()),
      command_reader_(shell.dds(),
                      {.sample = [this](const mao_msg_SubreflectorCommand& c) { on_command(c); },
                       .deadline_missed =
                           [this](std::uint32_t total) {
                             shell_.counters().deadline_misses = total;
                             hold("commands late: DDS deadline missed, holding position");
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
  ticks_per_state_ = std::max(1, static_cast<int>(std::lround(settings_.drive_rate_hz / settings_.state_rate_hz)));
  last_command_arrival_ = std::chrono::steady_clock::now();
  shell_.set_state_hook([this](service::State, service::State to) {
    if (to != service::State::kEnabled) hold(std::string("not ENABLED: holding position"));
    last_command_arrival_ = std::chrono::steady_clock::now();
  });
  shell_.set_detail([this] { return detail(); });
  shell_.log().info("actuator: {} axes, {}, drive {} Hz, state {} Hz, command deadline {} s{}",
                    profile_.axis_count(), drive_->kind(), settings_.drive_rate_hz, settings_.state_rate_hz,
                    settings_.command_deadline_s, settings_.publish_elevation ? ", publishing elevation" : "");
  last_tick_ = next_tick_ = std::chrono::steady_clock::now();
  tick();
}

std::string ActuatorService::detail() const {
  std::ostringstream s;
  // The status detail holds 511 characters: the drive's link state first
  // (holding is in the state topic too).
  const std::string drive = drive_->detail();
  const std::string gate = command_gate_.detail();
  const bool second = command_gate_.second_writer_live(1.0, service::now_ns());
  if (!drive.empty()) {
    s << drive << " holding=" << holding_ << " slew_clamped=" << limiter_.counts().slew_clamped;
  } else {
    const auto& c = limiter_.counts();
    s << "holding=" << holding_ << " travel_clamped=" << c.travel_clamped << " step_clamped=" << c.step_clamped
      << " slew_clamped=" << c.slew_clamped << " below_step_min=" << c.below_step_min << " backend=\"" << drive_->kind()
      << "\"";
  }
  if (!gate.empty()) s << " " << gate;
  if (second) s << " second_controller=live";
  if (const auto faults = fault_feed_.detail(); !faults.empty()) {
    s << " " << faults;
    if (drive_->applies_faults()) s << " commands_lost=" << commands_lost_;
  }
  return s.str();
}

void ActuatorService::hold(const std::string& why) {
  if (!holding_) shell_.log().warn("hold: {}", why);
  holding_ = true;
  limiter_.rebase(drive_->hold_point());
  drive_->set_target(limiter_.previous());
  if (shell_.lifecycle().state() == service::State::kEnabled) {
    command_trouble_ = why;
    refresh_input();
  }
}

void ActuatorService::refresh_input() {
  // The drive's trouble is the more urgent: commands cannot reach it.
  const std::string& why = !drive_trouble_.empty() ? drive_trouble_ : command_trouble_;
  shell_.set_input_late(!why.empty(), why, /*update_reason=*/true);  // e.g. commands late -> COSMOS down
}

std::optional<service::CommandOutcome> ActuatorService::on_operator(const mao_msg_OperatorCommand& c) {
  if (c.kind == mao_msg_CMD_CONFIRM_OFFSETS) {
    // A re-sent confirmation (same issuer and id) is done once: applied again
    // after the drive moved, it would re-base the steps on stale offsets.
    const std::string key = std::string(c.issuer, strnlen(c.issuer, sizeof c.issuer)) + "#" + std::to_string(c.command_id);
    if (key == last_confirm_key_) return service::CommandOutcome{true, "already done: " + last_confirm_reason_};
    Eigen::VectorXd offsets;
    std::string why = offsets_from(c, profile_, metres_per_unit_, offsets);
    if (why.empty()) why = drive_->confirm_offsets(offsets);
    if (!why.empty()) {
      shell_.log().warn("CONFIRM_OFFSETS refused: {}", why);
      return service::CommandOutcome{false, "CONFIRM_OFFSETS: " + why};
    }
    // Steps count from the confirmed offsets from now on.
    limiter_.rebase(drive_->hold_point());
    drive_->set_target(limiter_.previous());
    std::ostringstream what;
    what << "offsets confirmed by the operator: [" << (offsets * metres_per_unit_).transpose() << "] m";
    shell_.log().warn("{}", what.str());
    shell_.publish_status();
    last_confirm_key_ = key;
    last_confirm_reason_ = what.str();
    return service::CommandOutcome{true, what.str()};
  }
  if (c.kind != mao_msg_CMD_SET_DRY_RUN) return std::nullopt;
  if (c.value_count != 1 || (c.values[0] != 0.0 && c.values[0] != 1.0)) {
    return service::CommandOutcome{false, "SET_DRY_RUN: expected one value, 1 (dry run) or 0 (drive), got " +
                                              std::to_string(c.value_count) + " value(s)" +
                                              (c.value_count >= 1 ? " starting " + std::to_string(c.values[0]) : "")};
  }
  const bool on = c.values[0] == 1.0;
  if (!drive_->set_dry_run(on)) {
    return service::CommandOutcome{false, std::string("SET_DRY_RUN: the ") + drive_->kind() + " has no dry run"};
  }
  shell_.log().info("dry run {}", on ? "on: limits applied and counted, nothing sent" : "off");
  shell_.publish_status();
  return service::CommandOutcome{true, on ? "dry run on" : "dry run off"};
}

void ActuatorService::on_weather(const cosmos::Weather& w) {
  mao_msg_Weather s{};
  service::copy_name(s.telescope_id, shell_.options().telescope_id);
  s.sequence_number = ++weather_sequence_;
  s.writer_incarnation = dds_layer::process_incarnation();
  s.source_time_ns = w.time_utc_ns;
  s.wind_m_per_s = w.wind_m_per_s;
  s.temperature_c = w.temperature_c;
  s.elevation_deg = w.elevation_deg;
  service::copy_name(s.source, std::string("cosmos"));
  if (weather_writer_.write(s) < 0) {
    shell_.log().warn("weather write failed");
  } else {
    ++shell_.counters().samples_out;
  }
  if (!elevation_writer_) return;
  mao_msg_Elevation e{};
  service::copy_name(e.telescope_id, shell_.options().telescope_id);
  e.sequence_number = ++elevation_sequence_;
  e.writer_incarnation = dds_layer::process_incarnation();
  e.source_time_ns = w.time_utc_ns;
  e.elevation_deg = w.elevation_deg;
  if (elevation_writer_->write(e) < 0) {
    shell_.log().warn("elevation write failed");
  } else {
    ++shell_.counters().samples_out;
  }
}

ActuatorService::~ActuatorService() {
  if (!latency_.empty()) {
    shell_.log().info("latency EPL sample -> command applied {}", stats::latency_text(latency_.summary(), "commands"));
  }
}

void ActuatorService::on_command(const mao_msg_SubreflectorCommand& c) {
  auto& counters = shell_.counters();
  ++counters.samples_in;
  const Eigen::Index n = profile_.axis_count();
  bool ok = c.axis_count == n;
  for (Eigen::Index i = 0; ok && i < n; ++i) ok = std::isfinite(c.u_m[i]);
  if (!ok) {
    ++counters.rejected;
    shell_.log().warn("command {} refused: {} axes (expected {}) or a value not finite", c.sequence_number,
                      c.axis_count, n);
    return;
  }
  if (!safety::accepted(command_gate_.admit(c, service::now_ns()))) {
    ++counters.rejected;
    return;
  }
  // STANDBY / FAULT, still listening for other instances, or another
  // actuator instance is live: ignored (README, "Safety").
  if (!shell_.may_act()) return;
  // A command the (simulated) drive loses: received, but the drive keeps
  // following the previous target.
  if (drive_->loses_command()) {
    ++commands_lost_;
    last_command_arrival_ = std::chrono::steady_clock::now();
    return;
  }
  for (Eigen::Index i = 0; i < n; ++i) requested_(i) = c.u_m[i] / metres_per_unit_;
  // The drive followed the old target until now; the new one starts here.
  const auto now = std::chrono::steady_clock::now();
  drive_->advance(std::chrono::duration<double>(now - last_tick_).count());
  last_tick_ = now;
  if (holding_) {
    holding_ = false;
    limiter_.rebase(drive_->hold_point());
    command_trouble_.clear();
    refresh_input();
  }
  drive_->set_target(limiter_.apply(requested_, std::chrono::duration<double>(now - last_limited_).count()));
  last_limited_ = now;
  last_command_sequence_ = c.sequence_number;
  last_epl_sequence_ = c.epl_sequence;
  last_applied_ns_ = service::now_ns();
  latency_.record(last_applied_ns_ - c.source_time_ns);
  last_command_arrival_ = std::chrono::steady_clock::now();
  publish_state(last_applied_ns_);
}

void ActuatorService::tick() {
  const auto now = std::chrono::steady_clock::now();
  drive_->advance(std::chrono::duration<double>(now - last_tick_).count());
  last_tick_ = now;
  if (!holding_ && std::chrono::duration<double>(now - last_command_arrival_).count() > settings_.command_deadline_s) {
    std::ostringstream why;
    why << "commands late: none for "
        << std::lround(std::chrono::duration<double>(now - last_command_arrival_).count() * 1e3) << " ms (deadline "
        << std::lround(settings_.command_deadline_s * 1e3) << " ms), holding position";
    hold(why.str());
  }
  std::string trouble = drive_->trouble();
  if (trouble != drive_trouble_) {
    if (trouble.empty()) shell_.log().info("drive: recovered ({})", drive_trouble_);
    drive_trouble_ = std::move(trouble);
    refresh_input();
  }
  if (++tick_count_ >= ticks_per_state_) {
    tick_count_ = 0;
    publish_state(service::now_ns());
  }
  next_tick_ += duration_cast<std::chrono::steady_clock::duration>(seconds_ns(1.0 / settings_.drive_rate_hz));
  if (next_tick_ < now) next_tick_ = now;  // fell behind: do not try to catch up in a burst
  timer_.expires_at(next_tick_);
  timer_.async_wait(shell_.guarded([this](const boost::system::error_code& ec) {
    if (!ec) tick();
  }));
}

void ActuatorService::publish_state(std::int64_t now) {
  mao_msg_SubreflectorState s{};
  service::copy_name(s.telescope_id, shell_.options().telescope_id);
  s.sequence_number = ++state_sequence_;
  s.writer_incarnation = dds_layer::process_incarnation();
  s.source_time_ns = now;
  s.command_sequence = last_command_sequence_;
  s.epl_sequence = last_epl_sequence_;
  s.command_applied_time_ns = last_applied_ns_;
  s.axis_count = static_cast<std::uint16_t>(profile_.axis_count());
  // Both modelled / as followed: see the IDL and DriveBackend (COSMOS has no read-back).
  const auto& p = drive_->position();
  const auto& t = drive_->target();
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    s.p_m[i] = p(i) * metres_per_unit_;
    s.target_m[i] = t(i) * metres_per_unit_;
  }
  s.holding = holding_;
  if (state_writer_.write(s) < 0) {
    shell_.log().warn("state write failed");
  } else {
    ++shell_.counters().samples_out;
  }
}

}  // namespace mao::services
