#pragma once
// A service's program, the one sequence every mao-<name> follows (STYLE.md:
// parse its configuration, check it, join the domain, run until stopped):
//
//   1. its options: the profile's first, the service's own, the shell's last
//      (the order --help lists them in);
//   2. parsed: --help prints and exits 0, a bad option exits 2
//      (cli::parse_or_exit), after which `check` (if set) may refuse a
//      combination of options by throwing CLI::ValidationError;
//   3. under run_service_main (every later error: "mao-<name>: ..." on
//      stderr and its exit code, process_setup.hpp): the telescope profile is
//      loaded and `prepare(profile, io)` checks and builds everything the
//      service needs before it joins the DDS domain; it returns the function
//      that builds the service on its shell;
//   4. the ServiceShell joins the domain, `build(shell)` makes the service,
//      and the shell runs until SIGINT / SIGTERM / stop_all_services.
//
//   int run_controller(int argc, char** argv) {
//     service::ServiceProgram program("controller", "mao-controller: ...");
//     ControllerSettings settings;
//     program.app.add_option("--epl-deadline", settings.epl_deadline_s, "...");
//     return program.run(argc, argv, [&](const control::TelescopeProfile& profile, boost::asio::io_context&) {
//       settings = validated(settings, profile);
//       return [&](service::ServiceShell& shell) { return ControllerService(shell, profile, settings); };
//     });
//   }
//
// Included only by the services' main.cpp (services/service_mains.hpp).

#include <CLI/CLI.hpp>
#include <boost/asio/io_context.hpp>

#include <functional>
#include <iostream>
#include <string>
#include <utility>

#include "cli/parse.hpp"
#include "control/telescope_profile.hpp"
#include "service/process_setup.hpp"
#include "service/service_shell.hpp"

namespace mao::service {

class ServiceProgram {
 public:
  // `service`: the component's name ("controller", "sensor-bridge"); the
  // program is "mao-<service>". Adds --profile and --sample-interval.
  ServiceProgram(std::string service, std::string description) : app(std::move(description)) {
    shell_options.service = std::move(service);
    program_ = "mao-" + shell_options.service;
    add_profile_options(app, profile_options_);
  }

  CLI::App app;                // the service adds its own options here
  ShellOptions shell_options;  // --telescope, --domain, ... once parsed
  // Cross-option checks after parsing, before the profile is loaded; throw
  // CLI::ValidationError(option, why) ("mao-<name>: <option>: <why>", exit 2).
  std::function<void()> check;

  // Steps 1 to 4 above; returns the service's exit code.
  template <class Prepare>
  int run(int argc, char** argv, Prepare&& prepare) {
    add_shell_options(app, shell_options);
    if (const auto code = cli::parse_or_exit(app, argc, argv, program_.c_str(), std::cout, std::cerr, check)) {
      return *code;
    }
    return run_service_main(program_.c_str(), [&] {
      const control::TelescopeProfile profile = load_service_profile(profile_options_);
      boost::asio::io_context io;
      auto build = prepare(profile, io);
      ServiceShell shell(io, shell_options);
      [[maybe_unused]] auto service = build(shell);  // lives while the shell runs
      return shell.run();
    });
  }

 private:
  ProfileOptions profile_options_;
  std::string program_;
};

}  // namespace mao::service
