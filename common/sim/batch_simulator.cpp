#include "sim/batch_simulator.hpp"

#include "control/homology.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace mao::sim {

namespace {
double checked_step(double step_s, double duration_s) {
  if (!std::isfinite(step_s) || !(step_s > 0.0)) {
    std::ostringstream s;
    s << "simulation step " << step_s << " s: must be finite and > 0";
    throw std::invalid_argument(s.str());
  }
  if (step_s > duration_s) {
    std::ostringstream s;
    s << "simulation step " << step_s << " s is longer than the scenario (" << duration_s << " s)";
    throw std::invalid_argument(s.str());
  }
  return step_s;
}

const scenario::Scenario& fitting(const scenario::Scenario& scenario,
                                  const control::TelescopeProfile& profile) {
  if (scenario.radiator_count() != profile.radiator_count()) {
    std::ostringstream s;
    s << "scenario '" << scenario.name() << "' has " << scenario.radiator_count()
      << " radiators but profile '" << profile.name << "' has " << profile.radiator_count();
    throw std::invalid_argument(s.str());
  }
  if (!profile.homology) throw std::invalid_argument("profile has no homology model");
  return scenario;
}
}  // namespace

BatchSimulator::BatchSimulator(const control::TelescopeProfile& profile,
                               const scenario::Scenario& scenario, double step_s, FaultLoopSettings fault_settings)
    : scenario_(fitting(scenario, profile)),
      controller_(profile.awpi_config()),
      plant_(profile.time_constant_s),
      measurement_(profile.measurement_matrix, profile.homology, scenario.noise_sigma(),
                   scenario.noise_seed()),
      step_s_(checked_step(step_s, scenario.duration_s())),
      step_count_(static_cast<std::size_t>(std::llround(scenario.duration_s() / step_s))),
      g_true_(Eigen::VectorXd::Zero(profile.radiator_count())),
      faults_(scenario.faults()),
      epl_faults_(scenario.faults(), profile.radiator_count()),
      drive_faults_(scenario.faults(), profile.time_constant_s),
      gate_(safety::GateLimits{}) {
  const auto m = profile.radiator_count();
  const auto n = profile.axis_count();
  sample_.w = Eigen::VectorXd::Zero(m);
  sample_.y = Eigen::VectorXd::Zero(m);
  sample_.g = Eigen::VectorXd::Zero(m);
  sample_.p = Eigen::VectorXd::Zero(n);
  sample_.control = &controller_.last_result();
  faulty_ = !epl_faults_.empty() || !drive_faults_.empty() ||
            std::any_of(faults_.begin(), faults_.end(),
                        [](const scenario::Fault& f) { return f.kind == scenario::FaultKind::kElevationJump; });
  if (!faulty_) return;
  epl_deadline_s_ = fault_settings.epl_deadline_s == 0.0 ? 1.5 * profile.sample_interval_s : fault_settings.epl_deadline_s;
  if (!std::isfinite(epl_deadline_s_) || !(epl_deadline_s_ > 0.0)) throw std::invalid_argument("EPL deadline must be > 0");
  command_deadline_s_ =
      fault_settings.command_deadline_s == 0.0 ? 2.0 * profile.sample_interval_s : fault_settings.command_deadline_s;
  if (!std::isfinite(command_deadline_s_) || !(command_deadline_s_ > 0.0)) {
    throw std::invalid_argument("command deadline must be > 0");
  }
  min_radiators_ = fault_settings.min_radiators == 0 ? control::default_min_radiators(m, n) : fault_settings.min_radiators;
  if (min_radiators_ < n || min_radiators_ > m) throw std::invalid_argument("min_radiators must be n..m");
  gate_ = safety::SampleGate({.max_future_s = fault_settings.max_clock_skew_s,
                              .max_age_s = epl_deadline_s_ + fault_settings.max_clock_skew_s,
                              .takeover_s = 1.5});
  for (const auto& f : scenario.faults()) {
    if (f.target.target_class == scenario::TargetClass::kAxis && f.target.index >= n) {
      throw std::invalid_argument("fault \"" + f.id + "\": axis " + std::to_string(f.target.index) + " of " +
                                  std::to_string(n));
    }
  }
  // The pool of samples in flight: every step's sample may wait for the
  // longest delay (+ jitter) of the scenario.
  double longest_delay_s = 0.0;
  for (const auto& f : epl_faults_.faults()) {
    if (f.kind == scenario::FaultKind::kSampleDelay) {
      longest_delay_s += f.param(scenario::Param::kDelayS) + f.param(scenario::Param::kJitterS);
    }
  }
  const auto slots = static_cast<std::size_t>(std::ceil(longest_delay_s / step_s_)) + 2;
  pending_.resize(slots);
  for (auto& p : pending_) {
    p.y = Eigen::VectorXd::Zero(m);
    p.valid = Eigen::Matrix<bool, Eigen::Dynamic, 1>::Constant(m, true);
  }
  y_used_ = Eigen::VectorXd::Zero(m);
  valid_ = Eigen::Matrix<bool, Eigen::Dynamic, 1>::Constant(m, true);
  used_ = valid_;
  target_ = Eigen::VectorXd::Zero(n);
  p_work_ = Eigen::VectorXd::Zero(n);
}

