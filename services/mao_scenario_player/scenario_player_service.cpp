#include "services/mao_scenario_player/scenario_player_service.hpp"

#include <algorithm>
#include <cmath>

#include "config/loader.hpp"
#include "control/homology.hpp"
#include "dds_layer/clock.hpp"
#include "scenario/fault_injector.hpp"
#include "service/fault_message.hpp"
#include "service/publish.hpp"

namespace mao::services {

using service::seconds_ns;
using std::chrono::duration_cast;

ScenarioPlayerSettings validated(ScenarioPlayerSettings s) {
  service::require_positive(s.rate_hz, "--rate");
  service::require_positive(s.speed, "--speed");
  if (!std::isfinite(s.start_delay_s) || s.start_delay_s < 0.0) {
    throw std::invalid_argument("--start-delay " + std::to_string(s.start_delay_s) + ": must be >= 0");
  }
  if (!std::isfinite(s.lead_in_s) || s.lead_in_s < 0.0) {
    throw std::invalid_argument("--lead-in " + std::to_string(s.lead_in_s) + ": must be >= 0");
  }
  return s;
}

ScenarioPlayerService::ScenarioPlayerService(service::ServiceShell& shell, const control::TelescopeProfile& profile,
                                             scenario::Scenario scenario, ScenarioPlayerSettings settings)
    : shell_(shell),
      metres_per_unit_(config::metres_per_unit(profile.length_unit)),
      scenario_(std::move(scenario)),
      settings_(validated(settings)),
      w_(Eigen::VectorXd::Zero(scenario_.radiator_count())),
      disturbance_writer_(shell.participant(),
                          dds_layer::topic_qos<mao_msg_Disturbance>(seconds_ns(2.0 / settings_.rate_hz))),
      timer_(shell.io()),
      fault_writer_(shell.participant(), service::fault_qos()),
      fault_state_(scenario_.faults().size(), -1) {
  for (const auto& f : scenario_.faults()) {
    shell_.log().info("fault {} (applied by the {})", f.summary(), scenario::to_string(f.applied_by()));
  }
  if (settings_.publish_elevation) {
    elevation_writer_.emplace(shell.participant(),
                              dds_layer::topic_qos<mao_msg_Elevation>(seconds_ns(2.0 / settings_.rate_hz)));
  } else {
    shell_.log().info("elevation not published (--no-elevation): another source, e.g. COSMOS, publishes it");
  }
  shell_.log().info("scenario {} ({} s), {} Hz, speed x{}, start in {} s, lead-in {} s{}", scenario_.name(),
                    scenario_.duration_s(), settings_.rate_hz, settings_.speed, settings_.start_delay_s,
                    settings_.lead_in_s, settings_.loop ? ", looping" : "");
  // The first tick after the start delay; the clock's t = 0 after the lead-in
  // (t is held at 0 until then).
  next_ = std::chrono::steady_clock::now() + duration_cast<std::chrono::steady_clock::duration>(seconds_ns(settings_.start_delay_s));
  start_ = next_ + duration_cast<std::chrono::steady_clock::duration>(seconds_ns(settings_.lead_in_s));
  shell_.set_detail([this] {
    const double t = settings_.speed * std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    std::string d = "scenario=" + scenario_.name() + " t=" + std::to_string(std::max(0.0, t));
    if (!scenario_.faults().empty()) {
      int active = 0;
      for (int st : fault_state_) active += st == static_cast<int>(scenario::FaultState::kActive) ? 1 : 0;
      d += " faults=" + std::to_string(scenario_.faults().size()) + " active=" + std::to_string(active);
    }
    return d;
  });
  timer_.expires_at(next_);
  timer_.async_wait(shell_.guarded([this](const boost::system::error_code& ec) {
    if (!ec) tick();
  }));
}

void ScenarioPlayerService::tick() {
  // One reading of the clock per tick: the scenario time t and the wall-clock
  // stamp every sample of this tick carries (disturbance, elevation, faults)
  // describe the same instant, however long the writes below take.
  const auto now = std::chrono::steady_clock::now();
  const std::int64_t stamp = service::now_ns();
  double t = std::max(0.0, settings_.speed * std::chrono::duration<double>(now - start_).count());
  bool wrapped = false;
  if (t > scenario_.duration_s()) {
    if (settings_.loop) {
      start_ = now;
      t = 0.0;
      wrapped = true;
    } else {
      t = scenario_.duration_s();
    }
  }
  if (shell_.lifecycle().state() == service::State::kEnabled && !scenario_.faults().empty()) {
    const bool running = now >= start_ && (settings_.loop || t < scenario_.duration_s());
    const bool refresh = now >= next_fault_refresh_;
    if (refresh) next_fault_refresh_ = now + std::chrono::seconds(1);
    publish_faults(t, running ? settings_.speed : 0.0, stamp, wrapped || running != clock_running_ || refresh);
    clock_running_ = running;
  }
  if (shell_.lifecycle().state() == service::State::kEnabled) {
    ++sequence_;
    scenario_.disturbance(t, w_);
    mao_msg_Disturbance d{};
    service::stamp(d, shell_.options().telescope_id, sequence_, stamp);
    d.scenario_time_s = t;
    d.radiator_count = static_cast<std::uint16_t>(w_.size());
    for (Eigen::Index i = 0; i < w_.size(); ++i) d.w_m[i] = w_(i) * metres_per_unit_;
    mao_msg_Elevation e{};
    service::stamp(e, shell_.options().telescope_id, sequence_, stamp);
    e.elevation_deg = control::rad_to_deg(scenario_.elevation_rad(t)) + scenario::elevation_offset_deg(scenario_.faults(), t);
    const bool ok = disturbance_writer_.write(d) >= 0 && (!elevation_writer_ || elevation_writer_->write(e) >= 0);
    if (ok) {
      shell_.counters().samples_out += elevation_writer_ ? 2 : 1;
    } else {
      shell_.log().warn("scenario write failed");
    }
  }
  if (!settings_.loop && t >= scenario_.duration_s()) {
    shell_.log().info("scenario {} finished at t = {} s", scenario_.name(), t);
    shell_.stop();
    return;
  }
  next_ += duration_cast<std::chrono::steady_clock::duration>(seconds_ns(1.0 / settings_.rate_hz));
  if (next_ < now) next_ = now;
  timer_.expires_at(next_);
  timer_.async_wait(shell_.guarded([this](const boost::system::error_code& ec) {
    if (!ec) tick();
  }));
}

void ScenarioPlayerService::publish_faults(double t, double speed, std::int64_t stamp_ns, bool all) {
  const auto& faults = scenario_.faults();
  for (std::size_t k = 0; k < faults.size(); ++k) {
    const int state = static_cast<int>(faults[k].state(t));
    if (!all && state == fault_state_[k]) continue;
    mao_msg_Fault m{};
    service::to_message(faults[k], metres_per_unit_, shell_.options().telescope_id, t, speed, stamp_ns, m);
    m.sequence_number = ++fault_sequence_;
    if (!service::write_counted(shell_, fault_writer_, m, "fault")) continue;
    if (state != fault_state_[k] && fault_state_[k] >= 0) {
      shell_.log().info("fault {} {} at t = {} s", faults[k].id, scenario::to_string(faults[k].state(t)), t);
    }
    fault_state_[k] = state;
  }
}

}  // namespace mao::services
