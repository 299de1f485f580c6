#include "services/mao_controller/controller_service.hpp"

#include <cmath>
#include <limits>
#include <cstring>
#include <sstream>

#include "config/loader.hpp"
#include "dds_layer/clock.hpp"

namespace mao::services {

namespace {
using std::chrono::duration_cast;
using std::chrono::nanoseconds;

using service::seconds_ns;
}  // namespace

ControllerSettings validated(ControllerSettings s, const control::TelescopeProfile& p) {
  if (s.epl_deadline_s == 0.0) s.epl_deadline_s = 1.5 * p.sample_interval_s;
  if (!std::isfinite(s.epl_deadline_s) || s.epl_deadline_s <= 0.0) {
    throw std::invalid_argument("--epl-deadline " + std::to_string(s.epl_deadline_s) + ": must be > 0");
  }
  if (!std::isfinite(s.homology_max_age_s) || s.homology_max_age_s <= 0.0) {
    throw std::invalid_argument("--homology-max-age " + std::to_string(s.homology_max_age_s) +
                                ": must be > 0");
  }
  service::require_positive(s.actuator_state_max_age_s, "--actuator-state-max-age");
  const auto m = static_cast<int>(p.radiator_count());
  const auto n = static_cast<int>(p.axis_count());
  if (s.min_radiators == 0) s.min_radiators = static_cast<int>(control::default_min_radiators(m, n));
  if (s.min_radiators < n || s.min_radiators > m) {
    throw std::invalid_argument("--min-radiators " + std::to_string(s.min_radiators) + ": must be " +
                                std::to_string(n) + ".." + std::to_string(m) +
                                " (at least the axis count, at most the radiator count of profile " + p.name + ")");
  }
  return s;
}

ControllerService::ControllerService(service::ServiceShell& shell, control::TelescopeProfile profile,
                                     ControllerSettings settings)
    : shell_(shell),
      profile_(std::move(profile)),
      settings_(validated(settings, profile_)),
      metres_per_unit_(config::metres_per_unit(profile_.length_unit)),
      core_(profile_.awpi_config()),
      y_(Eigen::VectorXd::Zero(profile_.radiator_count())),
      used_(Eigen::Matrix<bool, Eigen::Dynamic, 1>::Constant(profile_.radiator_count(), true)),
      g_(Eigen::VectorXd::Zero(profile_.radiator_count())),
      g_plus_offset_(Eigen::VectorXd::Zero(profile_.radiator_count())),
      epl_offset_(Eigen::VectorXd::Zero(profile_.radiator_count())),
      offset_in_effect_(Eigen::VectorXd::Zero(profile_.radiator_count())),
      min_radiators_(settings_.min_radiators),
      epl_gate_("EPL sample", "epl",
                {.max_future_s = shell.options().max_clock_skew_s,
                 .max_age_s = settings_.epl_deadline_s + shell.options().max_clock_skew_s,
                 .writer_silence_s = settings_.epl_deadline_s},
                shell.log()),
      homology_gate_("homology correction", "homology",
                     {.max_future_s = shell.options().max_clock_skew_s,
                      .max_age_s = std::numeric_limits<double>::infinity(),
                      .writer_silence_s = std::min(settings_.homology_max_age_s, 2.0)},
                     shell.log()),
      state_gate_("actuator state", "state",
                  {.max_future_s = shell.options().max_clock_skew_s,
                   .max_age_s = settings_.actuator_state_max_age_s + shell.options().max_clock_skew_s,
                   .writer_silence_s = settings_.actuator_state_max_age_s},
                  shell.log()),
      actuator_target_(Eigen::VectorXd::Zero(profile_.axis_count())),
      epl_reader_(shell.dds(),
                  {.sample = [this](const mao_msg_EplMeasurement& epl) { handle(epl); },
                   .deadline_missed =
                       [this](std::uint32_t total) {
                         shell_.counters().deadline_misses = total;
                         hold_for("EPL deadline missed (DDS)");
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
      watchdog_timer_(shell.io()),
      fault_feed_(shell, profile_, service::FaultFeed::Use::kObserve, "controller") {
  if (shell_.lifecycle().state() != service::State::kEnabled) core_.hold();
  last_epl_arrival_ = std::chrono::steady_clock::now();
  shell_.set_state_hook([this](service::State, service::State to) {
    if (to == service::State::kEnabled) {
      last_epl_arrival_ = std::chrono::steady_clock::now();
      align_pending_ = true;
      core_.release();
    } else {
      core_.hold();
    }
  });
  shell_.set_command_handler([this](const mao_msg_OperatorCommand& c) { return on_command(c); });
  shell_.set_detail([this] { return detail(); });
  shell_.log().info("controller: profile {} ({}), m = {}, n = {}, EPL deadline {} s, homology max age {} s, "
                    "at least {} valid radiators, clock skew bound {} s, {} scheduled EPL offsets{}",
                    profile_.name, profile_.source, profile_.radiator_count(), profile_.axis_count(),
                    settings_.epl_deadline_s, settings_.homology_max_age_s, min_radiators_,
                    shell.options().max_clock_skew_s, settings_.offset_schedule.size(),
                    settings_.dry_run ? ", DRY RUN" : "");
  watchdog();
}

std::string ControllerService::detail() const {
  std::ostringstream s;
  s << "mode=" << (settings_.dry_run ? "dry-run" : "closed-loop") << " holding=" << core_.holding();
  if (!hold_reason_.empty()) s << " hold=\"" << hold_reason_ << "\"";
  if (!core_.radiators_used().all()) {
    s << " radiators_used=";
    for (Eigen::Index i = 0; i < core_.radiators_used().size(); ++i) s << (core_.radiators_used()(i) ? '1' : '0');
  }
  s << " k_i=" << core_.gains().integral.transpose() << " k_p=" << core_.gains().proportional.transpose()
    << " k_a=" << core_.gains().anti_windup.transpose();
  for (const auto* gate : {&epl_gate_, &homology_gate_, &state_gate_}) {
    if (const auto d = gate->detail(); !d.empty()) s << " " << d;
  }
  const auto now = service::now_ns();
  if (epl_gate_.second_writer_live(1.0, now)) {
    s << " second_epl_writer=\"" << epl_gate_.last_refusal() << "\"";
  }
  if (state_gate_.second_writer_live(1.0, now)) s << " second_actuator=live";
  if (const auto faults = fault_feed_.detail(); !faults.empty()) s << " " << faults;
  return s.str();
}

ControllerService::~ControllerService() {
  if (received_.empty()) return;
  shell_.log().info("latency EPL sample -> received {}", stats::latency_text(received_.summary(), "samples"));
  if (!commanded_.empty()) {
    shell_.log().info("latency EPL sample -> command written {}", stats::latency_text(commanded_.summary(), "commands"));
  }
}

void ControllerService::hold_for(const std::string& why) {
  if (hold_reason_.empty()) hold_reason_ = why;
  core_.hold();
}

void ControllerService::watchdog() {
  const auto now = std::chrono::steady_clock::now();
  const auto deadline = std::chrono::duration_cast<std::chrono::steady_clock::duration>(seconds_ns(settings_.epl_deadline_s));
  const bool watching = shell_.lifecycle().state() == service::State::kEnabled && !shell_.counters().input_late;
  if (watching && now - last_epl_arrival_ > deadline) {
    core_.hold();
    std::ostringstream why;
    why << "EPL samples late: none accepted for "
        << std::lround(std::chrono::duration<double>(now - last_epl_arrival_).count() * 1e3) << " ms (deadline "
        << std::lround(settings_.epl_deadline_s * 1e3) << " ms), integrator frozen, command held";
    if (!epl_gate_.last_refusal().empty() && epl_gate_.gate().refused() != refused_at_last_accept_) {
      why << "; last " << epl_gate_.last_refusal();
    }
    shell_.set_input_late(true, why.str());
  }
  // Wakes when the latest sample's deadline runs out (plus 0.1 ms), so a
  // silence is seen right at the deadline while the timer fires about once
  // per deadline, not once per check interval; when already late or not
  // enabled, a coarse deadline / 3 (capped at 50 ms).
  auto next = now + std::min(deadline / 3, std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                               std::chrono::milliseconds(50)));
  if (watching) {
    const auto expiry = last_epl_arrival_ + deadline + std::chrono::microseconds(100);
    if (expiry > now) next = expiry;
  }
  watchdog_timer_.expires_at(next);
  watchdog_timer_.async_wait(shell_.guarded([this](const boost::system::error_code& ec) {
    if (!ec) watchdog();
  }));
}

void ControllerService::on_homology(const mao_msg_HomologyCorrection& h) {
  if (!safety::accepted(homology_gate_.admit(h, service::now_ns()))) {
    ++shell_.counters().rejected;
    return;
  }
  if (h.radiator_count != profile_.radiator_count()) {
    ++shell_.counters().rejected;
    shell_.log().warn("homology correction with {} radiators refused (profile has {})", h.radiator_count,
                      profile_.radiator_count());
    return;
  }
  for (Eigen::Index i = 0; i < g_.size(); ++i) {
    if (!std::isfinite(h.g_m[i])) {
      ++shell_.counters().rejected;
      shell_.log().warn("homology correction with a non-finite value refused");
      return;
    }
  }
  for (Eigen::Index i = 0; i < g_.size(); ++i) g_(i) = h.g_m[i] / metres_per_unit_;
  homology_time_ns_ = h.source_time_ns;
  have_homology_ = true;
}

void ControllerService::on_state(const mao_msg_SubreflectorState& st) {
  const auto now = service::now_ns();
  const bool had = state_gate_.gate().have_writer();
  const auto verdict = state_gate_.admit(st, now);
  if (!safety::accepted(verdict)) return;  // counted in the gate's detail
  if (verdict == safety::Verdict::kNewWriter && had) {
    shell_.log().warn("a new actuator incarnation: the next command starts from its target");
    align_pending_ = true;
  }
  if (st.axis_count != profile_.axis_count()) {
    shell_.log().warn("actuator state with {} axes ignored (profile has {})", st.axis_count, profile_.axis_count());
    return;
  }
  // A target that is not finite: the drive does not know where it is (COSMOS
  // offsets unknown); nothing to start from until it does.
  actuator_target_known_ = true;
  for (Eigen::Index i = 0; i < actuator_target_.size(); ++i) actuator_target_known_ &= std::isfinite(st.target_m[i]) != 0;
  if (actuator_target_known_) {
    for (Eigen::Index i = 0; i < actuator_target_.size(); ++i) actuator_target_(i) = st.target_m[i] / metres_per_unit_;
  }
  actuator_state_ns_ = now;
}

std::string ControllerService::invalid_radiators() const {
  std::string invalid;
  for (Eigen::Index i = 0; i < used_.size(); ++i) {
    if (used_(i)) continue;
    if (!invalid.empty()) invalid += ',';
    invalid += profile_.radiator_names[static_cast<std::size_t>(i)];
  }
  return invalid;
}

bool ControllerService::align_to_actuator() {
  if (!align_pending_) return true;
  const double age_s = static_cast<double>(service::now_ns() - actuator_state_ns_) * 1e-9;
  if (actuator_state_ns_ == 0) {
    hold_for("no actuator state yet: the first command must start from the drive's target");
    return false;
  }
  if (age_s > settings_.actuator_state_max_age_s) {
    hold_for("actuator state stale (" + std::to_string(age_s) + " s): the first command must start from the drive's target");
    return false;
  }
  if (!actuator_target_known_) {
    hold_for("the actuator does not know its target (e.g. COSMOS offsets unknown): nothing to start from");
    return false;
  }
  core_.track(actuator_target_);
  align_pending_ = false;
  std::ostringstream s;
  s << "starting from the actuator's target [" << (actuator_target_ * metres_per_unit_).transpose() << "] m";
  shell_.log().info("{}", s.str());
  return true;
}

void ControllerService::handle(const mao_msg_EplMeasurement& epl) {
  received_.record(service::now_ns() - epl.source_time_ns);
  auto& counters = shell_.counters();
  ++counters.samples_in;
  const Eigen::Index m = profile_.radiator_count();
  if (epl.radiator_count != m) {
    ++counters.rejected;
    shell_.log().warn("EPL sample {} with {} radiators refused (profile has {})", epl.sequence_number,
                      epl.radiator_count, m);
    return;
  }
  // Freshness against this host's clock, order within one writer
  // incarnation, one writer: a refused sample changes nothing (README, "Safety").
  const auto verdict = epl_gate_.admit(epl, service::now_ns());
  if (!safety::accepted(verdict)) {
    ++counters.rejected;
    return;
  }
  if (verdict == safety::Verdict::kNewWriter) previous_epl_time_ns_ = 0;  // no interval across writers
  refused_at_last_accept_ = epl_gate_.gate().refused();
  last_epl_arrival_ = std::chrono::steady_clock::now();
  if (counters.input_late) shell_.set_input_late(false, "");

  hold_reason_.clear();
  // An invalid radiator is left out of the estimate (M^+ of the valid rows)
  // as long as the valid ones still determine every axis; else hold.
  for (Eigen::Index i = 0; i < m; ++i) {
    used_(i) = epl.valid[i] != 0 && std::isfinite(epl.epl_m[i]);
    y_(i) = used_(i) ? epl.epl_m[i] / metres_per_unit_ : 0.0;
  }
  if (!core_.use_radiators(used_)) {
    hold_for("invalid radiators " + invalid_radiators() + " leave an axis undetermined");
  } else if (used_.count() < min_radiators_) {
    hold_for(std::to_string(used_.count()) + " valid radiators, fewer than --min-radiators " +
             std::to_string(min_radiators_) + " (invalid: " + invalid_radiators() + ")");
  }
  if (!have_homology_) {
    hold_for("no homology correction yet");
  } else if (std::abs(static_cast<double>(epl.source_time_ns - homology_time_ns_)) * 1e-9 >
             settings_.homology_max_age_s) {
    hold_for("homology correction stale");
  }
  // ENABLED, and no other controller instance is live (README, "Safety").
  const bool enabled = shell_.may_act();
  // Closed loop starts bumplessly from where the drive is (dry run sends no
  // command, so it waits until dry run ends).
  // The drive's state stopped coming (a partition of its host, a stopped
  // actuator): commands may not reach it, so do not integrate on them; hold
  // (align_to_actuator says why) until a fresh state, then start from its target.
  if (enabled && !align_pending_ && !settings_.dry_run && actuator_state_ns_ != 0 &&
      static_cast<double>(service::now_ns() - actuator_state_ns_) * 1e-9 > settings_.actuator_state_max_age_s) {
    shell_.log().warn("actuator state older than {} s: holding until it is fresh, then starting from its target",
                      settings_.actuator_state_max_age_s);
    align_pending_ = true;
  }
  if (enabled && hold_reason_.empty() && !settings_.dry_run) align_to_actuator();
  if (enabled && hold_reason_.empty()) {
    core_.release();
  } else {
    core_.hold();
  }
  const double h =
      previous_epl_time_ns_ == 0 ? 0.0 : static_cast<double>(epl.source_time_ns - previous_epl_time_ns_) * 1e-9;
  previous_epl_time_ns_ = epl.source_time_ns;
  offset_in_effect_ = epl_offset_;
  if (const auto* scheduled = settings_.offset_schedule.at(epl.source_time_ns)) offset_in_effect_ += *scheduled;
  g_plus_offset_ = g_ + offset_in_effect_;
  const auto& r = core_.step(y_, g_plus_offset_, h);
  if (r.status == control::StepStatus::kRejectedInput || r.status == control::StepStatus::kRejectedInterval) {
    ++counters.rejected;
    shell_.log().warn("EPL sample {} refused by the controller core: {}", epl.sequence_number,
                      control::to_string(r.status));
    return;
  }
  mao_msg_ControllerMode mode = mao_msg_MODE_STANDBY;
  const auto state = shell_.lifecycle().state();
  if (state == service::State::kFault) {
    mode = mao_msg_MODE_FAULT;
  } else if (enabled) {
    mode = r.status == control::StepStatus::kHeld ? mao_msg_MODE_HOLD
                                                   : (settings_.dry_run ? mao_msg_MODE_DRY_RUN : mao_msg_MODE_CLOSED_LOOP);
  }
  publish(epl, r, mode);
}

void ControllerService::publish(const mao_msg_EplMeasurement& epl, const control::AwpiStepResult& r,
                                mao_msg_ControllerMode mode) {
  const Eigen::Index m = profile_.radiator_count();
  const Eigen::Index n = profile_.axis_count();
  const double k = metres_per_unit_;
  if (mode == mao_msg_MODE_CLOSED_LOOP) {
    mao_msg_SubreflectorCommand c{};
    std::memcpy(c.telescope_id, epl.telescope_id, sizeof c.telescope_id);
    c.sequence_number = ++command_sequence_;
    c.writer_incarnation = dds_layer::process_incarnation();
    c.source_time_ns = epl.source_time_ns;
    c.epl_sequence = epl.sequence_number;
    c.axis_count = static_cast<std::uint16_t>(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      c.u_m[i] = r.u(i) * k;
      c.u_tilde_m[i] = r.u_tilde(i) * k;
      c.saturated[i] = r.saturation(i) > 0   ? mao_msg_SATURATION_UPPER
                       : r.saturation(i) < 0 ? mao_msg_SATURATION_LOWER
                                             : mao_msg_SATURATION_NONE;
    }
    if (command_writer_.write(c) < 0) {
      shell_.log().warn("command write failed");
    } else {
      ++shell_.counters().samples_out;
      commanded_.record(service::now_ns() - epl.source_time_ns);
    }
  }
  mao_msg_ControllerTelemetry t{};
  std::memcpy(t.telescope_id, epl.telescope_id, sizeof t.telescope_id);
  t.sequence_number = ++telemetry_sequence_;
  t.writer_incarnation = dds_layer::process_incarnation();
  t.source_time_ns = epl.source_time_ns;
  t.epl_sequence = epl.sequence_number;
  t.mode = mode;
  t.interval_s = r.interval_s;
  t.radiator_count = static_cast<std::uint16_t>(m);
  t.axis_count = static_cast<std::uint16_t>(n);
  for (Eigen::Index i = 0; i < m; ++i) {
    t.q_hat_m[i] = r.q_hat(i) * k;
    t.g_m[i] = g_(i) * k;
    t.epl_offset_m[i] = offset_in_effect_(i) * k;
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    t.xi_hat_m[i] = r.xi_hat(i) * k;
    t.v_m_times_s[i] = r.v(i) * k;
    t.u_tilde_m[i] = r.u_tilde(i) * k;
    t.u_m[i] = r.u(i) * k;
  }
  if (telemetry_writer_.write(t) < 0) shell_.log().warn("telemetry write failed");
}

std::optional<service::CommandOutcome> ControllerService::on_command(const mao_msg_OperatorCommand& cmd) {
  const Eigen::Index m = profile_.radiator_count();
  const Eigen::Index n = profile_.axis_count();
  switch (cmd.kind) {
    case mao_msg_CMD_SET_GAINS: {
      if (cmd.value_count != 2 * n && cmd.value_count != 3 * n) {
        return service::CommandOutcome{false, "set gains needs " + std::to_string(2 * n) +
                                                  " values (k_i per axis, then k_p per axis; k_a kept) or " +
                                                  std::to_string(3 * n) + " (then k_a per axis), got " +
                                                  std::to_string(cmd.value_count)};
      }
      control::AwpiGains gains;
      gains.integral = Eigen::Map<const Eigen::VectorXd>(cmd.values, n);
      gains.proportional = Eigen::Map<const Eigen::VectorXd>(cmd.values + n, n);
      // k_a is kept unless given: a profile's anti_windup_gain is not undone
      // by a change of k_i or k_p.
      gains.anti_windup = cmd.value_count == 3 * n ? Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(cmd.values + 2 * n, n))
                                                   : core_.gains().anti_windup;
      try {
        core_.set_gains(gains);
      } catch (const std::invalid_argument& e) {
        return service::CommandOutcome{false, e.what()};
      }
      std::ostringstream s;
      s << "gains set (bumpless): k_i = [" << gains.integral.transpose() << "], k_p = ["
        << gains.proportional.transpose() << "], k_a = [" << core_.gains().anti_windup.transpose() << "]";
      return service::CommandOutcome{true, s.str()};
    }
    case mao_msg_CMD_SET_EPL_OFFSET: {
      if (cmd.value_count != m) {
        return service::CommandOutcome{false, "EPL offset needs " + std::to_string(m) +
                                                  " values (one per radiator, m), got " +
                                                  std::to_string(cmd.value_count)};
      }
      for (Eigen::Index i = 0; i < m; ++i) {
        if (!std::isfinite(cmd.values[i])) {
          return service::CommandOutcome{false, "EPL offset entry " + std::to_string(i) + " is not finite"};
        }
      }
      for (Eigen::Index i = 0; i < m; ++i) epl_offset_(i) = cmd.values[i] / metres_per_unit_;
      return service::CommandOutcome{true, "EPL offset set"};
    }
    case mao_msg_CMD_SET_DRY_RUN: {
      if (cmd.value_count != 1 || (cmd.values[0] != 0.0 && cmd.values[0] != 1.0)) {
        return service::CommandOutcome{false, "dry run needs one value, 1 (on) or 0 (off)"};
      }
      if (settings_.dry_run && cmd.values[0] == 0.0) align_pending_ = true;  // commands resume from the drive
      settings_.dry_run = cmd.values[0] == 1.0;
      shell_.publish_status();
      return service::CommandOutcome{true, settings_.dry_run ? "dry run on: no commands sent" : "dry run off: closed loop"};
    }
    case mao_msg_CMD_RESET:
      if (shell_.lifecycle().state() == service::State::kEnabled && !settings_.dry_run) {
        return service::CommandOutcome{false, "reset refused while ENABLED in closed loop: disable first"};
      }
      core_.reset();
      core_.hold();
      return service::CommandOutcome{true, "integrator reset to zero"};
    default:
      return std::nullopt;
  }
}

}  // namespace mao::services
