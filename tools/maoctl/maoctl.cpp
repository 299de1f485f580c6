#include "maoctl.hpp"

#include "cli/parse.hpp"
#include "dds_layer/names.hpp"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iomanip>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "cli/number_check.hpp"
#include "cli/parse.hpp"
#include "dds_layer/clock.hpp"
#include "dds_layer/domain.hpp"
#include "dds_layer/entity.hpp"
#include "dds_layer/events.hpp"
#include "dds_layer/qos.hpp"
#include "dds_layer/topics.hpp"

namespace mao::maoctl {

namespace {

using cli::number_above;
using dds_layer::now_ns;

using std::chrono::milliseconds;
using std::chrono::steady_clock;

template <std::size_t N>
void copy_name(char (&field)[N], const std::string& value, const char* what) {
  if (value.size() >= N) {
    throw std::invalid_argument(std::string(what) + " '" + value + "' is longer than " +
                                std::to_string(N - 1) + " characters");
  }
  std::memset(field, 0, N);
  std::memcpy(field, value.data(), value.size());
}

template <std::size_t N>
std::string field_string(const char (&field)[N]) {
  return std::string(field, strnlen(field, N));
}


}  // namespace

std::uint64_t next_command_id() {
  static std::atomic<std::uint32_t> counter{0};
  const auto pid = static_cast<std::uint64_t>(static_cast<std::uint32_t>(::getpid()));
  return pid << 32 | static_cast<std::uint64_t>(++counter);
}

std::string default_issuer() {
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0) std::strcpy(host, "unknown");
  std::string issuer = std::string("maoctl@") + host;
  if (issuer.size() > 31) issuer.resize(31);  // OperatorCommand.issuer is a string<31>
  return issuer;
}

const char* to_string(mao_msg_LifecycleState state) noexcept { return dds_layer::name(state); }

const char* to_string(mao_msg_OperatorCommandKind kind) noexcept {
  switch (kind) {
    case mao_msg_CMD_ENABLE: return "enable";
    case mao_msg_CMD_DISABLE: return "disable";
    case mao_msg_CMD_RECOVER: return "recover";
    case mao_msg_CMD_RESET: return "reset";
    case mao_msg_CMD_SET_GAINS: return "gains";
    case mao_msg_CMD_SET_EPL_OFFSET: return "epl-offset";
    case mao_msg_CMD_SET_DRY_RUN: return "dry-run";
    case mao_msg_CMD_STATUS: return "status";
    case mao_msg_CMD_CONFIRM_OFFSETS: return "confirm-offsets";
  }
  return "?";
}

const char* to_string(mao_msg_AckResult result) noexcept { return dds_layer::name(result); }

int exit_code(CommandOutcome outcome) noexcept {
  switch (outcome) {
    case CommandOutcome::kCompleted: return 0;
    case CommandOutcome::kRejected: return 3;
    case CommandOutcome::kTimeout: return 4;
  }
  return 4;
}

std::string format_ack(const mao_msg_OperatorAck& ack) {
  std::string line = field_string(ack.component) + ": " + to_string(ack.result);
  const std::string reason = field_string(ack.reason);
  if (!reason.empty()) line += ": " + reason;
  return line;
}

