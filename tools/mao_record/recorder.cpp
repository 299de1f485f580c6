#include "recorder.hpp"

#include <CLI/CLI.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <ostream>
#include <sstream>
#include <vector>

#include "cli/number_option.hpp"
#include "cli/parse.hpp"
#include "dds_layer/clock.hpp"
#include "dds_layer/domain.hpp"
#include "dds_layer/endpoints.hpp"
#include "dds_layer/observer.hpp"
#include "record_core.hpp"
#include "report/gnuplot.hpp"
#include "report/run_figure.hpp"

namespace mao::record {

namespace {

using dds_layer::now_ns;

namespace fs = std::filesystem;
namespace dl = dds_layer;


// The recorder's readers keep a deep history so that a burst between two
// takes is recorded, not overwritten (history depth matches any writer).
constexpr int kReaderDepth = 256;

}  // namespace

struct Recorder::Impl {
  Impl(const RecordOptions& o, std::ostream& l)
      : options(o),
        log(l),
        epl(o.out_dir / (std::string(dl::kTopicEpl) + ".csv")),
        elevation(o.out_dir / (std::string(dl::kTopicElevation) + ".csv")),
        homology(o.out_dir / (std::string(dl::kTopicHomology) + ".csv")),
        disturbance(o.out_dir / (std::string(dl::kTopicDisturbance) + ".csv")),
        command(o.out_dir / (std::string(dl::kTopicCommand) + ".csv")),
        state(o.out_dir / (std::string(dl::kTopicState) + ".csv")),
        telemetry(o.out_dir / (std::string(dl::kTopicTelemetry) + ".csv")),
        status(o.out_dir / (std::string(dl::kTopicStatus) + ".csv")),
        operator_command(o.out_dir / (std::string(dl::kTopicOperatorCommand) + ".csv")),
        operator_ack(o.out_dir / (std::string(dl::kTopicOperatorAck) + ".csv")),
        weather(o.out_dir / (std::string(dl::kTopicWeather) + ".csv")),
        fault(o.out_dir / (std::string(dl::kTopicFault) + ".csv")),
        run_csv(o.out_dir / "run.csv"),
        joiner(o.telescope_id, [this](const RunRow& row) { run_csv.write(row); }),
        observer(o.domain_id, o.telescope_id, "mao-record", l, kReaderDepth),
        flush_timer(observer.io()) {
    add<mao_msg_EplMeasurement>([this](const auto& s) {
      epl.write(s, now_ns());
      joiner.on_epl(s);
    });
    add<mao_msg_Elevation>([this](const auto& s) { elevation.write(s, now_ns()); });
    add<mao_msg_Weather>([this](const auto& s) { weather.write(s, now_ns()); });
    add<mao_msg_HomologyCorrection>([this](const auto& s) { homology.write(s, now_ns()); });
    add<mao_msg_Disturbance>([this](const auto& s) {
      disturbance.write(s, now_ns());
      joiner.on_disturbance(s);
    });
    add<mao_msg_SubreflectorCommand>([this](const auto& s) { command.write(s, now_ns()); });
    add<mao_msg_SubreflectorState>([this](const auto& s) {
      state.write(s, now_ns());
      joiner.on_state(s);
    });
    add<mao_msg_ControllerTelemetry>([this](const auto& s) {
      telemetry.write(s, now_ns());
      joiner.on_telemetry(s);
    });
    add<mao_msg_ComponentStatus>([this](const auto& s) { status.write(s, now_ns()); });
    add<mao_msg_OperatorCommand>([this](const auto& s) { operator_command.write(s, now_ns()); });
    add<mao_msg_OperatorAck>([this](const auto& s) { operator_ack.write(s, now_ns()); });
    // Latched: a recorder started late still gets every fault's latest state.
    add<mao_msg_Fault>([this](const auto& s) { fault.write(s, now_ns()); });
  }

  template <class T, class F>
  void add(F on_sample) {
    const char* name = dl::TopicTraits<T>::kName;
    observer.observe<T>({.sample = std::move(on_sample),
                         .incompatible_qos =
                             [this, name](std::uint32_t policy) {
                               log << "mao-record: warning: " << name << ": incompatible QoS (policy " << policy << ")\n";
                             }},
                        dl::topic_qos<T>());  // an observer: no deadline
  }

