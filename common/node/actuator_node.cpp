#include "node/actuator_node.hpp"

#include "node/axis_names.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace mao::node {

namespace {
double seconds(std::int64_t ns) noexcept { return static_cast<double>(ns) * 1e-9; }
// A confirmation exactly one step_max from the held offsets is within it:
// far below COSMOS's 0.1 um resolution, above the rounding of mm <-> unit.
constexpr double kStepToleranceMm = 1e-6;
}  // namespace

ActuatorSettings validated(ActuatorSettings s, const control::TelescopeProfile& p) {
  if (s.command_deadline_s == 0.0) s.command_deadline_s = 2.0 * p.sample_interval_s;
  require_positive(s.drive_rate_hz, "--drive-rate");
  require_positive(s.state_rate_hz, "--state-rate");
  require_positive(s.command_deadline_s, "--command-deadline");
  require_positive(s.heartbeat_s, "--heartbeat");
  s.command_takeover_s = resolved_takeover(s.command_takeover_s, s.heartbeat_s, "--command-takeover");
  if (s.state_rate_hz > s.drive_rate_hz) {
    throw std::invalid_argument("--state-rate " + std::to_string(s.state_rate_hz) +
                                ": must not exceed --drive-rate " + std::to_string(s.drive_rate_hz));
  }
  return s;
}

ActuatorNode::ActuatorNode(const control::TelescopeProfile& profile, ActuatorSettings settings,
                           double max_clock_skew_s, double metres_per_unit, DriveBackend& drive, Instant now,
                           safety::LogSink& log, InputReport report)
    : profile_(profile),
      settings_(validated(settings, profile)),
      metres_per_unit_(metres_per_unit),
      drive_(drive),
      log_(log),
      report_(std::move(report)),
      limiter_(profile.travel_limit, profile.step_min, profile.step_max, profile.slew_limit_per_s),
      requested_(Eigen::VectorXd::Zero(profile.axis_count())),
      command_gate_("command", "command",
                    {.max_future_s = max_clock_skew_s,
                     .max_age_s = settings_.command_deadline_s + max_clock_skew_s,
                     .takeover_s = settings_.command_takeover_s},
                    log),
      last_command_arrival_ns_(now.steady_ns),
      last_tick_ns_(now.steady_ns) {
  if (!(metres_per_unit_ > 0.0) || !std::isfinite(metres_per_unit_)) {
    throw std::invalid_argument("actuator node: metres per unit " + std::to_string(metres_per_unit_) +
                                ": must be finite and > 0");
  }
  ticks_per_state_ = std::max(1, static_cast<int>(std::lround(settings_.drive_rate_hz / settings_.state_rate_hz)));
}

std::string ActuatorNode::detail(std::int64_t now_host_ns) const {
  std::ostringstream s;
  // The status detail holds 511 characters: the drive's link state first
  // (holding is in the state topic too).
  const std::string drive = drive_.detail();
  const std::string gate = command_gate_.detail();
  const bool second = command_gate_.second_writer_live(1.0, now_host_ns);
  // The axes by name first (never cut): what maoctl maps a per-axis value by.
  s << names_entry(kAxesKey, profile_.axis_names) << " " << values_entry(kStepMaxKey, Eigen::VectorXd(profile_.step_max * metres_per_unit_))
    << " ";
  if (!drive.empty()) {
    s << drive << " holding=" << holding_ << " slew_clamped=" << limiter_.counts().slew_clamped;
  } else {
    const auto& c = limiter_.counts();
    s << "holding=" << holding_ << " travel_clamped=" << c.travel_clamped << " step_clamped=" << c.step_clamped
      << " slew_clamped=" << c.slew_clamped << " below_step_min=" << c.below_step_min << " backend=\"" << drive_.kind()
      << "\"";
  }
  if (!gate.empty()) s << " " << gate;
  if (second) s << " second_controller=live";
  return s.str();
}

void ActuatorNode::hold(const std::string& why, bool enabled) {
  if (!holding_) log_.warn("hold: " + why);
  holding_ = true;
  limiter_.rebase(drive_.hold_point());
  drive_.set_target(limiter_.previous());
  if (enabled) {
    command_trouble_ = why;
    refresh_input();
  }
}

void ActuatorNode::set_enabled(bool enabled, Instant now) {
  if (!enabled) hold("not ENABLED: holding position", false);
  last_command_arrival_ns_ = now.steady_ns;
}

void ActuatorNode::refresh_input() {
  // The drive's trouble is the more urgent: commands cannot reach it.
  if (report_) report_(!drive_trouble_.empty() ? drive_trouble_ : command_trouble_);
}

