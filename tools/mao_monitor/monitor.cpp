#include "monitor.hpp"

#include <CLI/CLI.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <cmath>
#include <ostream>
#include <sstream>
#include <vector>

#include "cli/number_option.hpp"
#include "cli/parse.hpp"
#include "dds_layer/clock.hpp"
#include "dds_layer/domain.hpp"
#include "dds_layer/endpoints.hpp"
#include "dds_layer/observer.hpp"
#include "config/expected_option.hpp"
#include "monitor_core.hpp"
#include "service/expected.hpp"

namespace mao::monitor {

namespace {

using dds_layer::now_ns;

// A burst of up to this many samples between two takes is counted, not
// overwritten (dds_layer::Observer).
constexpr int kReaderDepth = 64;

}  // namespace

struct Monitor::Impl {
  Impl(const MonitorOptions& o, std::ostream& output)
      : options(o),
        out(output),
        state(o.telescope_id, o.deadline_ms.has_value()),
        observer(o.domain_id, o.telescope_id, "mao-monitor", std::cerr, kReaderDepth),
        report_timer(observer.io()) {
    state.expect(o.expected);
    const auto deadline = o.deadline_ms ? cli::to_duration<std::chrono::nanoseconds>(*o.deadline_ms * 1e-3, "--deadline-ms")
                                        : std::chrono::nanoseconds{0};
    add<mao_msg_EplMeasurement>(TopicId::kEpl, deadline, [this](const auto& s) { state.on_epl(s, now_ns()); });
    add<mao_msg_Elevation>(TopicId::kElevation, deadline, [this](const auto& s) { state.on_elevation(s, now_ns()); });
    add<mao_msg_HomologyCorrection>(TopicId::kHomology, deadline,
                                    [this](const auto& s) { state.on_homology(s, now_ns()); });
    add<mao_msg_Disturbance>(TopicId::kDisturbance, deadline,
                             [this](const auto& s) { state.on_disturbance(s, now_ns()); });
    add<mao_msg_SubreflectorCommand>(TopicId::kCommand, deadline,
                                     [this](const auto& s) { state.on_command(s, now_ns()); });
    add<mao_msg_SubreflectorState>(TopicId::kState, deadline, [this](const auto& s) { state.on_state(s, now_ns()); });
    add<mao_msg_ControllerTelemetry>(TopicId::kTelemetry, deadline,
                                     [this](const auto& s) { state.on_telemetry(s, now_ns()); });
    // Status and operator traffic are not periodic: no deadline.
    const std::chrono::nanoseconds none{0};
    add<mao_msg_ComponentStatus>(TopicId::kStatus, none, [this](const auto& s) { state.on_status(s, now_ns()); });
    add<mao_msg_OperatorCommand>(TopicId::kOperatorCommand, none,
                                 [this](const auto& s) { state.on_operator_command(s, now_ns()); });
    add<mao_msg_OperatorAck>(TopicId::kOperatorAck, none, [this](const auto& s) { state.on_operator_ack(s, now_ns()); });
    // Weather comes at the pullwte period (1 s by default), not the loop's: no deadline.
    add<mao_msg_Weather>(TopicId::kWeather, none, [this](const auto& s) { state.on_weather(s, now_ns()); });
  }

  template <class T, class F>
  void add(TopicId topic, std::chrono::nanoseconds deadline, F on_sample) {
    dds_layer::ReaderOn<T> on{.sample = std::move(on_sample)};
    if (deadline.count() > 0) {
      on.deadline_missed = [this, topic](std::uint32_t total) { state.on_deadline_missed(topic, total); };
    }
    on.incompatible_qos = [this, topic](std::uint32_t) { state.on_incompatible_qos(topic); };
    observer.observe<T>(std::move(on), dds_layer::topic_qos<T>(deadline));
  }

  void schedule_report() {
    report_timer.expires_at(report_timer.expiry() + interval());
    report_timer.async_wait([this](const boost::system::error_code& ec) {
      if (ec) return;
      report();
      if (options.once) {
        observer.stop();
        return;
      }
      schedule_report();
    });
  }

  void report() {
    const auto now = std::chrono::steady_clock::now();
    const double seconds = std::chrono::duration<double>(now - last_report).count();
    last_report = now;
    print_report(out, state.take_report(seconds, now_ns()));
  }

  std::chrono::steady_clock::duration interval() const {
    return cli::to_duration<std::chrono::steady_clock::duration>(options.interval_s, "--interval");
  }

  void run() {
    last_report = std::chrono::steady_clock::now();
    report_timer.expires_at(last_report);
    schedule_report();
    // When --duration ends: the partial last interval's report.
    observer.run(options.duration_s, options.handle_signals, [this] { report(); });
  }

  MonitorOptions options;
  std::ostream& out;
  MonitorState state;
  dds_layer::Observer observer;  // after the state its readers' handlers use
  boost::asio::steady_timer report_timer;
  std::chrono::steady_clock::time_point last_report{};
};

Monitor::Monitor(const MonitorOptions& options, std::ostream& out)
    : impl_(std::make_unique<Impl>(options, out)) {}
Monitor::~Monitor() = default;
void Monitor::run() { impl_->run(); }
void Monitor::stop() { impl_->observer.stop(); }

int run_mao_monitor(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CLI::App app{"mao-monitor: rates, latest values, deadline misses and latencies of every mao topic"};
  MonitorOptions options;
  options.handle_signals = true;
  int domain = 0;
  std::string dds_config;
  double deadline_ms = 0.0;
  double duration_s = 0.0;
  cli::number_option(app, "--domain", domain, "DDS domain id", {.min = 0, .max = cli::kMaxDomainId})->capture_default_str();
  app.add_option("--dds-config", dds_config,
                 "Cyclone DDS configuration file (default: CYCLONEDDS_URI, else loopback only)");
  app.add_option("--telescope", options.telescope_id, "telescope id")->capture_default_str();
  cli::number_option(app, "--interval", options.interval_s, "time between reports",
                     {.min = 1e-3, .max = cli::kMaxPeriodSeconds, .unit = "s"})
      ->capture_default_str();
  auto* deadline = cli::number_option(app, "--deadline-ms", deadline_ms,
                                      "request this deadline on the periodic topics and count misses "
                                      "(not shorter than the writers' offered deadline)",
                                      {.min = 0.01, .max = cli::kMaxPeriodSeconds * 1e3, .unit = "ms"});
  auto* duration = cli::number_option(app, "--duration", duration_s,
                                      "stop after this long (default: until SIGINT / SIGTERM)",
                                      {.min = 1e-3, .max = cli::kMaxSeconds, .unit = "s"});
  app.add_flag("--once", options.once, "print one report, then exit");
  config::ExpectedOption expected_option;
  expected_option.add_to(app);
  if (const auto code = cli::parse_or_exit(app, argc, argv, "mao-monitor", out, err,
                                           [&] { cli::check_telescope_id(options.telescope_id); })) {
    return *code;
  }
  try {
    options.expected = expected_option.resolve();
  } catch (const std::exception& e) {
    err << "mao-monitor: " << e.what() << "\n";
    return 2;
  }
  if (*deadline) options.deadline_ms = deadline_ms;
  if (*duration) options.duration_s = duration_s;
  options.domain_id = static_cast<dds_domainid_t>(domain);
  try {
    err << "mao-monitor: " << dds_layer::configure_domain(options.domain_id, dds_config) << "\n";
    Monitor monitor(options, out);
    monitor.run();
    return 0;
  } catch (const std::exception& e) {
    err << "mao-monitor: " << e.what() << "\n";
    return 5;
  }
}

}  // namespace mao::monitor
