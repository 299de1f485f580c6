// mao-actuator: the subreflector actuator as a DDS service.
#include <cmath>
#include <iostream>
#include <stdexcept>

#include "services/service_mains.hpp"
#include "cli/number_option.hpp"
#include "config/loader.hpp"
#include "service/service_main.hpp"
#include "services/mao_actuator/actuator_service.hpp"
#include "services/mao_actuator/cosmos_backend.hpp"

namespace {

struct BackendOptions {
  std::string backend = "simulated";
  std::string cosmos_host = "127.0.0.1";
  std::uint16_t cosmos_port = 11111;
  double cosmos_timeout_s = 1.0;
  double weather_interval_s = 1.0;
  bool dry_run = false;
  std::string state_file;  // "": kDefaultStateDir/<telescope>-cosmos-offsets
  std::string sim_state_file;  // "": the simulated drive starts at 0
  bool assume_zero = false;
  bool publish_elevation = false, no_publish_elevation = false;
};

std::chrono::milliseconds checked_ms(double s, const char* option) {
  if (!std::isfinite(s) || s < 0.001 || s > 3600.0) {
    throw std::invalid_argument(std::string(option) + " " + std::to_string(s) + ": must be 0.001 .. 3600 s");
  }
  return std::chrono::milliseconds(std::lround(s * 1e3));
}

// Where the COSMOS offsets are kept by default (deploy: a directory the
// actuator's user may write, e.g. systemd's StateDirectory=mao).
constexpr const char* kDefaultStateDir = "/var/lib/mao";

}  // namespace