CommandResult send_command(const Connection& connection, const CommandRequest& request,
                           const std::function<void(const mao_msg_OperatorAck&)>& on_ack) {
  namespace dl = dds_layer;
  constexpr std::size_t kMaxValues = sizeof(mao_msg_OperatorCommand::values) / sizeof(double);
  if (request.values.size() > kMaxValues) {
    throw std::invalid_argument("at most " + std::to_string(kMaxValues) + " values, got " +
                                std::to_string(request.values.size()));
  }
  mao_msg_OperatorCommand command{};
  copy_name(command.telescope_id, connection.telescope_id, "telescope id");
  copy_name(command.component, request.component, "component");
  copy_name(command.issuer, request.issuer.empty() ? default_issuer() : request.issuer, "issuer");
  command.command_id = request.command_id != 0 ? request.command_id : next_command_id();
  command.kind = request.kind;
  command.value_count = static_cast<std::uint16_t>(request.values.size());
  std::copy(request.values.begin(), request.values.end(), command.values);

  CommandResult result;
  result.command_id = command.command_id;
  const bool everyone = request.component == "*";

  boost::asio::io_context io;
  boost::asio::steady_timer deadline(io, request.timeout);
  std::uint32_t command_readers = 0;
  std::uint32_t ack_writers = 0;
  bool finished = false;

  std::unique_ptr<dl::Writer<mao_msg_OperatorCommand>> writer;
  std::unique_ptr<dl::Reader<mao_msg_OperatorAck>> ack_reader;

  auto try_send = [&] {
    if (result.sent || command_readers == 0 || ack_writers == 0 || !writer) return;
    const dds_return_t rc = writer->write(command);
    if (rc != DDS_RETCODE_OK) {
      result.reason = std::string("writing the command failed: ") + dds_strretcode(rc);
      finished = true;
      io.stop();
      return;
    }
    result.sent = true;
  };
  auto take_acks = [&] {
    if (!ack_reader || finished) return;
    ack_reader->take_each([&](const mao_msg_OperatorAck& ack) {
      if (finished || ack.command_id != command.command_id) return;
      if (field_string(ack.telescope_id) != connection.telescope_id) return;
      if (!everyone && field_string(ack.component) != request.component) return;
      result.acks.push_back(ack);
      if (on_ack) on_ack(ack);
      if (everyone) return;  // collect until the timeout
      if (ack.result == mao_msg_ACK_REJECTED) {
        result.outcome = CommandOutcome::kRejected;
        result.reason = field_string(ack.reason);
        finished = true;
      } else if (ack.result == mao_msg_ACK_COMPLETED) {
        result.outcome = CommandOutcome::kCompleted;
        result.reason = field_string(ack.reason);
        finished = true;
      }
    });
    if (finished) io.stop();
  };

  dl::ReaderHandlers reader_handlers;
  reader_handlers.on_data = take_acks;
  reader_handlers.on_matched = [&](std::uint32_t writers) {
    ack_writers = writers;
    try_send();
  };
  dl::WriterHandlers writer_handlers;
  writer_handlers.on_matched = [&](std::uint32_t readers) {
    command_readers = readers;
    try_send();
  };
  // Declared before the entities: the listeners outlive them.
  dl::ReaderEvents reader_events(io, std::move(reader_handlers));
  dl::WriterEvents writer_events(io, std::move(writer_handlers));

  dl::Participant participant(connection.domain_id);
  dl::Topic command_topic(participant, mao_msg_OperatorCommand_desc, dl::kTopicOperatorCommand);
  dl::Topic ack_topic(participant, mao_msg_OperatorAck_desc, dl::kTopicOperatorAck);
  const auto qos = dl::make_qos(dl::QosProfile::kOperatorCommand);
  // The ack reader first: it is announced no later than the command writer,
  // so a service that sees the command already knows where to send the ack.
  ack_reader = std::make_unique<dl::Reader<mao_msg_OperatorAck>>(participant, ack_topic, qos.get(),
                                                                  reader_events.listener());
  writer = std::make_unique<dl::Writer<mao_msg_OperatorCommand>>(participant, command_topic,
                                                                  qos.get(), writer_events.listener());

  deadline.async_wait([&](const boost::system::error_code& ec) {
    if (!ec) io.stop();
  });
  boost::asio::post(io, [&] {
    // Matches may have happened before the listeners' first post ran.
    dds_publication_matched_status_t pm{};
    if (dds_get_publication_matched_status(writer->get(), &pm) == DDS_RETCODE_OK) {
      command_readers = std::max(command_readers, pm.current_count);
    }
    dds_subscription_matched_status_t sm{};
    if (dds_get_subscription_matched_status(ack_reader->get(), &sm) == DDS_RETCODE_OK) {
      ack_writers = std::max(ack_writers, sm.current_count);
    }
    try_send();
  });
  io.run();

  if (!finished) {
    take_acks();  // anything that arrived with the timeout
  }
  if (everyone && result.outcome == CommandOutcome::kTimeout) {
    for (const auto& ack : result.acks) {
      if (ack.result == mao_msg_ACK_REJECTED) {
        result.outcome = CommandOutcome::kRejected;
        result.reason = field_string(ack.component) + ": " + field_string(ack.reason);
        break;
      }
      if (ack.result == mao_msg_ACK_COMPLETED) result.outcome = CommandOutcome::kCompleted;
    }
  }
  if (result.outcome == CommandOutcome::kTimeout && result.reason.empty()) {
    if (!result.sent) {
      result.reason = command_readers == 0
                          ? "no service is reading " + std::string(dl::kTopicOperatorCommand)
                          : "no service is writing " + std::string(dl::kTopicOperatorAck);
    } else if (result.acks.empty()) {
      result.reason = "no acknowledgement from " + request.component;
    } else {
      result.reason = "no COMPLETED from " + request.component;
    }
  }
  // Destruction order: entities (unique_ptrs, then locals declared after the
  // events) go before the events and the io_context.
  writer.reset();
  ack_reader.reset();
  return result;
}

