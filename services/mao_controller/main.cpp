// mao-controller: the AWPI controller as a DDS service.
#include "services/service_mains.hpp"
#include "cli/number_option.hpp"
#include "mao.h"
#include "config/loader.hpp"
#include "service/service_main.hpp"
#include "services/mao_controller/controller_service.hpp"

int mao::services::run_controller(int argc, char** argv) {
  mao::service::ServiceProgram program(
      "controller", "mao-controller: AWPI controller service (EPL + homology in, subreflector command out)");
  CLI::App& app = program.app;
  mao::services::ControllerSettings settings;
  mao::cli::number_option(app, "--epl-deadline", settings.epl_deadline_s,
                          "EPL samples must arrive within this (default 1.5 x the profile's interval)",
                          {.min = 1e-4, .max = mao::cli::kMaxPeriodSeconds, .unit = "s"});
  mao::cli::number_option(app, "--homology-max-age", settings.homology_max_age_s,
                          "largest |t_EPL - t_homology| accepted", {.min = 1e-3, .max = 86400, .unit = "s"})
      ->capture_default_str();
  app.add_flag("--dry-run", settings.dry_run, "compute and publish telemetry, send no command");
  mao::cli::number_option(app, "--min-radiators", settings.min_radiators,
                          "fewer valid radiators than this hold the loop (default: axes + 1 when there are more "
                          "radiators than axes, else the axis count; at most the profile's radiators)",
                          {.min = 1, .max = mao_msg_kMaxRadiators});
  mao::cli::number_option(app, "--actuator-state-max-age", settings.actuator_state_max_age_s,
                          "the actuator's state may be this old (2 to 100 loop periods); older: hold, tracking the "
                          "drive's target, then start again from it",
                          {.min = 1e-4, .max = mao::cli::kMaxPeriodSeconds, .unit = "s", .zero = "5 x the interval"});
  mao::cli::number_option(app, "--epl-takeover", settings.epl_takeover_s,
                          "another EPL writer is followed only once the current one is gone (LOST, shut down), "
                          "accepted (maoctl accept-writer) or silent this long",
                          {.min = 1e-3, .max = mao::cli::kMaxPeriodSeconds, .unit = "s", .zero = "3 heartbeats"});
  mao::cli::number_option(app, "--state-takeover", settings.state_takeover_s, "the same for the actuator's state",
                          {.min = 1e-3, .max = mao::cli::kMaxPeriodSeconds, .unit = "s", .zero = "3 heartbeats"});
  mao::cli::number_option(app, "--homology-takeover", settings.homology_takeover_s,
                          "the same for the homology correction",
                          {.min = 1e-3, .max = mao::cli::kMaxPeriodSeconds, .unit = "s", .zero = "3 heartbeats"});
  std::string offset_schedule;
  app.add_option("--epl-offset-schedule", offset_schedule,
                 "TOML file of timed per-radiator EPL offsets (the manual focus offset schedule)");
  return program.run(argc, argv, [&](const mao::control::TelescopeProfile& profile, boost::asio::io_context&) {
    if (!offset_schedule.empty()) settings.offset_schedule = mao::config::load_offset_schedule(offset_schedule, profile);
    settings.heartbeat_s = program.shell_options.heartbeat_s;
    settings = mao::services::validated(settings, profile);
    return [&](mao::service::ServiceShell& shell) { return mao::services::ControllerService(shell, profile, settings); };
  });
}

#ifndef MAO_COMPOSITION_HOST  // mao-services runs run_controller beside others
int main(int argc, char** argv) { return mao::services::run_controller(argc, argv); }
#endif
