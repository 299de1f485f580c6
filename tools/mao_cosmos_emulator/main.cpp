// mao-cosmos-emulator: a COSMOS look-alike TCP server for tests and bench runs
// (see emulator.hpp for the protocol and the fault modes). Prints
// "listening <address>:<port>" as its first line, then logs every line it receives.
#include <CLI/CLI.hpp>

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <cstring>
#include <functional>
#include <iostream>
#include <optional>

#include "cli/parse.hpp"
#include "cli/number_option.hpp"
#include "dds_layer/clock.hpp"
#include "dds_layer/domain.hpp"
#include "dds_layer/endpoints.hpp"
#include "emulator.hpp"
#include "service/fault_message.hpp"

int main(int argc, char** argv) {
  CLI::App app{"mao-cosmos-emulator: emulates COSMOS (pushsub x/z, pullwte) on TCP, with fault modes"};
  mao::cosmos_emulator::EmulatorOptions o;
  double lifetime_s = 0.0;
  app.add_option("--bind", o.bind, "address to listen on")->capture_default_str();
  mao::cli::number_option(app, "--port", o.port, "TCP port (printed on stdout)",
                          {.min = 1, .max = 65535, .zero = "picks a free one"})->capture_default_str();
  const mao::cli::Range tau{.min = 1e-3, .max = 1e4, .unit = "s"};
  mao::cli::number_option(app, "--tau-x", o.tau_x_s, "first-order time constant of X", tau)->capture_default_str();
  mao::cli::number_option(app, "--tau-z", o.tau_z_s, "first-order time constant of Z", tau)->capture_default_str();
  const mao::cli::Range offset{.min = -1e4, .max = 1e4, .unit = "mm"};
  mao::cli::number_option(app, "--x-start", o.x_start_mm, "offset X COSMOS holds at start (e.g. left by a previous actuator run)", offset)->capture_default_str();
  mao::cli::number_option(app, "--z-start", o.z_start_mm, "offset Z COSMOS holds at start", offset)->capture_default_str();
  const mao::cli::Range elevation{.min = 0, .max = 90, .unit = "deg"};
  mao::cli::number_option(app, "--el-start", o.el_start_deg, "elevation at start", elevation)->capture_default_str();
  mao::cli::number_option(app, "--el-rate", o.el_rate_deg_s, "elevation rate",
                          {.min = -10, .max = 10, .unit = "deg/s", .zero = "the elevation stays"})->capture_default_str();
  mao::cli::number_option(app, "--el-min", o.el_min_deg, "lowest elevation", elevation)->capture_default_str();
  mao::cli::number_option(app, "--el-max", o.el_max_deg, "highest elevation", elevation)->capture_default_str();
  mao::cli::number_option(app, "--wind", o.wind_m_per_s, "wind speed in pullwte", {.min = 0, .max = 100, .unit = "m/s"})->capture_default_str();
  mao::cli::number_option(app, "--temperature", o.temperature_c, "temperature in pullwte", {.min = -80, .max = 60, .unit = "deg C"})->capture_default_str();
  const mao::cli::Range every{.min = 1, .max = 1e12, .zero = "off"};
  mao::cli::number_option(app, "--drop-after", o.drop_after, "close the connection instead of answering request N+1 (once)", every)->capture_default_str();
  mao::cli::number_option(app, "--drop-every", o.drop_every, "close the connection instead of answering every N-th request", every)->capture_default_str();
  mao::cli::number_option(app, "--delay-ms", o.delay_ms, "answer every request this late",
                          {.min = 0, .max = 600000, .unit = "ms", .zero = "at once"})->capture_default_str();
  mao::cli::number_option(app, "--garbage-every", o.garbage_every, "answer every N-th request with garbage", every)->capture_default_str();
  int faults_domain = -1;
  std::string telescope = "nobeyama45m", dds_config;
  mao::cli::number_option(app, "--faults-domain", faults_domain,
                          "follow mao_fault on this DDS domain and apply the scenario's cosmos-* faults (-1: off)",
                          {.min = -1, .max = mao::cli::kMaxDomainId})
      ->capture_default_str();
  app.add_option("--telescope", telescope, "telescope id of the faults followed (its DDS partition)")->capture_default_str();
  app.add_option("--dds-config", dds_config, "Cyclone DDS configuration file (default: CYCLONEDDS_URI, else loopback only)");
  mao::cli::number_option(app, "--lifetime", lifetime_s, "exit after this long",
                          {.min = 1e-3, .max = mao::cli::kMaxSeconds, .unit = "s", .zero = "run until SIGINT/SIGTERM"})
      ->capture_default_str();
  if (const auto code = mao::cli::parse_or_exit(app, argc, argv, "mao-cosmos-emulator", std::cout, std::cerr)) return *code;
  try {
    boost::asio::io_context io;
    mao::cosmos_emulator::Emulator emulator(io, o);
    std::cout << "listening " << o.bind << ":" << emulator.port() << std::endl;
    boost::asio::signal_set signals(io, SIGINT, SIGTERM);
    signals.async_wait([&](const boost::system::error_code&, int) { io.stop(); });
    boost::asio::steady_timer end(io);
    if (lifetime_s > 0.0) {
      end.expires_after(mao::cli::to_duration<std::chrono::steady_clock::duration>(lifetime_s, "--lifetime"));
      end.async_wait([&](const boost::system::error_code& ec) {
        if (!ec) {
          std::cout << "lifetime over" << std::endl;
          io.stop();
        }
      });
    }
    // Scenario faults from mao_fault, polled every 10 ms (Cyclone's threads never touch the server).
    std::optional<mao::dds_layer::Participant> participant;
    std::optional<mao::dds_layer::Reader<mao_msg_Fault>> fault_reader;
    mao::service::FaultBook book({});
    boost::asio::steady_timer poll(io);
    std::function<void()> poll_faults = [&] {
      fault_reader->take_each([&](const mao_msg_Fault& m) {
        // Only the cosmos-* kinds concern COSMOS; the others are not parsed here.
        const auto kind = mao::scenario::fault_kind_from(std::string(m.kind, strnlen(m.kind, sizeof m.kind)));
        if (!kind || mao::scenario::kind_spec(*kind).applier != mao::scenario::FaultApplier::kCosmosEmulator) return;
        if (book.accept(m) == mao::service::FaultBook::Heard::kNew) {
          std::cout << "fault " << book.faults().back().summary() << ": applied here" << std::endl;
        }
      });
      emulator.set_fault_conditions(mao::scenario::cosmos_conditions(book.faults(), book.scenario_time(mao::dds_layer::now_ns())));
      poll.expires_after(std::chrono::milliseconds(10));
      poll.async_wait([&](const boost::system::error_code& ec) {
        if (!ec) poll_faults();
      });
    };
    if (faults_domain >= 0) {
      std::cout << mao::dds_layer::configure_domain(static_cast<dds_domainid_t>(faults_domain), dds_config) << std::endl;
      participant.emplace(static_cast<dds_domainid_t>(faults_domain), telescope);
      fault_reader.emplace(*participant, mao::service::fault_qos());
      poll_faults();
    }
    io.run();
    std::cout << "stopped" << std::endl;
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "mao-cosmos-emulator: " << e.what() << std::endl;
    return 2;
  }
}