int mao::services::run_actuator(int argc, char** argv) {
  mao::service::ServiceProgram program("actuator",
                                      "mao-actuator: subreflector actuator service (command in, drive state out)");
  CLI::App& app = program.app;
  const mao::service::ShellOptions& shell_options = program.shell_options;
  mao::services::ActuatorSettings settings;
  BackendOptions b;
  mao::cli::number_option(app, "--drive-rate", settings.drive_rate_hz, "tick rate (drive integration, command watchdog); the drive is integrated exactly between ticks and commands",
                          {.min = 0.1, .max = mao::cli::kMaxRateHz, .unit = "Hz"})->capture_default_str();
  mao::cli::number_option(app, "--state-rate", settings.state_rate_hz, "state publication rate, at most --drive-rate",
                          {.min = 0.1, .max = mao::cli::kMaxRateHz, .unit = "Hz"})->capture_default_str();
  mao::cli::number_option(app, "--command-deadline", settings.command_deadline_s,
                          "hold position when no command arrives within this (default 2 x the profile's interval)",
                          {.min = 1e-4, .max = mao::cli::kMaxPeriodSeconds, .unit = "s"});
  mao::cli::number_option(app, "--command-takeover", settings.command_takeover_s,
                          "another controller's commands are followed only once the current one is gone (LOST, shut "
                          "down), accepted (maoctl accept-writer) or silent this long",
                          {.min = 1e-3, .max = mao::cli::kMaxPeriodSeconds, .unit = "s", .zero = "3 heartbeats"});
  app.add_option("--sim-state-file", b.sim_state_file,
                 "simulated drive: keep its position and target in this file and resume from it after a restart "
                 "(as a real drive holds its position); default: start at 0");
  app.add_option("--backend", b.backend, "drive: simulated (first-order model) or cosmos (pushsub to COSMOS over TCP)")
      ->capture_default_str()
      ->check(CLI::IsMember({"simulated", "cosmos"}));
  auto* host = app.add_option("--cosmos-host", b.cosmos_host, "COSMOS host (cosmos backend)")->capture_default_str();
  auto* port = mao::cli::number_option(app, "--cosmos-port", b.cosmos_port, "COSMOS TCP port (cosmos backend)",
                                       {.min = 1, .max = 65535})->capture_default_str();
  auto* timeout = mao::cli::number_option(app, "--cosmos-timeout", b.cosmos_timeout_s,
                                          "COSMOS connect and reply timeout; a late reply drops the link (cosmos backend)",
                                          {.min = 0.001, .max = mao::cli::kMaxPeriodSeconds, .unit = "s"})
                      ->capture_default_str();
  auto* weather = mao::cli::number_option(app, "--weather-interval", b.weather_interval_s,
                                          "pullwte period (cosmos backend)",
                                          {.min = 0.1, .max = 86400, .unit = "s", .zero = "never"})->capture_default_str();
  auto* dry = app.add_flag("--dry-run", b.dry_run,
                           "cosmos backend: limits applied, logged and counted, nothing sent to COSMOS");
  auto* state = app.add_option("--cosmos-state-file", b.state_file,
                               std::string("COSMOS's offsets, restored at start and written atomically on every "
                                           "confirmation (cosmos backend; default ") +
                                   kDefaultStateDir + "/<telescope>-cosmos-offsets); without it the actuator "
                                                      "sends nothing until `maoctl confirm-offsets`");
  auto* zero = app.add_flag("--cosmos-assume-zero", b.assume_zero,
                            "cosmos backend: COSMOS holds 0, 0 now (a fresh emulator only): taken as a confirmation, "
                            "logged, written to the state file");
  auto* pe = app.add_flag("--publish-elevation", b.publish_elevation,
                          "publish COSMOS's elevation on mao_elevation (default with --backend cosmos)");
  auto* npe = app.add_flag("--no-publish-elevation", b.no_publish_elevation,
                           "do not publish COSMOS's elevation (a scenario player publishes it)");
  pe->excludes(npe);
  program.check = [&] {
    if (b.backend == "cosmos") return;
    for (const CLI::Option* o : {host, port, timeout, weather, dry, state, zero, pe, npe}) {
      if (o->count() > 0) throw CLI::ValidationError(o->get_name(), "only with --backend cosmos");
    }
  };
  return program.run(argc, argv, [&](const mao::control::TelescopeProfile& profile, boost::asio::io_context& io) {
    const bool cosmos = b.backend == "cosmos";
    settings.publish_elevation = cosmos && !b.no_publish_elevation;
    // Everything is checked, and the drive built, before the service joins the DDS domain.
    settings.heartbeat_s = program.shell_options.heartbeat_s;
    settings = mao::services::validated(settings, profile);
    std::unique_ptr<mao::services::DriveBackend> drive;
    if (cosmos) {
      if (profile.length_unit == mao::control::LengthUnit::kArbitrary) {
        throw std::invalid_argument("--backend cosmos: profile " + profile.name +
                                    " has length_unit \"arbitrary\"; COSMOS needs a profile in physical units "
                                    "(e.g. --profile nobeyama45m-2024)");
      }
      mao::services::CosmosDriveOptions o;
      o.client.host = b.cosmos_host;
      o.client.port = b.cosmos_port;
      o.client.connect_timeout = o.client.exchange_timeout = checked_ms(b.cosmos_timeout_s, "--cosmos-timeout");
      o.dry_run = b.dry_run;
      o.weather_interval_s = b.weather_interval_s;
      o.telescope_id = shell_options.telescope_id;
      o.state_file = !b.state_file.empty()
                         ? b.state_file
                         : std::string(kDefaultStateDir) + "/" + shell_options.telescope_id + "-cosmos-offsets";
      o.assume_zero = b.assume_zero;
      o.link_at_start = false;  // the service opens it once it may talk to COSMOS (ActuatorService::tick)
      o.dispatcher = &mao::dds_layer::Dispatcher::of(io);  // the service's (README, "Threading")
      drive = std::make_unique<mao::services::CosmosDrive>(io, profile,
                                                           mao::config::metres_per_unit(profile.length_unit), o);
    } else {
      if (b.sim_state_file.empty()) {
        drive = std::make_unique<mao::services::SimulatedDrive>(profile.time_constant_s);
      } else {
        // The simulated mechanics hold their position across a restart, as a real drive does.
        const Eigen::Index n = profile.axis_count();
        Eigen::VectorXd p = Eigen::VectorXd::Zero(n), t = Eigen::VectorXd::Zero(n);
        const std::string why = mao::node::load_simulated_drive_state(b.sim_state_file, n, p, t);
        std::cout << (why.empty() ? "simulated drive resumes from " + b.sim_state_file : why + ": starting at 0")
                  << std::endl;
        drive = std::make_unique<mao::services::SimulatedDrive>(profile.time_constant_s, p, t, b.sim_state_file);
      }
    }
    return [&, drive = std::move(drive)](mao::service::ServiceShell& shell) mutable {
      return mao::services::ActuatorService(shell, profile, settings, std::move(drive));
    };
  });
}

#ifndef MAO_COMPOSITION_HOST  // mao-services runs run_actuator beside others
int main(int argc, char** argv) { return mao::services::run_actuator(argc, argv); }
#endif
