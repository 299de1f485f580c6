// mao-sensor-bridge: the EPL sensor bridge as a DDS service (simulated source).
#include <CLI/CLI.hpp>

#include <boost/asio/io_context.hpp>

#include "config/loader.hpp"
#include "services/mao_sensor_bridge/sensor_bridge_service.hpp"

int main(int argc, char** argv) {
  CLI::App app{"mao-sensor-bridge: EPL sensor bridge service (simulated source: state, elevation, disturbance in; EPL out)"};
  mao::service::ShellOptions shell_options;
  shell_options.component = "sensor-bridge";
  mao::services::SensorBridgeSettings settings;
  mao::service::ProfileOptions profile_options;
  mao::service::add_profile_options(app, profile_options);
  app.add_option("--rate", settings.rate_hz, "EPL rate, Hz (default 1 / the profile's interval)");
  app.add_option("--noise-sigma", settings.noise_sigma_m, "white EPL noise per radiator, m (1 sigma)")->capture_default_str();
  app.add_option("--seed", settings.seed, "noise seed")->capture_default_str();
  app.add_flag("--without-scenario", settings.without_scenario,
               "no scenario player: take w = 0 and elevation 45 deg instead of waiting for them");
  mao::service::add_shell_options(app, shell_options);
  CLI11_PARSE(app, argc, argv);
  return mao::service::run_service_main("mao-sensor-bridge", [&] {
    const auto profile = mao::service::load_service_profile(profile_options);
    boost::asio::io_context io;
    mao::service::ServiceShell shell(io, shell_options);
    mao::services::SensorBridgeService service(shell, profile, settings);
    return shell.run();
  });
}
