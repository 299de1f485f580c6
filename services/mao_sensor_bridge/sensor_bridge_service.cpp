#include "services/mao_sensor_bridge/sensor_bridge_service.hpp"

#include <cmath>
#include <cstring>

#include "config/loader.hpp"
#include "control/homology.hpp"
#include "correlator/utc_time.hpp"
#include "dds_layer/clock.hpp"
#include "service/publish.hpp"

namespace mao::services {

using service::seconds_ns;
using std::chrono::duration_cast;

SensorBridgeSettings validated(SensorBridgeSettings s, const control::TelescopeProfile& p) {
  if (s.rate_hz == 0.0) s.rate_hz = 1.0 / p.sample_interval_s;
  if (!std::isfinite(s.rate_hz) || s.rate_hz <= 0.0 || s.rate_hz > 10000.0) {
    throw std::invalid_argument("--rate " + std::to_string(s.rate_hz) + ": must be in (0, 10000] Hz");
  }
  if (!std::isfinite(s.counters_log_interval_s) || s.counters_log_interval_s <= 0.0) {
    throw std::invalid_argument("--counters-log-interval " + std::to_string(s.counters_log_interval_s) + ": must be > 0 s");
  }
  if (!std::isfinite(s.noise_sigma_m) || s.noise_sigma_m < 0.0) {
    throw std::invalid_argument("--noise-sigma " + std::to_string(s.noise_sigma_m) + ": must be >= 0");
  }
  // The correlator's settings too (the socket is bound later, by the service).
  if (s.source == EplSourceKind::kCorrelator) (void)make_correlator_config(s.correlator, p);
  return s;
}

SensorBridgeService::SensorBridgeService(service::ServiceShell& shell, const control::TelescopeProfile& profile,
                                         SensorBridgeSettings settings)
    : shell_(shell),
      profile_(profile),
      settings_(validated(settings, profile)),
      metres_per_unit_(config::metres_per_unit(profile.length_unit)),
      state_gate_("actuator state", "state",
                  service::follow_limits(shell.options().max_clock_skew_s, 1.0, shell.options().heartbeat_s),
                  shell.log()),
      elevation_gate_("elevation", "elevation",
                      service::follow_limits(shell.options().max_clock_skew_s, 10.0, shell.options().heartbeat_s),
                      shell.log()),
      disturbance_gate_("disturbance", "disturbance",
                        service::follow_limits(shell.options().max_clock_skew_s, 10.0, shell.options().heartbeat_s),
                        shell.log()),
      epl_writer_(shell.dds(),
                  {.incompatible_qos =
                       [this](std::uint32_t policy) {
                         shell_.log().error("EPL writer: incompatible QoS with a reader (policy id {})", policy);
                       }},
                  dds_layer::topic_qos<mao_msg_EplMeasurement>(seconds_ns(1.25 * profile.sample_interval_s))),
      state_reader_(shell.dds(), {.sample = [this](const mao_msg_SubreflectorState& s) { on_state(s); }}),
      elevation_reader_(shell.dds(), {.sample = [this](const mao_msg_Elevation& e) { on_elevation(e); }}),
      disturbance_reader_(shell.dds(), {.sample = [this](const mao_msg_Disturbance& d) { on_disturbance(d); }}),
      timer_(shell.io()),
      incarnation_(dds_layer::process_incarnation()),
      fault_feed_(shell, profile, settings_.source == EplSourceKind::kSimulated ? service::FaultFeed::Use::kApply
                                                                                : service::FaultFeed::Use::kObserve,
                  settings_.source == EplSourceKind::kSimulated ? "simulated EPL source" : "correlator-fed sensor bridge",
                  scenario::FaultApplier::kEplSource) {
  for (auto* gate : {&state_gate_, &elevation_gate_, &disturbance_gate_}) gate->set_evidence(&shell_);
  if (settings_.source == EplSourceKind::kSimulated) {
    fault_feed_.set_on_change([this] {
      fault_injector_ = scenario::EplFaultInjector(fault_feed_.faults(), profile_.radiator_count());
    });
  }
  world_.p = Eigen::VectorXd::Zero(profile_.axis_count());
  world_.w = Eigen::VectorXd::Zero(profile_.radiator_count());
  world_.elevation_rad = control::deg_to_rad(45.0);
  world_.have_w = world_.have_elevation = settings_.without_scenario;
  reading_.epl = Eigen::VectorXd::Zero(profile_.radiator_count());
  started_ = next_counters_log_ = std::chrono::steady_clock::now();
  shell_.set_detail([this] { return detail(); });
  if (settings_.source == EplSourceKind::kCorrelator) {
    const CorrelatorSourceConfig config = make_correlator_config(settings_.correlator, profile_);
    for (const auto& w : config.warnings) shell_.log().warn("{}", w);
    try {
      correlator_ = std::make_unique<CorrelatorEplSource>(
          shell.io(), config, profile_,
          [this](const EplReading& r, std::int64_t start_ns, std::int64_t end_ns) {
            publish_reading(r, end_ns, static_cast<double>(end_ns - start_ns) * 1e-9, "correlator");
          },
          &shell.dispatcher());
      correlator_->set_reference_observer([this](const std::vector<std::string>& feeds, std::int64_t reference_ns) {
        std::string names;
        for (const auto& f : feeds) {
          if (!names.empty()) names += ',';
          names += f;
        }
        shell_.log().info("EPL reference (bandpass calibration) of feeds {} taken at {}: their EPLs are relative to "
                          "the surface and subreflector then",
                          names, correlator::format_utc_ms(reference_ns));
      });
      correlator_->set_elevation_source([this]() -> std::optional<double> {
        if (!world_.have_elevation) return std::nullopt;
        return world_.elevation_rad;
      });
    } catch (const std::exception& e) {
      throw std::invalid_argument("--vdif-listen " + settings_.correlator.vdif_listen +
                                  (settings_.correlator.vdif_group.empty() ? "" : " --vdif-group " + settings_.correlator.vdif_group) +
                                  ": " + e.what());
    }
    const auto ep = correlator_->local_endpoint();
    vdif_endpoint_ = ep.address().to_string() + ":" + std::to_string(ep.port()) +
                     (settings_.correlator.vdif_group.empty() ? "" : " group " + settings_.correlator.vdif_group);
    shell_.log().info("sensor bridge: correlator source, VDIF on {}, feed pattern '{}', EPL period {} s, bins of {} "
                      "channels in {}..{} Hz, calibration every {} s, max residual {} m",
                      vdif_endpoint_, settings_.correlator.feed_pattern, config.period_s,
                      config.estimator.bin_channels, config.estimator.min_frequency_hz,
                      config.estimator.max_frequency_hz, settings_.correlator.calibration_interval_s,
                      config.estimator.max_residual_m);
    correlator_->start();
    next_ = std::chrono::steady_clock::now();
    watch_vdif();
    return;
  }
  source_ = std::make_unique<SimulatedEplSource>(
      profile_, Eigen::VectorXd::Constant(profile_.radiator_count(), settings_.noise_sigma_m / metres_per_unit_),
      settings_.seed, world_);
  shell_.log().info("sensor bridge: {} source, {} Hz, noise {} m{}", source_->kind(), settings_.rate_hz,
                    settings_.noise_sigma_m, settings_.without_scenario ? ", no scenario (w = 0)" : "");
  next_ = std::chrono::steady_clock::now();
  publish();
}

std::string SensorBridgeService::detail() const {
  std::string gates;
  for (const auto* g : {&state_gate_, &elevation_gate_, &disturbance_gate_}) {
    if (const auto d = g->detail(); !d.empty()) gates += " " + d;
  }
  std::string faults = fault_feed_.detail();
  if (!faults.empty() && settings_.source == EplSourceKind::kSimulated) {
    faults += " fault_samples=" + std::to_string(fault_samples_) + " fault_dropped=" + std::to_string(fault_dropped_) +
              " fault_delayed=" + std::to_string(fault_delayed_) + " fault_resets=" + std::to_string(fault_resets_);
  }
  return source_detail() + gates + (faults.empty() ? "" : " " + faults);
}

std::string SensorBridgeService::source_detail() const {
  if (correlator_) {
    return std::string("source=correlator vdif=") + to_string(vdif_state_) + " " + correlator_->counters_text();
  }
  return std::string("source=") + source_->kind() + (world_.complete() ? "" : " waiting-for=") +
         (world_.have_p ? "" : "mao_state,") + (world_.have_w ? "" : "mao_disturbance,") +
         (world_.have_elevation ? "" : "mao_elevation");
}

void SensorBridgeService::watch_vdif() {
  const auto now = std::chrono::steady_clock::now();
  const auto activity = correlator_->poll();
  const double period = correlator_->period_s();
  VdifObservation o;
  o.previous = vdif_state_;
  o.period_s = period;
  o.since_start_s = std::chrono::duration<double>(now - started_).count();
  if (activity.quiet) o.quiet_s = std::chrono::duration<double>(*activity.quiet).count();
  o.accepted_since = activity.accepted_spectra != accepted_at_check_;
  accepted_at_check_ = activity.accepted_spectra;
  o.refusal = correlator_->refusal_text();
  o.backlog = correlator_->backlog_text();
  o.unusable = activity.unusable;
  if (o.quiet_s) {
    o.quiet_since_utc = correlator::format_utc_ms(service::now_ns() - static_cast<std::int64_t>(*o.quiet_s * 1e9));
  }
  o.endpoint = vdif_endpoint_;
  const VdifCondition condition = classify_vdif(o);
  if (condition.state != vdif_state_) {
    const VdifState from = vdif_state_;
    vdif_state_ = condition.state;
    if (late(condition.state)) {
      shell_.log().warn("VDIF {}: not publishing EPL while it lasts; {}", to_string(condition.state),
                        correlator_->counters_text());
      shell_.set_input_late(true, condition.reason);
    } else if (late(from)) {
      shell_.log().info("VDIF spectra accepted again on {} (was {}): {}", vdif_endpoint_, to_string(from),
                        correlator_->counters_text());
      shell_.set_input_late(false, "");
    }
  }
  // A stream that stopped part way through a period for good: that period
  // is counted (cut), not left open and counted nowhere.
  if (vdif_state_ == VdifState::kSilent) correlator_->abandon_unfinished();
  if (now >= next_counters_log_) {
    next_counters_log_ = now + duration_cast<std::chrono::steady_clock::duration>(seconds_ns(settings_.counters_log_interval_s));
    if (correlator_->counters().datagrams > 0) {
      const auto& c = correlator_->counters();
      shell_.log().info("VDIF: {} datagrams, {} spectra, {} periods ({} published, {} stale); {}; last period {}",
                        c.datagrams, c.spectra, c.periods, c.published, c.stale_periods, correlator_->counters_text(),
                        correlator_->last_period_text());
    }
  }
  next_ += duration_cast<std::chrono::steady_clock::duration>(seconds_ns(kVdifCheckPeriods * period));
  if (next_ < now) next_ = now;
  timer_.expires_at(next_);
  timer_.async_wait(shell_.guarded([this](const boost::system::error_code& ec) {
    if (!ec) watch_vdif();
  }));
}

void SensorBridgeService::publish_reading(const EplReading& reading, std::int64_t end_ns, double integration_s,
                                          const char* kind) {
  if (shell_.lifecycle().state() != service::State::kEnabled) return;
  write_sample(make_sample(reading, end_ns, integration_s, kind));
}

mao_msg_EplMeasurement SensorBridgeService::make_sample(const EplReading& reading, std::int64_t end_ns,
                                                        double integration_s, const char* kind) {
  mao_msg_EplMeasurement e{};
  // The source time: the end of the integration (IDL).
  service::stamp(e, shell_.options().telescope_id, ++sequence_, end_ns, incarnation_);
  e.integration_s = integration_s;
  previous_ns_ = e.source_time_ns;
  e.radiator_count = static_cast<std::uint16_t>(profile_.radiator_count());
  for (Eigen::Index i = 0; i < reading.epl.size(); ++i) {
    e.epl_m[i] = reading.epl(i) * metres_per_unit_;
    e.valid[i] = reading.valid(i);
    e.quality[i] = reading.quality(i) * metres_per_unit_;
  }
  service::copy_name(e.source, kind);
  return e;
}

void SensorBridgeService::write_sample(const mao_msg_EplMeasurement& e) {
  service::write_counted(shell_, epl_writer_, e, "EPL");
}

void SensorBridgeService::on_state(const mao_msg_SubreflectorState& s) {
  if (s.axis_count != profile_.axis_count()) return;
  if (!safety::accepted(state_gate_.admit(s, service::now_ns()))) return;
  for (Eigen::Index i = 0; i < world_.p.size(); ++i) {
    if (std::isfinite(s.p_m[i])) world_.p(i) = s.p_m[i] / metres_per_unit_;
  }
  world_.have_p = true;
}

void SensorBridgeService::on_elevation(const mao_msg_Elevation& e) {
  if (std::isfinite(e.elevation_deg) && safety::accepted(elevation_gate_.admit(e, service::now_ns()))) {
    world_.elevation_rad = control::deg_to_rad(e.elevation_deg);
    world_.have_elevation = true;
  }
}

void SensorBridgeService::on_disturbance(const mao_msg_Disturbance& d) {
  if (d.radiator_count != profile_.radiator_count() || !safety::accepted(disturbance_gate_.admit(d, service::now_ns()))) {
    ++shell_.counters().rejected;
    return;
  }
  for (Eigen::Index i = 0; i < world_.w.size(); ++i) {
    if (std::isfinite(d.w_m[i])) world_.w(i) = d.w_m[i] / metres_per_unit_;
  }
  world_.have_w = true;
}

void SensorBridgeService::on_inputs() {
  state_reader_.take();
  elevation_reader_.take();
  disturbance_reader_.take();
}

void SensorBridgeService::publish() {
  // Inputs first, so the sample uses the newest state.
  on_inputs();
  if (shell_.lifecycle().state() == service::State::kEnabled && source_->read(reading_)) {
    const std::int64_t now = service::now_ns();
    const double integration_s = previous_ns_ == 0 ? 1.0 / settings_.rate_hz : static_cast<double>(now - previous_ns_) * 1e-9;
    if (fault_injector_.empty()) {
      publish_reading(reading_, now, integration_s, source_->kind());
    } else {
      publish_with_faults(now, integration_s);
    }
  }
  next_ += duration_cast<std::chrono::steady_clock::duration>(seconds_ns(1.0 / settings_.rate_hz));
  const auto now = std::chrono::steady_clock::now();
  if (next_ < now) next_ = now;
  timer_.expires_at(next_);
  timer_.async_wait(shell_.guarded([this](const boost::system::error_code& ec) {
    if (!ec) publish();
  }));
}

}  // namespace mao::services

