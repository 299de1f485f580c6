// mao-scenario-player: publishes a scenario's disturbance and elevation on DDS.
#include <CLI/CLI.hpp>
#include <iostream>

#include <boost/asio/io_context.hpp>

#include "services/service_mains.hpp"
#include "cli/parse.hpp"
#include "config/loader.hpp"
#include "services/mao_scenario_player/scenario_player_service.hpp"

int mao::services::run_scenario_player(int argc, char** argv) {
  CLI::App app{"mao-scenario-player: publishes a scenario file's disturbance and elevation"};
  mao::service::ShellOptions shell_options;
  shell_options.service = "scenario-player";
  mao::services::ScenarioPlayerSettings settings;
  mao::service::ProfileOptions profile_options;
  std::string scenario_name = "paper";
  mao::service::add_profile_options(app, profile_options);
  app.add_option("--scenario", scenario_name, "scenario: embedded name or .toml path")->capture_default_str();
  app.add_option("--rate", settings.rate_hz, "publication rate, Hz")->capture_default_str();
  app.add_option("--speed", settings.speed, "scenario seconds per wall-clock second")->capture_default_str();
  app.add_option("--start-delay", settings.start_delay_s, "wait before the scenario's t = 0, s")->capture_default_str();
  app.add_option("--lead-in", settings.lead_in_s,
                 "publish the scenario's t = 0 state (w, elevation) this long before its clock starts, s; "
                 "e.g. so the correlator's calibration, the EPL zero, is taken at that state")
      ->capture_default_str();
  app.add_flag("--loop", settings.loop, "start again at the end instead of exiting");
  bool no_elevation = false;
  app.add_flag("--no-elevation", no_elevation,
               "do not publish the scenario's elevation (with COSMOS or its emulator, mao-actuator publishes it)");
  mao::service::add_shell_options(app, shell_options);
  if (const auto code = mao::cli::parse_or_exit(app, argc, argv, "mao-scenario-player", std::cout, std::cerr)) return *code;
  return mao::service::run_service_main("mao-scenario-player", [&] {
    settings.publish_elevation = !no_elevation;
    const auto profile = mao::service::load_service_profile(profile_options);
    auto scenario = mao::config::load_scenario(scenario_name, profile);
    settings = mao::services::validated(settings);  // before joining the DDS domain
    boost::asio::io_context io;
    mao::service::ServiceShell shell(io, shell_options);
    mao::services::ScenarioPlayerService service(shell, profile, std::move(scenario), settings);
    return shell.run();
  });
}

#ifndef MAO_COMPOSITION_HOST  // mao-services runs run_scenario_player beside others
int main(int argc, char** argv) { return mao::services::run_scenario_player(argc, argv); }
#endif