Reply ActuatorNode::confirm_offsets(const std::string& key, std::span<const double> values) {
  // A re-sent confirmation (same issuer and id) is done once: applied again
  // after the drive moved, it would re-base the steps on stale offsets. Its
  // issuer sent it once, and it was done: the same answer.
  if (key == last_confirm_key_) return Reply{true, last_confirm_reason_};
  const Eigen::Index n = profile_.axis_count();
  const auto axis = [this](Eigen::Index i) { return profile_.axis_names[static_cast<std::size_t>(i)]; };
  std::string why;
  // values: the offsets in m in profile order, then optionally the force flag.
  const auto count = static_cast<Eigen::Index>(values.size());
  const bool flagged = count == n + 1;
  if (count != n && !flagged) {
    std::string axes;
    for (const auto& a : profile_.axis_names) axes += (axes.empty() ? "" : ", ") + a;
    why = "expected " + std::to_string(n) + " values (the offsets in m, axes " + axes +
          "), then optionally 1 (force), got " + std::to_string(values.size());
  } else if (flagged && values[static_cast<std::size_t>(n)] != 0.0 && values[static_cast<std::size_t>(n)] != 1.0) {
    why = "the force flag after the offsets must be 0 or 1, got " + std::to_string(values[static_cast<std::size_t>(n)]);
  }
  const bool force = flagged && why.empty() && values[static_cast<std::size_t>(n)] == 1.0;
  Eigen::VectorXd offsets = Eigen::VectorXd::Zero(n);
  for (Eigen::Index i = 0; why.empty() && i < n; ++i) {
    const double v = values[static_cast<std::size_t>(i)];
    const double travel_m = profile_.travel_limit(i) * metres_per_unit_;
    if (!std::isfinite(v) || std::abs(v) > travel_m) {
      std::ostringstream s;
      s << "axis " << axis(i) << " offset " << v << " m: "
        << (std::isfinite(v) ? "beyond the travel limit " : "not finite (travel limit ") << travel_m << " m"
        << (std::isfinite(v) ? "" : ")");
      why = s.str();
    }
    offsets(i) = v / metres_per_unit_;
  }
  // Against the offsets the drive holds by its own record (COSMOS: the last
  // confirmed, as in its state file; NaN: unknown, nothing to compare): a
  // confirmation beyond step_max on an axis would make the next step that
  // large at the drive, so it needs the force flag (maoctl --force).
  const Eigen::VectorXd held = drive_.target();
  if (why.empty() && !force && held.size() == n && held.allFinite()) {
    std::ostringstream s;
    s << std::fixed << std::setprecision(4);
    for (Eigen::Index i = 0; i < n; ++i) {
      const double diff_mm = (offsets(i) - held(i)) * metres_per_unit_ * 1e3;
      const double step_max_mm = profile_.step_max(i) * metres_per_unit_ * 1e3;
      if (std::abs(diff_mm) > step_max_mm + kStepToleranceMm) {
        s << (s.tellp() == 0 ? "" : ", ") << axis(i) << " " << std::showpos << diff_mm << std::noshowpos
          << " mm (max " << step_max_mm << ")";
      }
    }
    if (s.tellp() != 0) why = "beyond step_max from the held offsets: " + s.str() + "; needs force";
  }
  if (why.empty()) why = drive_.confirm_offsets(offsets);
  if (!why.empty()) {
    log_.warn("CONFIRM_OFFSETS refused: " + why);
    return Reply{false, "CONFIRM_OFFSETS: " + why};
  }
  // Steps count from the confirmed offsets from now on.
  limiter_.rebase(drive_.hold_point());
  drive_.set_target(limiter_.previous());
  // What the drive took (COSMOS quantises to 0.1 um), per axis in mm and m.
  const Eigen::VectorXd taken = drive_.target().allFinite() ? drive_.target() : offsets;
  std::ostringstream what;
  what << "offsets confirmed" << (force ? " (forced)" : "") << ":";
  for (Eigen::Index i = 0; i < n; ++i) {
    const double m = taken(i) * metres_per_unit_;
    what << (i == 0 ? " " : ", ") << axis(i) << " " << std::fixed << std::setprecision(4) << m * 1e3 << " mm"
         << std::defaultfloat << std::setprecision(6) << " (" << m << " m)";
  }
  log_.warn(what.str());
  last_confirm_key_ = key;
  last_confirm_reason_ = what.str();
  return Reply{true, what.str(), true};
}