namespace mao::services {

// The scenario's sensor faults on this sample, at the player's scenario time
// (scenario::EplFaultInjector: the batch simulator's very semantics).
void SensorBridgeService::publish_with_faults(std::int64_t now, double integration_s) {
  const auto* simulated = static_cast<const SimulatedEplSource*>(source_.get());
  const scenario::EplFaultEffect& effect =
      fault_injector_.apply(fault_feed_.scenario_time(now), reading_.epl, reading_.valid, simulated->g_true());
  if (effect.faults_acting > 0) ++fault_samples_;
  if (effect.new_incarnation) {
    // A restarted writer: a new incarnation (any other number), sequence from 1.
    incarnation_ = incarnation_ * 6364136223846793005ULL + 1442695040888963407ULL;
    sequence_ = 0;
    ++fault_resets_;
    shell_.log().warn("fault: EPL writer restarted (new incarnation {}, sequence from 1)", incarnation_);
  }
  if (!effect.publish) {
    ++fault_dropped_;
    previous_ns_ = now;  // the next sample's integration starts here all the same
    return;
  }
  mao_msg_EplMeasurement e =
      make_sample(reading_, now + std::llround(effect.time_offset_s * 1e9), integration_s, source_->kind());
  previous_ns_ = now;
  if (!(effect.delay_s > 0.0)) {
    write_sample(e);
    return;
  }
  ++fault_delayed_;
  auto& timer = delayed_.emplace_back(shell_.io());
  const auto it = std::prev(delayed_.end());
  timer.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(service::seconds_ns(effect.delay_s)));
  timer.async_wait(shell_.guarded([this, e, it](const boost::system::error_code& ec) {
    if (ec) return;
    if (shell_.lifecycle().state() == service::State::kEnabled) write_sample(e);
    delayed_.erase(it);
  }));
}

}  // namespace mao::services
