#pragma once
// What a service's process sets up around its node (the ServiceShell,
// service_shell.hpp): the shell's and the profile's command-line options,
// SCHED_FIFO and memory locking, CPU affinity, the service's logger, joining
// the DDS domain (configuration and participant), and the exit codes of a
// service's main. A composition host (mao-services) runs several services'
// mains in one process, each on its own thread: the affinity and scheduling
// are the calling thread's (and the Cyclone threads it starts), the memory
// lock the process's.

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "control/telescope_profile.hpp"
#include "dds_layer/entity.hpp"

namespace mao::service {

struct ShellOptions {
  std::string service;             // "controller", "actuator", ...
  std::string telescope_id = "nobeyama45m";
  int domain_id = 0;
  std::string dds_config;            // empty: CYCLONEDDS_URI, else the embedded loopback config
  std::string log_level = "info";
  double heartbeat_s = 0.5;
  bool start_enabled = false;        // enable at start-up (simulations, tests)
  // --standby: hot standby. A later instance of a component that is live
  // waits in STANDBY instead of FAULT, and enables itself (with --enable)
  // once the earlier one is gone (LOST or SHUTDOWN).
  bool hot_standby = false;
  int realtime_priority = 0;         // > 0: SCHED_FIFO at this priority, memory locked
  std::string cpus;                  // --cpus: "" = any; else e.g. "1" or "0,2-3" (service/cpu_affinity.hpp)
  // --max-clock-skew: how far ahead of this host's clock a sample's source
  // time may be (clocks synchronised to better than this), s; every input's
  // safety::SampleGate uses it (README, "Safety").
  double max_clock_skew_s = 0.05;
};

// Puts the calling process under SCHED_FIFO at `priority` (1..99) and locks
// its memory, before any thread is started so that Cyclone's threads inherit
// it. Throws std::runtime_error naming the option and the system's reason.
void enter_realtime(int priority);

// Adds --telescope, --domain, --dds-config, --log-level, --heartbeat, --enable,
// --realtime-priority, --cpus, --max-clock-skew.
void add_shell_options(CLI::App& app, ShellOptions& options);

// The telescope profile every service loads: --profile, and --sample-interval
// to override the profile's loop period (from which every deadline follows:
// EPL offered 1.25 T, requested 1.5 T; commands offered 1.5 T, requested 2 T).
struct ProfileOptions {
  std::string profile = "nobeyama45m-paper";
  std::optional<double> sample_interval_s;  // not given: the profile's; given, it must be finite and > 0
};
void add_profile_options(CLI::App& app, ProfileOptions& options);
// Throws config::ConfigError / std::invalid_argument naming the bad value.
control::TelescopeProfile load_service_profile(const ProfileOptions& options);

// Throws std::invalid_argument "<option> <value>: must be > 0" unless value
// is finite and > 0.
void require_positive(double value, const char* option);

// A service's main after option parsing: runs `body` (load configuration,
// build the shell and the service, run) and turns every error into a message
// "<program>: ..." on stderr and exit code 2; a refusal by DDS Security (the
// participant's identity, or an endpoint its permissions do not grant) exit
// code kExitRefusedBySecurity.
int run_service_main(const char* program, const std::function<int()>& body);

// Exit codes of a service (README, "Every service has the same shell"):
// 0 stopped cleanly, 2 refused at start (bad option or configuration), 3
// its lifecycle was in FAULT when it stopped, 4 refused by DDS Security.
inline constexpr int kExitFault = 3;
inline constexpr int kExitRefusedBySecurity = 4;

// The service's logger, "mao-<service>" at --log-level (stderr). Throws
// std::invalid_argument naming a bad level.
std::shared_ptr<spdlog::logger> make_service_logger(const ShellOptions& options);

// Joins the DDS domain as a service: checks --domain, pins to --cpus and
// enters --realtime-priority (before Cyclone starts its threads, so that they
// inherit both), configures the domain (dds_layer::configure_domain, logged)
// and returns the participant in the telescope's partition.
dds_layer::Participant join_domain(const ShellOptions& options, spdlog::logger& log);

}  // namespace mao::service