std::vector<mao_msg_ComponentStatus> read_status(const Connection& connection,
                                                 std::chrono::milliseconds wait) {
  namespace dl = dds_layer;
  boost::asio::io_context io;
  boost::asio::steady_timer deadline(io, wait);
  std::map<std::string, mao_msg_ComponentStatus> latest;
  std::unique_ptr<dl::Reader<mao_msg_ComponentStatus>> reader;
  auto take = [&] {
    if (!reader) return;
    reader->take_each([&](const mao_msg_ComponentStatus& s) {
      if (field_string(s.telescope_id) != connection.telescope_id) return;
      auto [it, inserted] = latest.try_emplace(field_string(s.component), s);
      if (!inserted && s.source_time_ns >= it->second.source_time_ns) it->second = s;
    });
  };
  dl::ReaderHandlers handlers;
  handlers.on_data = take;
  dl::ReaderEvents events(io, std::move(handlers));
  dl::Participant participant(connection.domain_id);
  dl::Topic topic(participant, mao_msg_ComponentStatus_desc, dl::kTopicStatus);
  const auto qos = dl::make_qos(dl::QosProfile::kLatchedState);
  reader = std::make_unique<dl::Reader<mao_msg_ComponentStatus>>(participant, topic, qos.get(),
                                                                  events.listener());
  deadline.async_wait([&](const boost::system::error_code& ec) {
    if (!ec) io.stop();
  });
  io.run();
  take();
  reader.reset();
  std::vector<mao_msg_ComponentStatus> out;
  out.reserve(latest.size());
  for (const auto& [name, status] : latest) out.push_back(status);
  return out;
}

void print_status_table(std::ostream& out, const std::vector<mao_msg_ComponentStatus>& statuses,
                        std::int64_t now) {
  struct Row {
    std::vector<std::string> cells;
  };
  const std::vector<std::string> header = {"component", "state",    "reason",   "input_late",
                                           "deadline_misses", "samples_in", "samples_out",
                                           "rejected",  "detail",   "age_s"};
  std::vector<Row> rows;
  for (const auto& s : statuses) {
    std::ostringstream age;
    age << std::fixed << std::setprecision(1)
        << static_cast<double>(now - s.source_time_ns) * 1e-9;
    rows.push_back({{field_string(s.component), to_string(s.state), field_string(s.reason),
                     s.input_late ? "yes" : "no", std::to_string(s.deadline_misses),
                     std::to_string(s.samples_in), std::to_string(s.samples_out),
                     std::to_string(s.rejected), field_string(s.detail), age.str()}});
  }
  std::vector<std::size_t> width(header.size());
  for (std::size_t c = 0; c < header.size(); ++c) {
    width[c] = header[c].size();
    for (const auto& r : rows) width[c] = std::max(width[c], r.cells[c].size());
  }
  auto line = [&](const std::vector<std::string>& cells) {
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const bool last = c + 1 == cells.size();
      out << cells[c];
      if (!last) out << std::string(width[c] - cells[c].size() + 2, ' ');
    }
    out << '\n';
  };
  line(header);
  for (const auto& r : rows) line(r.cells);
}

namespace {

// Positive, finite; names the option in the message.
void check_gains(const std::vector<double>& values, const char* option) {
  for (double v : values) {
    if (!std::isfinite(v) || v <= 0.0) {
      std::ostringstream message;
      message << "gain " << v << " must be finite and > 0";
      throw CLI::ValidationError(option, message.str());
    }
  }
}

}  // namespace

