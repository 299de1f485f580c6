// mao-actuator: the subreflector actuator as a DDS service.
#include <CLI/CLI.hpp>

#include <boost/asio/io_context.hpp>

#include "config/loader.hpp"
#include "services/mao_actuator/actuator_service.hpp"

int main(int argc, char** argv) {
  CLI::App app{"mao-actuator: subreflector actuator service (command in, drive state out)"};
  mao::service::ShellOptions shell_options;
  shell_options.component = "actuator";
  mao::services::ActuatorSettings settings;
  mao::service::ProfileOptions profile_options;
  mao::service::add_profile_options(app, profile_options);
  app.add_option("--drive-rate", settings.drive_rate_hz, "tick rate (drive integration, command watchdog), Hz; the drive is integrated exactly between ticks and commands")->capture_default_str();
  app.add_option("--state-rate", settings.state_rate_hz, "state publication rate, Hz")->capture_default_str();
  app.add_option("--command-deadline", settings.command_deadline_s,
                 "hold position when no command arrives within this, s (default 2 x the profile's interval)");
  mao::service::add_shell_options(app, shell_options);
  CLI11_PARSE(app, argc, argv);
  return mao::service::run_service_main("mao-actuator", [&] {
    const auto profile = mao::service::load_service_profile(profile_options);
    boost::asio::io_context io;
    mao::service::ServiceShell shell(io, shell_options);
    mao::services::ActuatorService service(
        shell, profile, settings, std::make_unique<mao::services::SimulatedDrive>(profile.time_constant_s));
    return shell.run();
  });
}
