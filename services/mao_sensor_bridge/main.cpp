// mao-sensor-bridge: the EPL sensor bridge as a DDS service. Source
// "simulated" (state, elevation, disturbance in) or "correlator" (VDIF over
// UDP in); EPL out on mao_epl either way.
#include "services/service_mains.hpp"
#include "service/service_main.hpp"
#include "services/mao_sensor_bridge/sensor_bridge_service.hpp"

int mao::services::run_sensor_bridge(int argc, char** argv) {
  mao::service::ServiceProgram program("sensor-bridge",
                                      "mao-sensor-bridge: EPL sensor bridge service (source simulated: state, "
                                      "elevation, disturbance in; source correlator: VDIF over UDP in; EPL out)");
  CLI::App& app = program.app;
  mao::services::SensorBridgeSettings settings;
  auto& c = settings.correlator;
  std::string source = "simulated";
  app.add_option("--source", source, "where EPL comes from: simulated or correlator")
      ->capture_default_str()
      ->check(CLI::IsMember({"simulated", "correlator"}));
  auto* sim = app.add_option_group("simulated source");
  sim->add_option("--rate", settings.rate_hz, "EPL rate, Hz (default 1 / the profile's interval)");
  sim->add_option("--noise-sigma", settings.noise_sigma_m, "white EPL noise per radiator, m (1 sigma)")->capture_default_str();
  sim->add_option("--seed", settings.seed, "noise seed")->capture_default_str();
  sim->add_flag("--without-scenario", settings.without_scenario,
                "no scenario player: take w = 0 and elevation 45 deg instead of waiting for them");
  auto* corr = app.add_option_group("correlator source");
  corr->add_option("--vdif-listen", c.vdif_listen, "ADDR:PORT to receive VDIF datagrams on")->capture_default_str();
  corr->add_option("--vdif-group", c.vdif_group, "multicast group to join (the telescope's: 239.0.0.1); default none");
  corr->add_option("--vdif-interface", c.vdif_interface, "interface address for the multicast join")->capture_default_str();
  corr->add_option("--feed-pattern", c.feed_pattern, "optical switch pattern: radiator names, 'x' = skip")
      ->capture_default_str();
  corr->add_option("--feed-origin", c.feed_origin, "UTC where the pattern's first step begins: ISO 8601 or ns")
      ->capture_default_str();
  corr->add_option("--epl-period", c.epl_period_s, "EPL period, s (default: the profile's sample interval)");
  corr->add_option("--bin-channels", c.bin_channels, "channels averaged per bin")->capture_default_str();
  corr->add_option("--freq-min", c.freq_min_hz, "lowest frequency used, Hz")->capture_default_str();
  corr->add_option("--freq-max", c.freq_max_hz, "highest frequency used, Hz")->capture_default_str();
  corr->add_option("--calibration-interval", c.calibration_interval_s, "bandpass calibration retaken every, s")
      ->capture_default_str();
  corr->add_option("--max-residual", c.max_residual_m, "a feed is invalid above this fit residual, m")
      ->capture_default_str();
  corr->add_option("--thread-id", c.thread_id, "VDIF thread id to accept (-1: any)")->capture_default_str();
  corr->add_option("--vdif-max-skew", c.max_skew_s,
                   "VDIF time vs this host's clock, s: spectra further ahead are refused, periods further behind are "
                   "stale (0: max(2 EPL periods, 0.2 s))")
      ->capture_default_str();
  corr->add_option("--min-coverage", c.min_coverage, "share of the band's bins a feed needs in a period (partial spectra)")
      ->capture_default_str();
  corr->add_option("--counters-log-interval", settings.counters_log_interval_s, "log the VDIF counters every, s")
      ->capture_default_str();
  return program.run(argc, argv, [&](const mao::control::TelescopeProfile& profile, boost::asio::io_context&) {
    settings.source =
        source == "correlator" ? mao::services::EplSourceKind::kCorrelator : mao::services::EplSourceKind::kSimulated;
    settings = mao::services::validated(settings, profile);
    return [&](mao::service::ServiceShell& shell) { return mao::services::SensorBridgeService(shell, profile, settings); };
  });
}

#ifndef MAO_COMPOSITION_HOST  // mao-services runs run_sensor_bridge beside others
int main(int argc, char** argv) { return mao::services::run_sensor_bridge(argc, argv); }
#endif
