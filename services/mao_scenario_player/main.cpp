// mao-scenario-player: publishes a scenario's disturbance and elevation on DDS.
#include "services/service_mains.hpp"
#include "cli/number_option.hpp"
#include "config/loader.hpp"
#include "service/service_main.hpp"
#include "services/mao_scenario_player/scenario_player_service.hpp"

int mao::services::run_scenario_player(int argc, char** argv) {
  mao::service::ServiceProgram program("scenario-player",
                                      "mao-scenario-player: publishes a scenario file's disturbance and elevation");
  CLI::App& app = program.app;
  mao::services::ScenarioPlayerSettings settings;
  std::string scenario_name = "paper";
  app.add_option("--scenario", scenario_name, "scenario: embedded name or .toml path")->capture_default_str();
  mao::cli::number_option(app, "--rate", settings.rate_hz, "publication rate",
                          {.min = 0.01, .max = mao::cli::kMaxRateHz, .unit = "Hz"})->capture_default_str();
  mao::cli::number_option(app, "--speed", settings.speed, "scenario seconds per wall-clock second",
                          {.min = 1e-3, .max = 1e3})->capture_default_str();
  mao::cli::number_option(app, "--start-delay", settings.start_delay_s, "wait before the scenario's t = 0",
                          {.min = 0, .max = 86400, .unit = "s", .zero = "start at once"})->capture_default_str();
  mao::cli::number_option(app, "--lead-in", settings.lead_in_s,
                          "publish the scenario's t = 0 state (w, elevation) this long before its clock starts; "
                          "e.g. so the correlator's calibration, the EPL zero, is taken at that state",
                          {.min = 0, .max = mao::cli::kMaxPeriodSeconds, .unit = "s", .zero = "no lead-in"})
      ->capture_default_str();
  app.add_flag("--loop", settings.loop, "start again at the end instead of exiting");
  bool no_elevation = false;
  app.add_flag("--no-elevation", no_elevation,
               "do not publish the scenario's elevation (with COSMOS or its emulator, mao-actuator publishes it)");
  return program.run(argc, argv, [&](const mao::control::TelescopeProfile& profile, boost::asio::io_context&) {
    settings.publish_elevation = !no_elevation;
    auto scenario = mao::config::load_scenario(scenario_name, profile);
    settings = mao::services::validated(settings);
    return [&, scenario = std::move(scenario)](mao::service::ServiceShell& shell) mutable {
      return mao::services::ScenarioPlayerService(shell, profile, std::move(scenario), settings);
    };
  });
}

#ifndef MAO_COMPOSITION_HOST  // mao-services runs run_scenario_player beside others
int main(int argc, char** argv) { return mao::services::run_scenario_player(argc, argv); }
#endif
