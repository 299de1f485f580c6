// mao-services: a composition host. Runs any set of mao's services in one
// process, each as it runs alone - its own DDS participant, io_context
// thread, Dispatcher and logger (mao-<name>) - so the loop's samples go by
// Cyclone's local delivery instead of the network stack (README, "How a
// service is built"). A service's binary (mao-controller, ...) is the
// composition of one.
//
//   mao-services --run sensor-bridge,controller,actuator,homology
//       --profile nobeyama45m-paper-fast --domain 11 --enable
//       --actuator "--drive-rate 1000 --state-rate 1000"
//
// Every argument that is not --run or --<service> is given to every service
// (the shell's and the profile's options, which all services take); the
// value of --<service> is added to that service's only, split at spaces (a
// value with spaces: put it in the service's --config TOML file). After
// --for <service>, every argument up to the next --for is that service's
// own: the form for a command line split on blanks, as systemd splits
// $MAO_ARGS (mao-site writes a compose host's unit so:
//   --run controller,homology --for controller ARGS... --for homology ARGS...). SIGINT /
// SIGTERM stop every service; a service that exits with an error stops the
// others, and its code is the host's exit code (service_shell.hpp).
#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/signal_set.hpp>
#include <algorithm>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "service/service_shell.hpp"
#include "services/service_mains.hpp"

namespace {

using RunFunction = int (*)(int, char**);

const std::map<std::string, RunFunction>& services() {
  static const std::map<std::string, RunFunction> table = {
      {"actuator", &mao::services::run_actuator},
      {"controller", &mao::services::run_controller},
      {"homology", &mao::services::run_homology},
      {"scenario-player", &mao::services::run_scenario_player},
      {"sensor-bridge", &mao::services::run_sensor_bridge},
  };
  return table;
}

std::string service_names() {
  std::string names;
  for (const auto& [name, run] : services()) names += (names.empty() ? "" : ", ") + name;
  return names;
}

void usage(std::ostream& out) {
  out << "mao-services: runs several mao services in one process, each its own DDS participant and thread\n"
         "Usage: mao-services --run NAME[,NAME...] [--NAME \"OPTIONS\"]... [OPTIONS FOR EVERY SERVICE]\n"
         "  --run LIST         the services to run: "
      << service_names()
      << "\n"
         "  --NAME \"OPTIONS\"   options for that service only, split at spaces (see mao-NAME --help)\n"
         "  --for NAME ARGS... every argument up to the next --for is NAME's only (what mao-site writes)\n"
         "  anything else      given to every service: --profile, --sample-interval, --domain, --telescope,\n"
         "                     --dds-config, --log-level, --heartbeat, --enable, --standby, --cpus, ...\n"
         "SIGINT / SIGTERM stop every service; one that fails stops the others (its exit code is the host's).\n";
}

struct Composition {
  std::vector<std::string> run;                   // in --run order
  std::map<std::string, std::vector<std::string>> own;  // --NAME's and --for NAME's options
  std::map<std::string, std::string> given_as;          // "--NAME" or "--for NAME": how own[NAME] was given
  std::vector<std::string> shared;
};

std::vector<std::string> split_at_spaces(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

// Throws std::invalid_argument naming what was wrong.
Composition parse(int argc, char** argv) {
  Composition c;
  bool have_run = false;
  std::string section;  // after --for NAME: NAME
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(arg + ": needs a value");
      return argv[++i];
    };
    if (arg == "--run" || arg.rfind("--run=", 0) == 0) {
      const std::string list = arg == "--run" ? value() : arg.substr(6);
      have_run = true;
      std::size_t start = 0;
      while (start <= list.size()) {
        const std::size_t comma = std::min(list.find(',', start), list.size());
        const std::string name = list.substr(start, comma - start);
        if (services().count(name) == 0) {
          throw std::invalid_argument("--run: unknown service '" + name + "' (services: " + service_names() + ")");
        }
        if (std::find(c.run.begin(), c.run.end(), name) != c.run.end()) {
          throw std::invalid_argument("--run: " + name + " named twice (one live instance per component)");
        }
        c.run.push_back(name);
        start = comma + 1;
      }
    } else if (arg == "--for" || arg.rfind("--for=", 0) == 0) {
      section = arg == "--for" ? value() : arg.substr(6);
      if (services().count(section) == 0) {
        throw std::invalid_argument("--for: unknown service '" + section + "' (services: " + service_names() + ")");
      }
      c.own[section];
      c.given_as.emplace(section, "--for " + section);
    } else if (!section.empty()) {
      c.own[section].push_back(arg);
    } else if (arg.size() > 2 && services().count(arg.substr(2)) > 0) {
      const auto words = split_at_spaces(value());
      auto& own = c.own[arg.substr(2)];
      own.insert(own.end(), words.begin(), words.end());
      c.given_as.emplace(arg.substr(2), arg);
    } else {
      c.shared.push_back(arg);
    }
  }
  if (!have_run || c.run.empty()) throw std::invalid_argument("--run: name the services to run (" + service_names() + ")");
  for (const auto& [name, options] : c.own) {
    if (std::find(c.run.begin(), c.run.end(), name) == c.run.end()) {
      throw std::invalid_argument(c.given_as.at(name) + ": " + name + " is not in --run");
    }
  }
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      usage(std::cout);
      return 0;
    }
  }
  Composition composition;
  try {
    composition = parse(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "mao-services: " << e.what() << "\n";
    return 2;
  }

  // SIGINT / SIGTERM: every shell has its own signal set too; this one also
  // stops the shells not yet running (stop_all_services).
  boost::asio::io_context io;
  auto work = boost::asio::make_work_guard(io);
  boost::asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([](const boost::system::error_code& ec, int) {
    if (!ec) mao::service::stop_all_services();
  });

  std::mutex lock;
  int exit_code = 0;
  std::size_t running = composition.run.size();
  std::vector<std::thread> threads;
  for (const auto& name : composition.run) {
    std::vector<std::string> args{"mao-" + name};
    args.insert(args.end(), composition.shared.begin(), composition.shared.end());
    const auto& own = composition.own[name];
    args.insert(args.end(), own.begin(), own.end());
    threads.emplace_back([&, name, args = std::move(args)]() mutable {
      std::vector<char*> c_argv;
      for (auto& a : args) c_argv.push_back(a.data());
      c_argv.push_back(nullptr);
      const int code = services().at(name)(static_cast<int>(args.size()), c_argv.data());
      {
        const std::scoped_lock l(lock);
        if (code != 0 && exit_code == 0) {
          exit_code = code;
          std::cerr << "mao-services: " << name << " exited with code " << code << ": stopping the others\n";
          mao::service::stop_all_services();
        }
      }
      boost::asio::post(io, [&] {
        if (--running == 0) {
          signals.cancel();
          work.reset();
        }
      });
    });
  }
  io.run();
  for (auto& t : threads) t.join();
  return exit_code;
}
