// mao-sensor-bridge: the EPL sensor bridge as a DDS service. Source
// "simulated" (state, elevation, disturbance in) or "correlator" (VDIF over
// UDP in); EPL out on mao_epl either way.
#include "services/service_mains.hpp"
#include "cli/number_option.hpp"
#include "correlator/vdif.hpp"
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
  mao::cli::number_option(*sim, "--rate", settings.rate_hz, "EPL rate (default 1 / the profile's interval)",
                          {.min = 1e-3, .max = 10000, .unit = "Hz"});
  mao::cli::number_option(*sim, "--noise-sigma", settings.noise_sigma_m, "white EPL noise per radiator (1 sigma)",
                          {.min = 0, .max = 1, .unit = "m", .zero = "no noise"})->capture_default_str();
  mao::cli::number_option(*sim, "--seed", settings.seed, "noise seed", {.min = 0, .max = mao::cli::kMaxSeed})
      ->capture_default_str();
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
  mao::cli::number_option(*corr, "--epl-period", c.epl_period_s, "EPL period (default: the profile's sample interval)",
                          {.min = 1e-3, .max = 60, .unit = "s"});
  mao::cli::number_option(*corr, "--bin-channels", c.bin_channels, "channels averaged per bin",
                          {.min = 1, .max = mao::correlator::kValidChannels})->capture_default_str();
  const mao::cli::Range band{.min = mao::correlator::channel_frequency_hz(0),
                             .max = mao::correlator::channel_frequency_hz(mao::correlator::kValidChannels), .unit = "Hz"};
  mao::cli::number_option(*corr, "--freq-min", c.freq_min_hz, "lowest frequency used", band)->capture_default_str();
  mao::cli::number_option(*corr, "--freq-max", c.freq_max_hz, "highest frequency used", band)->capture_default_str();
  mao::cli::number_option(*corr, "--calibration-interval", c.calibration_interval_s,
                          "bandpass calibration retaken every (at least two EPL periods)",
                          {.min = 1e-3, .max = 86400, .unit = "s"})->capture_default_str();
  mao::cli::number_option(*corr, "--max-residual", c.max_residual_m, "a feed is invalid above this fit residual",
                          {.min = 1e-9, .max = 1, .unit = "m"})->capture_default_str();
  mao::cli::number_option(*corr, "--thread-id", c.thread_id, "VDIF thread id to accept (-1: any)",
                          {.min = -1, .max = 1023})->capture_default_str();
  mao::cli::number_option(*corr, "--vdif-max-skew", c.max_skew_s,
                          "VDIF time vs this host's clock: spectra further ahead are refused, periods further behind "
                          "are stale",
                          {.min = 0.02, .max = 10, .unit = "s", .zero = "max(2 EPL periods, 0.2 s)"})
      ->capture_default_str();
  mao::cli::number_option(*corr, "--min-coverage", c.min_coverage,
                          "share of the band's bins a feed needs in a period (partial spectra)", {.min = 1e-3, .max = 1})
      ->capture_default_str();
  mao::cli::number_option(*corr, "--counters-log-interval", settings.counters_log_interval_s,
                          "log the VDIF counters every", {.min = 0.01, .max = 86400, .unit = "s"})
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