int run_maoctl(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CLI::App app{"maoctl: operator commands to mao's services, each acknowledged; component status"};
  app.require_subcommand(1);
  app.fallthrough();
  int domain = 0;
  std::string dds_config;
  std::string telescope = kDefaultTelescope;
  app.add_option("--domain", domain, "DDS domain id")->capture_default_str()->check(CLI::Range(0, 230));
  app.add_option("--dds-config", dds_config,
                 "Cyclone DDS configuration file (default: CYCLONEDDS_URI, else loopback only)");
  app.add_option("--telescope", telescope, "telescope id")->capture_default_str();

  double wait_s = 2.0;
  auto* status = app.add_subcommand("status", "print the latest status of every component");
  status->add_option("--wait", wait_s, "seconds to collect statuses")
      ->capture_default_str()
      ->check(number_above(0.0, true));

  double timeout_s = 3.0;
  std::string component;
  std::vector<double> ki, kp, offsets;
  std::string on_off;
  struct Simple {
    const char* name;
    mao_msg_OperatorCommandKind kind;
    const char* help;
  };
  const Simple simple[] = {
      {"enable", mao_msg_CMD_ENABLE, "STANDBY -> ENABLED"},
      {"disable", mao_msg_CMD_DISABLE, "ENABLED -> STANDBY"},
      {"recover", mao_msg_CMD_RECOVER, "FAULT -> STANDBY"},
      {"reset", mao_msg_CMD_RESET, "controller: integrator to zero"},
  };
  std::map<CLI::App*, mao_msg_OperatorCommandKind> kinds;
  auto command = [&](const char* name, const char* help, mao_msg_OperatorCommandKind kind) {
    auto* sub = app.add_subcommand(name, help);
    sub->add_option("component", component, "target service (\"*\": every service)")->required();
    sub->add_option("--timeout", timeout_s, "seconds to wait for the acknowledgement")
        ->capture_default_str()
        ->check(number_above(0.0, false));
    kinds[sub] = kind;
    return sub;
  };
  for (const auto& s : simple) command(s.name, s.help, s.kind);
  auto* gains = command("gains", "controller: set k_i and k_p per axis (k_a = 1/k_p)",
                        mao_msg_CMD_SET_GAINS);
  gains->add_option("--ki", ki, "integral gains per axis, 1/s: a,b,...")->required()->delimiter(',');
  gains->add_option("--kp", kp, "proportional gains per axis: c,d,...")->required()->delimiter(',');
  auto* offset = command("epl-offset", "controller: EPL offset per radiator, metres",
                         mao_msg_CMD_SET_EPL_OFFSET);
  offset->add_option("offsets", offsets, "v1,...,vm in metres")->required()->delimiter(',');
  auto* dry = command("dry-run", "controller: dry run (compute, do not command); actuator (COSMOS): limit, do not send; on or off",
                      mao_msg_CMD_SET_DRY_RUN);
  dry->add_option("mode", on_off, "on|off")->required()->check(CLI::IsMember({"on", "off"}));

  CommandRequest request;
  const auto parsed = cli::parse_or_exit(app, argc, argv, "maoctl", out, err, [&] {
    if (*gains) {
      if (ki.size() != kp.size()) {
        throw CLI::ValidationError("--ki/--kp", "--ki has " + std::to_string(ki.size()) +
                                                    " values but --kp has " +
                                                    std::to_string(kp.size()) + "; give one per axis");
      }
      check_gains(ki, "--ki");
      check_gains(kp, "--kp");
      request.values = ki;
      request.values.insert(request.values.end(), kp.begin(), kp.end());
    }
    if (*offset) {
      if (offsets.size() > mao_msg_kMaxRadiators) {
        throw CLI::ValidationError("offsets", std::to_string(offsets.size()) +
                                                  " values, at most " +
                                                  std::to_string(mao_msg_kMaxRadiators));
      }
      for (double v : offsets) {
        if (!std::isfinite(v)) throw CLI::ValidationError("offsets", "offset must be finite");
      }
      request.values = offsets;
    }
    if (*dry) request.values = {on_off == "on" ? 1.0 : 0.0};
    if (component.size() > 31) {
      throw CLI::ValidationError("component", "'" + component + "' is longer than 31 characters");
    }
    cli::check_telescope_id(telescope);
  });
  if (parsed) return *parsed;

  const Connection connection{static_cast<dds_domainid_t>(domain), telescope};
  try {
    err << "maoctl: " << dds_layer::configure_domain(connection.domain_id, dds_config) << "\n";
    if (*status) {
      const auto statuses =
          read_status(connection, milliseconds(static_cast<std::int64_t>(std::llround(wait_s * 1e3))));
      if (statuses.empty()) {
        err << "maoctl: no component of " << telescope << " answered within " << wait_s
            << " s on domain " << domain << "\n";
        return 1;
      }
      print_status_table(out, statuses, now_ns());
      return 0;
    }
    for (const auto& [sub, kind] : kinds) {
      if (*sub) request.kind = kind;
    }
    request.component = component;
    request.timeout = milliseconds(static_cast<std::int64_t>(std::llround(timeout_s * 1e3)));
    const CommandResult result = send_command(connection, request, [&out](const mao_msg_OperatorAck& ack) {
      out << format_ack(ack) << std::endl;
    });
    if (result.outcome == CommandOutcome::kTimeout) {
      err << "maoctl: " << to_string(request.kind) << " " << component << " (command "
          << result.command_id << "): timed out after " << timeout_s << " s: " << result.reason
          << "\n";
    }
    return exit_code(result.outcome);
  } catch (const std::invalid_argument& e) {
    err << "maoctl: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    err << "maoctl: " << e.what() << "\n";
    return 5;
  }
}

}  // namespace mao::maoctl