  void schedule_flush() {
    flush_timer.expires_after(std::chrono::seconds(1));
    flush_timer.async_wait([this](const boost::system::error_code& ec) {
      if (ec) return;
      flush();
      schedule_flush();
    });
  }

  void flush() {
    epl.flush();
    elevation.flush();
    homology.flush();
    disturbance.flush();
    command.flush();
    state.flush();
    telemetry.flush();
    status.flush();
    operator_command.flush();
    operator_ack.flush();
    weather.flush();
    fault.flush();
    run_csv.flush();
  }

  void run() {
    schedule_flush();
    observer.run(options.duration_s, options.handle_signals);
  }

  RecordCounts finish() {
    observer.take_all();  // what arrived after the loop stopped
    observer.close_readers();
    joiner.finish();
    RecordCounts c;
    c.topics = {dl::kTopicEpl,      dl::kTopicElevation, dl::kTopicHomology,
                dl::kTopicDisturbance, dl::kTopicCommand, dl::kTopicState,
                dl::kTopicTelemetry, dl::kTopicStatus,    dl::kTopicOperatorCommand,
                dl::kTopicOperatorAck, dl::kTopicWeather,  dl::kTopicFault};
    c.samples = {epl.samples(),     elevation.samples(),        homology.samples(),
                 disturbance.samples(), command.samples(),      state.samples(),
                 telemetry.samples(), status.samples(),         operator_command.samples(),
                 operator_ack.samples(), weather.samples(),    fault.samples()};
    c.rows = joiner.rows();
    c.unmatched_epl = joiner.unmatched_epl();
    c.unmatched_telemetry = joiner.unmatched_telemetry();
    c.shape_mismatches = joiner.shape_mismatches();
    c.radiators = joiner.radiators();
    c.axes = joiner.axes();
    // Close every file, then report the first error.
    std::string error;
    auto close = [&error](auto& file) {
      try {
        file.close();
      } catch (const std::exception& e) {
        if (error.empty()) error = e.what();
      }
    };
    close(epl);
    close(elevation);
    close(homology);
    close(disturbance);
    close(command);
    close(state);
    close(telemetry);
    close(status);
    close(operator_command);
    close(operator_ack);
    close(weather);
    close(fault);
    close(run_csv);
    if (!error.empty()) throw std::runtime_error(error);
    return c;
  }