const SimulationSample& BatchSimulator::advance() noexcept {
  const std::size_t k = next_index_++;
  const double t = static_cast<double>(k) * step_s_;
  if (faulty_) {
    advance_with_faults(k, t);
    return sample_;
  }
  sample_.index = k;
  sample_.t_s = t;
  sample_.elevation_rad = scenario_.elevation_rad(t);
  scenario_.disturbance(t, sample_.w);
  sample_.p = plant_.position();
  measurement_.measure(sample_.p, sample_.elevation_rad, sample_.w, sample_.y, g_true_);
  // The simulator's truth is the profile's own model (no model error), so the
  // controller's correction is the value just computed.
  sample_.g = g_true_;
  const auto& result = controller_.step(sample_.y, sample_.g, k == 0 ? 0.0 : step_s_);
  sample_.control = &result;
  plant_.step(result.u, step_s_);
  return sample_;
}

void BatchSimulator::advance_with_faults(std::size_t k, double t) noexcept {
  sample_.index = k;
  sample_.t_s = t;
  sample_.elevation_rad = scenario_.elevation_rad(t) + control::deg_to_rad(scenario::elevation_offset_deg(faults_, t));
  scenario_.disturbance(t, sample_.w);
  sample_.p = plant_.position();
  measurement_.measure(sample_.p, sample_.elevation_rad, sample_.w, sample_.y, g_true_);
  sample_.g = g_true_;  // the controller's model (the profile's), at the elevation it is told
  valid_.setConstant(true);
  const scenario::EplFaultEffect& effect = epl_faults_.apply(t, sample_.y, valid_, g_true_);
  sample_.faults_acting = effect.faults_acting;
  // The receiver's clock, ns (an offset keeps early source times positive).
  constexpr std::int64_t kEpochNs = 1'000'000'000'000'000'000;
  const std::int64_t now_ns = kEpochNs + std::llround(t * 1e9);
  if (effect.new_incarnation) {
    ++incarnation_;
    sequence_ = 0;
  }
  if (effect.publish) {
    ++sequence_;
    // A free slot (the pool holds the longest delay's worth); if none, the
    // oldest waiting sample makes room (it could only be refused as too old).
    auto slot = std::find_if(pending_.begin(), pending_.end(), [](const PendingSample& p) { return !p.used; });
    if (slot == pending_.end()) {
      slot = std::min_element(pending_.begin(), pending_.end(), [](const PendingSample& a, const PendingSample& b) {
        return a.deliver_at_s < b.deliver_at_s;
      });
    }
    slot->used = true;
    slot->deliver_at_s = t + effect.delay_s;
    slot->incarnation = incarnation_;
    slot->sequence = sequence_;
    slot->source_time_ns = now_ns + std::llround(effect.time_offset_s * 1e9);
    slot->y = sample_.y;
    slot->valid = valid_;
  }
  // The controller's watchdog first: it fires at the EPL deadline after the
  // last accepted sample, before a sample that comes later than that.
  if (accepted_any_ && static_cast<double>(now_ns - last_accept_ns_) * 1e-9 > epl_deadline_s_) controller_.hold();
  // Deliver what is due, in order of arrival.
  stepped_ = false;
  const double due = t + 1e-9 * step_s_;
  for (;;) {
    auto next = pending_.end();
    for (auto it = pending_.begin(); it != pending_.end(); ++it) {
      if (it->used && it->deliver_at_s <= due && (next == pending_.end() || it->deliver_at_s < next->deliver_at_s)) next = it;
    }
    if (next == pending_.end()) break;
    next->used = false;
    deliver(*next, now_ns);
  }
  sample_.controller_stepped = stepped_;
  sample_.control = &controller_.last_result();
  sample_.holding = controller_.holding();
  // The actuator's watchdog: no command within its deadline holds the drive where it is.
  if (commanded_ && !actuator_holding_ && t - last_command_s_ > command_deadline_s_) {
    actuator_holding_ = true;
    target_ = plant_.position();
  }
  if (drive_faults_.empty()) {
    plant_.step(target_, step_s_);
  } else {
    p_work_ = plant_.position();
    drive_faults_.step(t, p_work_, target_, step_s_);
    plant_.reset(p_work_);
  }
}

void BatchSimulator::deliver(const PendingSample& s, std::int64_t now_ns) noexcept {
  const safety::Verdict verdict = gate_.admit(s.incarnation, s.sequence, s.source_time_ns, now_ns);
  if (!safety::accepted(verdict)) return;
  if (verdict == safety::Verdict::kNewWriter) previous_source_ns_ = 0;  // no interval across writers
  accepted_any_ = true;
  last_accept_ns_ = now_ns;
  // As ControllerService::handle: the valid finite feeds, or hold.
  for (Eigen::Index i = 0; i < s.y.size(); ++i) {
    used_(i) = s.valid(i) && std::isfinite(s.y(i));
    y_used_(i) = used_(i) ? s.y(i) : 0.0;
  }
  bool hold = false;
  try {
    hold = !controller_.use_radiators(used_) || used_.count() < min_radiators_;
  } catch (...) {
    hold = true;  // not reached: used_ has m entries
  }
  if (hold) {
    controller_.hold();
  } else {
    controller_.release();
  }
  const double h = previous_source_ns_ == 0 ? 0.0 : static_cast<double>(s.source_time_ns - previous_source_ns_) * 1e-9;
  previous_source_ns_ = s.source_time_ns;
  const auto& r = controller_.step(y_used_, sample_.g, h);
  stepped_ = true;
  // A step that is not held sends a command; commands-lost may take it.
  if (r.status != control::StepStatus::kOk) return;
  commanded_ = true;
  last_command_s_ = sample_.t_s;
  actuator_holding_ = false;
  if (!drive_faults_.command_lost(sample_.t_s)) target_ = r.u;
}

}  // namespace mao::sim