Reply ActuatorNode::set_dry_run(std::span<const double> values) {
  if (values.size() != 1 || (values[0] != 0.0 && values[0] != 1.0)) {
    return Reply{false, "SET_DRY_RUN: expected one value, 1 (dry run) or 0 (drive), got " +
                            std::to_string(values.size()) + " value(s)" +
                            (!values.empty() ? " starting " + std::to_string(values[0]) : "")};
  }
  const bool on = values[0] == 1.0;
  if (!drive_.set_dry_run(on)) return Reply{false, std::string("SET_DRY_RUN: the ") + drive_.kind() + " has no dry run"};
  log_.info(std::string("dry run ") + (on ? "on: limits applied and counted, nothing sent" : "off"));
  return Reply{true, on ? "dry run on" : "dry run off", true};
}

CommandVerdict ActuatorNode::on_command(const CommandInput& c, Instant now, bool may_act) {
  const Eigen::Index n = profile_.axis_count();
  bool ok = c.axis_count == n;
  for (Eigen::Index i = 0; ok && i < n; ++i) ok = std::isfinite(c.u_m[static_cast<std::size_t>(i)]);
  if (!ok) {
    log_.warn("command " + std::to_string(c.sequence_number) + " refused: " + std::to_string(c.axis_count) +
              " axes (expected " + std::to_string(n) + ") or a value not finite");
    return CommandVerdict::kRefusedShape;
  }
  if (!safety::accepted(command_gate_.admit(c, now.host_ns))) return CommandVerdict::kRefusedGate;
  // STANDBY / FAULT, still listening for other instances, or another
  // actuator instance is live: ignored (README, "Safety").
  if (!may_act) return CommandVerdict::kIgnored;
  // A command the (simulated) drive loses: received, but the drive keeps
  // following the previous target.
  if (drive_.loses_command()) {
    ++commands_lost_;
    last_command_arrival_ns_ = now.steady_ns;
    return CommandVerdict::kLost;
  }
  for (Eigen::Index i = 0; i < n; ++i) requested_(i) = c.u_m[static_cast<std::size_t>(i)] / metres_per_unit_;
  // The drive followed the old target until now; the new one starts here.
  drive_.advance(seconds(now.steady_ns - last_tick_ns_));
  last_tick_ns_ = now.steady_ns;
  if (holding_) {
    holding_ = false;
    limiter_.rebase(drive_.hold_point());
    command_trouble_.clear();
    refresh_input();
  }
  drive_.set_target(limiter_.apply(requested_, seconds(now.steady_ns - last_limited_ns_)));
  last_limited_ns_ = now.steady_ns;
  last_command_sequence_ = c.sequence_number;
  last_epl_sequence_ = c.epl_sequence;
  last_applied_ns_ = now.host_ns;
  last_command_arrival_ns_ = now.steady_ns;
  return CommandVerdict::kApplied;
}

bool ActuatorNode::tick(Instant now, bool enabled) {
  drive_.advance(seconds(now.steady_ns - last_tick_ns_));
  stall_.observe(seconds(now.steady_ns - last_tick_ns_), drive_.position(), drive_.target());
  last_tick_ns_ = now.steady_ns;
  const double silent_s = seconds(now.steady_ns - last_command_arrival_ns_);
  if (!holding_ && silent_s > settings_.command_deadline_s) {
    std::ostringstream why;
    why << "commands late: none for " << std::lround(silent_s * 1e3) << " ms (deadline "
        << std::lround(settings_.command_deadline_s * 1e3) << " ms), holding position";
    hold(why.str(), enabled);
  }
  std::string trouble = drive_.trouble();
  if (trouble.empty()) trouble = stall_.text(profile_.axis_names);
  if (trouble != drive_trouble_) {
    if (trouble.empty()) log_.info("drive: recovered (" + drive_trouble_ + ")");
    drive_trouble_ = std::move(trouble);
    refresh_input();
  }
  if (++tick_count_ >= ticks_per_state_) {
    tick_count_ = 0;
    return true;
  }
  return false;
}

void ActuatorNode::state(ActuatorState& s) const {
  s.command_sequence = last_command_sequence_;
  s.epl_sequence = last_epl_sequence_;
  s.command_applied_time_ns = last_applied_ns_;
  // Both modelled / as followed: see DriveBackend (COSMOS has no read-back).
  s.p_m = drive_.position() * metres_per_unit_;
  s.target_m = drive_.target() * metres_per_unit_;
  s.holding = holding_;
}

}  // namespace mao::node
