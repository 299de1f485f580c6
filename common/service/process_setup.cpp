#include "service/process_setup.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <iostream>
#include <sched.h>
#include <stdexcept>
#include <sys/mman.h>

#include "cli/number_option.hpp"
#include "config/loader.hpp"
#include "dds_layer/dds_error.hpp"
#include "dds_layer/domain.hpp"
#include "mao.h"
#include "service/cpu_affinity.hpp"

namespace mao::service {

dds_layer::Participant join_domain(const ShellOptions& o, spdlog::logger& log) {
  if (o.domain_id < 0 || o.domain_id > 230) {
    throw std::invalid_argument("--domain " + std::to_string(o.domain_id) + ": must be 0..230");
  }
  const auto domain = static_cast<dds_domainid_t>(o.domain_id);
  if (!o.cpus.empty()) {  // before Cyclone starts its threads, so that they inherit it
    set_cpu_affinity(parse_cpu_list(o.cpus));
    log.info("pinned to CPUs {}", o.cpus);
  }
  if (o.realtime_priority > 0) {
    enter_realtime(o.realtime_priority);
    log.info("SCHED_FIFO priority {}, memory locked", o.realtime_priority);
  }
  log.info("{}", dds_layer::configure_domain(domain, o.dds_config));
  return dds_layer::Participant(domain, o.telescope_id);
}

std::shared_ptr<spdlog::logger> make_service_logger(const ShellOptions& o) {
  auto logger = spdlog::stderr_color_mt("mao-" + o.service);
  const auto level = spdlog::level::from_str(o.log_level);
  if (level == spdlog::level::off && o.log_level != "off") {
    throw std::invalid_argument("--log-level " + o.log_level +
                                ": must be trace, debug, info, warn, error, critical or off");
  }
  logger->set_level(level);
  logger->set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ [%n] %v");
  return logger;
}

void enter_realtime(int priority) {
  const std::string option = "--realtime-priority " + std::to_string(priority);
  const int lo = sched_get_priority_min(SCHED_FIFO), hi = sched_get_priority_max(SCHED_FIFO);
  if (priority < lo || priority > hi) {
    throw std::invalid_argument(option + ": must be " + std::to_string(lo) + ".." + std::to_string(hi));
  }
  sched_param param{};
  param.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &param) != 0) {
    throw std::runtime_error(option + ": SCHED_FIFO refused: " + std::strerror(errno) +
                             " (needs CAP_SYS_NICE or an rtprio limit, see limits.conf)");
  }
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    throw std::runtime_error(option + ": locking memory refused: " + std::strerror(errno) +
                             " (needs CAP_IPC_LOCK or a memlock limit)");
  }
}

void add_shell_options(CLI::App& app, ShellOptions& o) {
  app.add_option("--telescope", o.telescope_id, "telescope id (its DDS partition)")->capture_default_str();
  cli::number_option(app, "--domain", o.domain_id, "DDS domain id", {.min = 0, .max = cli::kMaxDomainId})
      ->capture_default_str();
  app.add_option("--dds-config", o.dds_config,
                 "Cyclone DDS XML configuration file, or several separated by commas, merged in order "
                 "(the network's, then a DDS Security identity's); default: CYCLONEDDS_URI, else the built-in "
                 "loopback-only configuration");
  app.add_option("--log-level", o.log_level, "trace, debug, info, warn, error")->capture_default_str();
  cli::number_option(app, "--heartbeat", o.heartbeat_s, "status heartbeat period", {.min = 0.01, .max = 60.0, .unit = "s"})
      ->capture_default_str();
  app.add_flag("--enable", o.start_enabled, "go to ENABLED at start-up");
  app.add_flag("--standby", o.hot_standby,
               "hot standby: while another instance of this component is live, wait in STANDBY (not FAULT); "
               "with --enable, enable once it is gone");
  cli::number_option(app, "--realtime-priority", o.realtime_priority,
                     "run under SCHED_FIFO at this priority with memory locked",
                     {.min = 1, .max = 99, .zero = "normal scheduling"})
      ->capture_default_str();
  app.add_option("--cpus", o.cpus,
                 "run on these CPUs only, e.g. 1 or 0,2-3 (the loop's path - sensor bridge, controller, actuator - "
                 "on one core crosses no CPU per hop); default: any");
  cli::number_option(app, "--max-clock-skew", o.max_clock_skew_s,
                     "largest clock offset allowed between hosts: a sample stamped further ahead of this host's "
                     "clock is refused and counted",
                     {.min = 0.0, .max = 10.0, .unit = "s", .zero = "no sample may be stamped ahead of this host's clock"})
      ->capture_default_str();
  // Every option can come from a TOML file too (key = option name without
  // the dashes); unknown keys are errors. Command-line values win.
  app.set_config("--config", "", "service configuration file (TOML, keys = option names)");
  app.allow_config_extras(false);
}

void require_positive(double value, const char* option) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw std::invalid_argument(std::string(option) + " " + std::to_string(value) + ": must be > 0");
  }
}

int run_service_main(const char* program, const std::function<int()>& body) {
  try {
    return body();
  } catch (const config::ConfigError& e) {
    std::cerr << program << ": configuration error: " << e.what() << "\n";
  } catch (const dds_layer::DdsError& e) {
    std::cerr << program << ": " << e.what() << "\n";
    if (dds_layer::refused_by_security(e)) return kExitRefusedBySecurity;
  } catch (const std::exception& e) {
    std::cerr << program << ": " << e.what() << "\n";
  }
  return 2;
}

void add_profile_options(CLI::App& app, ProfileOptions& o) {
  app.add_option("--profile", o.profile, "telescope profile: embedded name or .toml path")->capture_default_str();
  cli::number_option(app, "--sample-interval", o.sample_interval_s,
                     "loop period T: the EPL interval all deadlines follow (default: the profile's)",
                     {.min = 1e-4, .max = 60.0, .unit = "s"});
}

control::TelescopeProfile load_service_profile(const ProfileOptions& o) {
  // Checked before the profile is read: an explicit 0 is refused by name
  // (leaving the option out is how to keep the profile's).
  if (o.sample_interval_s) require_positive(*o.sample_interval_s, "--sample-interval");
  auto profile = config::load_profile(o.profile);
  if (o.sample_interval_s) profile.sample_interval_s = *o.sample_interval_s;
  // The topics' arrays have fixed capacities (idl/mao.idl); a larger profile
  // would not fit its samples.
  if (profile.radiator_count() > mao_msg_kMaxRadiators || profile.axis_count() > mao_msg_kMaxAxes) {
    throw std::invalid_argument("--profile " + o.profile + ": " + std::to_string(profile.radiator_count()) +
                                " radiators and " + std::to_string(profile.axis_count()) +
                                " axes; the DDS topics carry at most " + std::to_string(mao_msg_kMaxRadiators) +
                                " radiators and " + std::to_string(mao_msg_kMaxAxes) +
                                " axes (kMaxRadiators, kMaxAxes in idl/mao.idl)");
  }
  return profile;
}

}  // namespace mao::service