  RecordOptions options;
  std::ostream& log;
  // Files and the joiner before the readers: the readers' callbacks use them.
  TopicCsv<mao_msg_EplMeasurement> epl;
  TopicCsv<mao_msg_Elevation> elevation;
  TopicCsv<mao_msg_HomologyCorrection> homology;
  TopicCsv<mao_msg_Disturbance> disturbance;
  TopicCsv<mao_msg_SubreflectorCommand> command;
  TopicCsv<mao_msg_SubreflectorState> state;
  TopicCsv<mao_msg_ControllerTelemetry> telemetry;
  TopicCsv<mao_msg_ComponentStatus> status;
  TopicCsv<mao_msg_OperatorCommand> operator_command;
  TopicCsv<mao_msg_OperatorAck> operator_ack;
  TopicCsv<mao_msg_Weather> weather;
  TopicCsv<mao_msg_Fault> fault;
  RunCsv run_csv;
  RunJoiner joiner;
  dl::Observer observer;
  boost::asio::steady_timer flush_timer;
};

Recorder::Recorder(const RecordOptions& options, std::ostream& log) {
  fs::create_directories(options.out_dir);
  impl_ = std::make_unique<Impl>(options, log);
}
Recorder::~Recorder() = default;
void Recorder::run() { impl_->run(); }
void Recorder::stop() { impl_->observer.stop(); }
RecordCounts Recorder::finish() { return impl_->finish(); }

void print_counts(std::ostream& out, const RecordCounts& c) {
  out << "samples per topic:\n";
  for (std::size_t i = 0; i < kTopicCount; ++i) {
    out << "  " << c.topics[i] << ": " << c.samples[i] << "\n";
  }
  out << "run.csv rows: " << c.rows << " (m = " << c.radiators << ", n = " << c.axes
      << "); unmatched EPL samples: " << c.unmatched_epl
      << ", unmatched telemetry: " << c.unmatched_telemetry
      << ", rows of another shape: " << c.shape_mismatches << "\n";
}

int run_mao_record(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CLI::App app{"mao-record: every mao topic to CSV files, and run.csv in mao-sim's layout"};
  RecordOptions options;
  options.handle_signals = true;
  int domain = 0;
  std::string dds_config;
  std::string out_dir;
  double duration_s = 0.0;
  bool plot = false;
  cli::number_option(app, "--domain", domain, "DDS domain id", {.min = 0, .max = cli::kMaxDomainId})->capture_default_str();
  app.add_option("--dds-config", dds_config,
                 "Cyclone DDS configuration file (default: CYCLONEDDS_URI, else loopback only)");
  app.add_option("--telescope", options.telescope_id, "telescope id (run.csv)")->capture_default_str();
  app.add_option("--out", out_dir, "output folder")->required();
  auto* duration = cli::number_option(app, "--duration", duration_s,
                                      "stop after this long (default: until SIGINT / SIGTERM)",
                                      {.min = 1e-3, .max = cli::kMaxSeconds, .unit = "s"});
  app.add_flag("--plot", plot, "draw run.csv with mao-sim's figure script (run.gp -> run.png)");
  if (const auto code = cli::parse_or_exit(app, argc, argv, "mao-record", out, err,
                                           [&] { cli::check_telescope_id(options.telescope_id); })) {
    return *code;
  }
  options.domain_id = static_cast<dds_domainid_t>(domain);
  options.out_dir = out_dir;
  if (*duration) options.duration_s = duration_s;

  std::unique_ptr<Recorder> recorder;
  try {
    err << "mao-record: " << dds_layer::configure_domain(options.domain_id, dds_config) << "\n";
    recorder = std::make_unique<Recorder>(options, err);
  } catch (const dds_layer::DdsError& e) {
    err << "mao-record: " << e.what() << "\n";
    return 5;
  } catch (const std::exception& e) {
    err << "mao-record: " << e.what() << "\n";
    return 3;
  }
  out << "mao-record: recording into " << out_dir << "; units: SI metres (as on the wire)"
      << std::endl;
  RecordCounts counts;
  try {
    recorder->run();
    counts = recorder->finish();
    recorder.reset();
  } catch (const std::exception& e) {
    err << "mao-record: " << e.what() << "\n";
    return 3;
  }
  print_counts(out, counts);
  out << "units: SI metres\n";
  if (plot) {
    if (counts.rows == 0) {
      err << "mao-record: --plot: run.csv has no rows, nothing to draw\n";
      return 3;
    }
    report::RunFigure figure;
    figure.title = "mao-record " + options.telescope_id;
    figure.length_unit = control::LengthUnit::kMetre;
    for (std::size_t i = 1; i <= counts.radiators; ++i) figure.radiator_names.push_back(std::to_string(i));
    for (std::size_t i = 1; i <= counts.axes; ++i) figure.axis_names.push_back(std::to_string(i));
    // u_bar is a profile's, not on the wire: no limit lines.
    figure.saturation_limit = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(counts.axes),
                                                        std::numeric_limits<double>::infinity());
    try {
      const fs::path script = options.out_dir / "run.gp";
      report::write_run_figure_script(script, "run.csv", "run.png", figure);
      report::run_gnuplot(script);
      out << "wrote " << (options.out_dir / "run.png").string() << "\n";
    } catch (const std::exception& e) {
      err << "mao-record: --plot: " << e.what() << "\n";
      return 3;
    }
  }
  if (counts.rows > 0) {
    out << "wrote " << (options.out_dir / "run.csv").string() << "\n";
  } else {
    out << "run.csv not written: no EPL sample was matched by its telemetry\n";
  }
  return 0;
}

}  // namespace mao::record
