#include "node/controller_node.hpp"

#include "node/axis_names.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace mao::node {

namespace {
std::int64_t to_ns(double s) noexcept { return static_cast<std::int64_t>(s * 1e9); }
}  // namespace

void require_positive(double value, const char* option) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw std::invalid_argument(std::string(option) + " " + std::to_string(value) + ": must be > 0");
  }
}

double resolved_takeover(double takeover_s, double heartbeat_s, const char* option) {
  if (takeover_s == 0.0) takeover_s = kTakeoverHeartbeats * heartbeat_s;
  require_positive(takeover_s, option);
  return takeover_s;
}

ControllerSettings validated(ControllerSettings s, const control::TelescopeProfile& p) {
  if (s.epl_deadline_s == 0.0) s.epl_deadline_s = 1.5 * p.sample_interval_s;
  if (!std::isfinite(s.epl_deadline_s) || s.epl_deadline_s <= 0.0) {
    throw std::invalid_argument("--epl-deadline " + std::to_string(s.epl_deadline_s) + ": must be > 0");
  }
  if (!std::isfinite(s.homology_max_age_s) || s.homology_max_age_s <= 0.0) {
    throw std::invalid_argument("--homology-max-age " + std::to_string(s.homology_max_age_s) +
                                ": must be > 0");
  }
  const double t = p.sample_interval_s;
  if (s.actuator_state_max_age_s == 0.0) s.actuator_state_max_age_s = kActuatorStatePeriods * t;
  if (!std::isfinite(s.actuator_state_max_age_s) || s.actuator_state_max_age_s < kActuatorStateMinPeriods * t ||
      s.actuator_state_max_age_s > kActuatorStateMaxPeriods * t) {
    throw std::invalid_argument("--actuator-state-max-age " + safety::shortest(s.actuator_state_max_age_s) +
                                ": must be " + safety::shortest(kActuatorStateMinPeriods * t) + ".." +
                                safety::shortest(kActuatorStateMaxPeriods * t) + " s (" +
                                safety::shortest(kActuatorStateMinPeriods) + " to " +
                                safety::shortest(kActuatorStateMaxPeriods) + " loop periods of " +
                                safety::shortest(t) + " s; 0: " + safety::shortest(kActuatorStatePeriods) +
                                " periods)");
  }
  require_positive(s.heartbeat_s, "--heartbeat");
  s.epl_takeover_s = resolved_takeover(s.epl_takeover_s, s.heartbeat_s, "--epl-takeover");
  s.state_takeover_s = resolved_takeover(s.state_takeover_s, s.heartbeat_s, "--state-takeover");
  s.homology_takeover_s = resolved_takeover(s.homology_takeover_s, s.heartbeat_s, "--homology-takeover");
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

std::string actuator_not_acting(const ActuatorStatusView& a) {
  if (!a.heard) return "actuator: no status from it yet (still listening before it enables)";
  if (a.lost) return "actuator LOST: its status stopped";
  if (!a.enabled) return "actuator " + a.state + (a.reason.empty() ? "" : " (" + a.reason + ")");
  if (a.dry_run) return "actuator in dry run: nothing reaches the drive";
  return {};
}

ControllerNode::ControllerNode(control::TelescopeProfile profile, ControllerSettings settings, double max_clock_skew_s,
                               double metres_per_unit, bool enabled, Instant now, safety::LogSink& log)
    : profile_(std::move(profile)),
      settings_(validated(std::move(settings), profile_)),
      metres_per_unit_(metres_per_unit),
      log_(log),
      core_(profile_.awpi_config()),
      y_(Eigen::VectorXd::Zero(profile_.radiator_count())),
      used_(Eigen::Matrix<bool, Eigen::Dynamic, 1>::Constant(profile_.radiator_count(), true)),
      g_(Eigen::VectorXd::Zero(profile_.radiator_count())),
      g_plus_offset_(Eigen::VectorXd::Zero(profile_.radiator_count())),
      epl_offset_(Eigen::VectorXd::Zero(profile_.radiator_count())),
      offset_in_effect_(Eigen::VectorXd::Zero(profile_.radiator_count())),
      last_epl_arrival_ns_(now.steady_ns),
      min_radiators_(settings_.min_radiators),
      epl_gate_("EPL sample", "epl",
                {.max_future_s = max_clock_skew_s,
                 .max_age_s = settings_.epl_deadline_s + max_clock_skew_s,
                 .takeover_s = settings_.epl_takeover_s},
                log),
      homology_gate_("homology correction", "homology",
                     {.max_future_s = max_clock_skew_s,
                      .max_age_s = std::numeric_limits<double>::infinity(),
                      .takeover_s = settings_.homology_takeover_s},
                     log),
      state_gate_("actuator state", "state",
                  {.max_future_s = max_clock_skew_s,
                   .max_age_s = settings_.actuator_state_max_age_s + max_clock_skew_s,
                   .takeover_s = settings_.state_takeover_s},
                  log),
      actuator_target_(Eigen::VectorXd::Zero(profile_.axis_count())) {
  if (!(metres_per_unit_ > 0.0) || !std::isfinite(metres_per_unit_)) {
    throw std::invalid_argument("controller node: metres per unit " + std::to_string(metres_per_unit_) +
                                ": must be finite and > 0");
  }
  const auto m = profile_.radiator_count();
  const auto n = profile_.axis_count();
  out_.q_hat_m = out_.g_m = out_.epl_offset_m = Eigen::VectorXd::Zero(m);
  out_.xi_hat_m = out_.v_m_times_s = out_.u_tilde_m = out_.u_m = Eigen::VectorXd::Zero(n);
  out_.saturation = Eigen::VectorXi::Zero(n);
  if (!enabled) core_.hold();
}

void ControllerNode::set_enabled(bool enabled, Instant now) {
  if (enabled) {
    last_epl_arrival_ns_ = now.steady_ns;
    align_pending_ = true;
    core_.release();
  } else {
    core_.hold();
  }
}

void ControllerNode::deadline_missed() { hold_for("EPL deadline missed (DDS)"); }

std::string ControllerNode::detail(std::int64_t now_host_ns) const {
  std::ostringstream s;
  // The axes and radiators by name first (never cut): what maoctl maps a
  // per-axis gain or a per-radiator offset by.
  s << names_entry(kAxesKey, profile_.axis_names) << " " << names_entry(kRadiatorsKey, profile_.radiator_names) << " ";
  s << "mode=" << (settings_.dry_run ? "dry-run" : "closed-loop")
    << " holding=" << (core_.holding() || held_for_actuator_);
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
  if (epl_gate_.second_writer_live(1.0, now_host_ns)) {
    s << " second_epl_writer=\"" << epl_gate_.last_refusal() << "\"";
  }
  if (state_gate_.second_writer_live(1.0, now_host_ns)) s << " second_actuator=live";
  return s.str();
}

void ControllerNode::hold_for(const std::string& why) {
  if (hold_reason_.empty()) hold_reason_ = why;
  core_.hold();
}

ControllerNode::Watch ControllerNode::watchdog(Instant now, bool enabled, bool input_late) {
  Watch w;
  const std::int64_t deadline = to_ns(settings_.epl_deadline_s);
  const bool watching = enabled && !input_late;
  const std::int64_t silent = now.steady_ns - last_epl_arrival_ns_;
  if (watching && silent > deadline) {
    core_.hold();
    std::ostringstream why;
    why << "EPL samples late: none accepted for " << std::lround(static_cast<double>(silent) * 1e-6)
        << " ms (deadline " << std::lround(settings_.epl_deadline_s * 1e3) << " ms), integrator frozen, command held";
    if (!epl_gate_.last_refusal().empty() && epl_gate_.gate().refused() != refused_at_last_accept_) {
      why << "; last " << epl_gate_.last_refusal();
    }
    w.late = why.str();
  }
  w.next_steady_ns = now.steady_ns + std::min<std::int64_t>(deadline / 3, 50'000'000);
  if (watching) {
    const std::int64_t expiry = last_epl_arrival_ns_ + deadline + 100'000;
    if (expiry > now.steady_ns) w.next_steady_ns = expiry;
  }
  return w;
}

bool ControllerNode::on_homology(const HomologyInput& h, Instant now) {
  if (!safety::accepted(homology_gate_.admit(h, now.host_ns))) return false;
  if (h.radiator_count != profile_.radiator_count()) {
    log_.warn("homology correction with " + std::to_string(h.radiator_count) + " radiators refused (profile has " +
              std::to_string(profile_.radiator_count()) + ")");
    return false;
  }
  for (Eigen::Index i = 0; i < g_.size(); ++i) {
    if (!std::isfinite(h.g_m[static_cast<std::size_t>(i)])) {
      log_.warn("homology correction with a non-finite value refused");
      return false;
    }
  }
  for (Eigen::Index i = 0; i < g_.size(); ++i) g_(i) = h.g_m[static_cast<std::size_t>(i)] / metres_per_unit_;
  homology_time_ns_ = h.source_time_ns;
  have_homology_ = true;
  return true;
}

void ControllerNode::on_actuator_state(const ActuatorStateInput& st, Instant now) {
  const bool had = state_gate_.gate().have_writer();
  const auto verdict = state_gate_.admit(st, now.host_ns);
  if (!safety::accepted(verdict)) return;  // counted in the gate's detail
  if (verdict == safety::Verdict::kNewWriter && had) {
    log_.warn("a new actuator incarnation: the next command starts from its target");
    align_pending_ = true;
  }
  if (st.axis_count != profile_.axis_count()) {
    log_.warn("actuator state with " + std::to_string(st.axis_count) + " axes ignored (profile has " +
              std::to_string(profile_.axis_count()) + ")");
    return;
  }
  // A target that is not finite: the drive does not know where it is (COSMOS
  // offsets unknown); nothing to start from until it does.
  actuator_target_known_ = true;
  for (Eigen::Index i = 0; i < actuator_target_.size(); ++i) {
    actuator_target_known_ &= std::isfinite(st.target_m[static_cast<std::size_t>(i)]) != 0;
  }
  if (actuator_target_known_) {
    for (Eigen::Index i = 0; i < actuator_target_.size(); ++i) {
      actuator_target_(i) = st.target_m[static_cast<std::size_t>(i)] / metres_per_unit_;
    }
  }
  actuator_state_ns_ = now.host_ns;
}

std::string ControllerNode::invalid_radiators() const {
  std::string invalid;
  for (Eigen::Index i = 0; i < used_.size(); ++i) {
    if (used_(i)) continue;
    if (!invalid.empty()) invalid += ',';
    invalid += profile_.radiator_names[static_cast<std::size_t>(i)];
  }
  return invalid;
}

std::string ControllerNode::actuator_trouble(const ControllerContext& ctx) const {
  if (actuator_state_ns_ == 0) return "no actuator state yet: the first command must start from the drive's target";
  const double age_s = seconds_between(ctx.now.host_ns, actuator_state_ns_);
  if (age_s > settings_.actuator_state_max_age_s) {
    return "actuator state stale (" + std::to_string(std::lround(age_s * 1e3)) + " ms old, bound " +
           std::to_string(std::lround(settings_.actuator_state_max_age_s * 1e3)) + " ms): its commands may not arrive";
  }
  if (!actuator_target_known_) {
    return "the actuator does not know its target (e.g. COSMOS offsets unknown): nothing to start from";
  }
  return ctx.actuator_not_acting;
}

void ControllerNode::align_to_actuator() {
  if (!align_pending_) return;
  core_.track(actuator_target_);
  align_pending_ = false;
  std::ostringstream s;
  s << "starting from the actuator's target [" << (actuator_target_ * metres_per_unit_).transpose() << "] m";
  log_.info(s.str());
}

const ControllerOutput& ControllerNode::on_epl(const EplInput& epl, const ControllerContext& ctx) {
  out_.accepted = out_.publish = false;
  out_.refused = true;
  out_.step = nullptr;
  const Eigen::Index m = profile_.radiator_count();
  if (epl.radiator_count != m) {
    log_.warn("EPL sample " + std::to_string(epl.sequence_number) + " with " + std::to_string(epl.radiator_count) +
              " radiators refused (profile has " + std::to_string(m) + ")");
    return out_;
  }
  // Freshness against this host's clock, order within one writer
  // incarnation, one writer: a refused sample changes nothing (README, "Safety").
  const auto verdict = epl_gate_.admit(epl, ctx.now.host_ns);
  if (!safety::accepted(verdict)) return out_;
  if (verdict == safety::Verdict::kNewWriter) previous_epl_time_ns_ = 0;  // no interval across writers
  refused_at_last_accept_ = epl_gate_.gate().refused();
  last_epl_arrival_ns_ = ctx.now.steady_ns;
  out_.accepted = true;

  hold_reason_.clear();
  // An invalid radiator is left out of the estimate (M^+ of the valid rows)
  // as long as the valid ones still determine every axis; else hold.
  for (Eigen::Index i = 0; i < m; ++i) {
    const auto k = static_cast<std::size_t>(i);
    used_(i) = epl.valid[k] && std::isfinite(epl.epl_m[k]);
    y_(i) = used_(i) ? epl.epl_m[k] / metres_per_unit_ : 0.0;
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
  const bool enabled = ctx.may_act;
  // Closed loop acts only while the actuator does (dry run sends no command,
  // so it waits until dry run ends): a drive whose state stopped (a partition
  // of its host, a stopped actuator), that is not ENABLED, in dry run or
  // LOST would not follow, and integrating against it winds up. Then hold
  // for the actuator: track its target (u = what the drive holds, nothing
  // integrated, no command) until it acts again, then start from its target.
  const bool was_held_for_actuator = held_for_actuator_;
  held_for_actuator_ = false;
  if (enabled && !settings_.dry_run) {
    if (const std::string why = actuator_trouble(ctx); !why.empty()) {
      align_pending_ = true;
      if (hold_reason_.empty()) {
        hold_reason_ = why;
        held_for_actuator_ = true;
        if (!was_held_for_actuator) log_.warn("holding for the actuator: " + why + "; resuming from its target once it acts");
      }
    } else if (hold_reason_.empty()) {
      align_to_actuator();
    }
  }
  if (enabled && hold_reason_.empty()) {
    core_.release();
  } else if (held_for_actuator_ && actuator_target_known_) {
    core_.release();
    core_.track(actuator_target_);
  } else {
    core_.hold();
  }
  const double h = previous_epl_time_ns_ == 0 ? 0.0 : seconds_between(epl.source_time_ns, previous_epl_time_ns_);
  previous_epl_time_ns_ = epl.source_time_ns;
  offset_in_effect_ = epl_offset_;
  if (const auto* scheduled = settings_.offset_schedule.at(epl.source_time_ns)) offset_in_effect_ += *scheduled;
  g_plus_offset_ = g_ + offset_in_effect_;
  const auto& r = core_.step(y_, g_plus_offset_, h);
  if (r.status == control::StepStatus::kRejectedInput || r.status == control::StepStatus::kRejectedInterval) {
    log_.warn("EPL sample " + std::to_string(epl.sequence_number) + " refused by the controller core: " +
              control::to_string(r.status));
    return out_;
  }
  ControllerMode mode = ControllerMode::kStandby;
  if (ctx.fault) {
    mode = ControllerMode::kFault;
  } else if (enabled) {
    mode = r.status == control::StepStatus::kHeld || held_for_actuator_
               ? ControllerMode::kHold
               : (settings_.dry_run ? ControllerMode::kDryRun : ControllerMode::kClosedLoop);
  }
  out_.refused = false;
  out_.publish = true;
  out_.mode = mode;
  out_.step = &r;
  fill(r);
  return out_;
}

void ControllerNode::fill(const control::AwpiStepResult& r) {
  const double k = metres_per_unit_;
  out_.interval_s = r.interval_s;
  out_.q_hat_m = r.q_hat * k;
  out_.g_m = g_ * k;
  out_.epl_offset_m = offset_in_effect_ * k;
  out_.xi_hat_m = r.xi_hat * k;
  out_.v_m_times_s = r.v * k;
  out_.u_tilde_m = r.u_tilde * k;
  out_.u_m = r.u * k;
  for (Eigen::Index i = 0; i < out_.saturation.size(); ++i) {
    out_.saturation(i) = r.saturation(i) > 0 ? 1 : r.saturation(i) < 0 ? -1 : 0;
  }
}

Reply ControllerNode::set_gains(std::span<const double> values) {
  const auto n = static_cast<std::size_t>(profile_.axis_count());
  if (values.size() != 2 * n && values.size() != 3 * n) {
    return Reply{false, "set gains needs " + std::to_string(2 * n) +
                            " values (k_i per axis, then k_p per axis; k_a kept) or " + std::to_string(3 * n) +
                            " (then k_a per axis), got " + std::to_string(values.size())};
  }
  const auto ni = static_cast<Eigen::Index>(n);
  control::AwpiGains gains;
  gains.integral = Eigen::Map<const Eigen::VectorXd>(values.data(), ni);
  gains.proportional = Eigen::Map<const Eigen::VectorXd>(values.data() + n, ni);
  // k_a is kept unless given: a profile's anti_windup_gain is not undone by a
  // change of k_i or k_p.
  gains.anti_windup = values.size() == 3 * n
                          ? Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(values.data() + 2 * n, ni))
                          : core_.gains().anti_windup;
  try {
    core_.set_gains(gains);
  } catch (const std::invalid_argument& e) {
    return Reply{false, e.what()};
  }
  // Per axis by name: "gains set (bumpless): Z k_i 1.57 k_p 0.316 k_a 3.16; X ...".
  std::ostringstream s;
  s << "gains set (bumpless):";
  for (Eigen::Index i = 0; i < ni; ++i) {
    s << (i == 0 ? " " : "; ") << profile_.axis_names[static_cast<std::size_t>(i)] << " k_i " << core_.gains().integral(i)
      << " k_p " << core_.gains().proportional(i) << " k_a " << core_.gains().anti_windup(i);
  }
  return Reply{true, s.str()};
}

Reply ControllerNode::set_epl_offset(std::span<const double> values) {
  const auto m = static_cast<std::size_t>(profile_.radiator_count());
  if (values.size() != m) {
    return Reply{false, "EPL offset needs " + std::to_string(m) + " values (one per radiator, m), got " +
                            std::to_string(values.size())};
  }
  for (std::size_t i = 0; i < m; ++i) {
    if (!std::isfinite(values[i])) return Reply{false, "EPL offset entry " + std::to_string(i) + " is not finite"};
  }
  for (std::size_t i = 0; i < m; ++i) epl_offset_(static_cast<Eigen::Index>(i)) = values[i] / metres_per_unit_;
  std::ostringstream s;
  s << "EPL offset set, m:";
  for (std::size_t i = 0; i < m; ++i) s << (i == 0 ? " " : ", ") << profile_.radiator_names[i] << " " << values[i];
  return Reply{true, s.str()};
}

Reply ControllerNode::set_dry_run(std::span<const double> values) {
  if (values.size() != 1 || (values[0] != 0.0 && values[0] != 1.0)) {
    return Reply{false, "dry run needs one value, 1 (on) or 0 (off)"};
  }
  if (settings_.dry_run && values[0] == 0.0) align_pending_ = true;  // commands resume from the drive
  settings_.dry_run = values[0] == 1.0;
  return Reply{true, settings_.dry_run ? "dry run on: no commands sent" : "dry run off: closed loop", true};
}

Reply ControllerNode::reset(bool enabled) {
  if (enabled && !settings_.dry_run) return Reply{false, "reset refused while ENABLED in closed loop: disable first"};
  core_.reset();
  core_.hold();
  return Reply{true, "integrator reset to zero"};
}

}  // namespace mao::node
