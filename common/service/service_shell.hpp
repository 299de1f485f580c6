#pragma once
// What every mao service shares: command-line options for DDS and logging,
// the participant, the lifecycle with its status / heartbeat on "mao_status",
// operator commands on "mao_operator_command" answered with acknowledgements
// (ACCEPTED, then COMPLETED or REJECTED with the reason), and a clean stop on
// SIGINT / SIGTERM. Threading: dds_layer/events.hpp (README, "Threading"):
// samples are handled on the Cyclone thread that delivered them, everything
// else on the io_context's thread, always under the io_context's Dispatcher
// lock, which the runtime takes: wrap every timer handler in guarded().
//
// A service's main reads: parse options -> load and validate configuration
// (service/process_setup.hpp: what a service's process sets up before and
// around its node) -> ServiceShell (the node's runtime) -> create its own
// readers / writers -> shell.run().
//
// Safety rules the shell applies for every service (README, "Safety"):
//  - One live instance per role. The shell reads mao_status and keeps a
//    roster (service/roster.hpp). Of two live instances of one component of
//    one telescope, the one started later goes to FAULT naming the other's
//    host, pid and incarnation, and refuses ENABLE / RECOVER while the other
//    is live; the senior one reports the other in its detail
//    (other_instance=). A shell listens for kListenHeartbeats heartbeat
//    periods (at least kMinListen) before it enables, whether by --enable or
//    by an ENABLE that arrives meanwhile (ACCEPTED at once, COMPLETED or
//    REJECTED when the listening ends); it publishes no status while it
//    listens in STANDBY (the first one says ENABLED, STANDBY or FAULT), and
//    two that listen at once know each other from their status writers'
//    USER_DATA tag (roster.hpp). With --standby the later one waits in
//    STANDBY instead (standby_for= in its detail) and enables itself (with
//    --enable) once the earlier one is LOST or SHUTDOWN. may_act() tells the
//    service whether it may drive its outputs.
//  - LOST, never dropped: a component of the telescope not heard for
//    kLostAfterHeartbeats of its heartbeat periods is named in every
//    shell's detail (lost=), so maoctl and mao-monitor show it even after
//    its writer is gone.
//  - Operator commands are idempotent by (issuer, command_id): the last
//    kRememberedCommands are kept with their acks; one that comes again is
//    answered with the same acks, word for word (its issuer sent it once
//    and it was done once: COMPLETED with what was done), and not done
//    again (maoctl re-sends until acknowledged). A command whose kind is no
//    OperatorCommandKind (a foreign writer's; the reader takes any value,
//    dds_layer/received_command.hpp) is answered REJECTED naming the
//    value. The command reader and ack writer carry the endpoint tag
//    (service/endpoint_tag.hpp) in USER_DATA, so maoctl waits for exactly
//    the target's endpoints.
//  - One writer per stream: the shell is the services' input gates'
//    safety::WriterEvidence. A writer is gone when its process is LOST by
//    the roster's rule or said SHUTDOWN; an operator accepts another with
//    ACCEPT_WRITER (maoctl accept-writer SERVICE INCARNATION), answered
//    COMPLETED naming it: each stream of this service it writes follows it
//    from its next sample.
//  - run() returns kExitFault when the lifecycle was in FAULT when the
//    service stopped.

#include <spdlog/spdlog.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <cstring>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "control/telescope_profile.hpp"
#include "dds_layer/fixed_text.hpp"
#include "dds_layer/endpoints.hpp"
#include "dds_layer/received_command.hpp"
#include "dds_layer/status_partition.hpp"
#include "mao.h"
#include "service/lifecycle.hpp"
#include "service/process_setup.hpp"
#include "safety/sample_gate.hpp"
#include "service/roster.hpp"

namespace mao::service {

struct Counters {
  std::uint64_t samples_in = 0;
  std::uint64_t samples_out = 0;
  std::uint64_t rejected = 0;
  std::uint64_t deadline_misses = 0;
  bool input_late = false;
};

struct CommandOutcome {
  bool ok = true;
  std::string reason;  // what was done, or why refused
};

// Nanoseconds since the Unix epoch, now.
std::int64_t now_ns();
// This host's name (gethostname), for status.
const std::string& host_name();

// Seconds as a chrono duration (for deadlines and timers).
inline std::chrono::nanoseconds seconds_ns(double s) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s));
}

// Copies text into a fixed-size IDL string, truncating (dds_layer/fixed_text.hpp).
using dds_layer::copy_name;

// Stops every ServiceShell of this process as SIGTERM does (a composition
// host, mao-services: when one of its services fails); a shell made after
// this call stops as soon as it runs.
void stop_all_services();

class ServiceShell final : public safety::WriterEvidence {
 public:
  // Listening for other instances before enabling: this many heartbeat
  // periods, and at least kMinListen.
  static constexpr double kListenHeartbeats = 2.0;
  static constexpr std::chrono::milliseconds kMinListen{500};
  static constexpr std::size_t kRememberedCommands = 256;

  using CommandHandler = std::function<std::optional<CommandOutcome>(const mao_msg_OperatorCommand&)>;
  using StateHook = std::function<void(State from, State to)>;

  ServiceShell(boost::asio::io_context& io, ShellOptions options);
  ~ServiceShell();

  boost::asio::io_context& io() noexcept { return io_; }
  // The service's executor, for its own I/O's completions (dds_layer/events.hpp).
  dds_layer::Dispatcher& dispatcher() noexcept { return dispatcher_; }
  // A timer / posted handler that runs under the service lock.
  template <class F>
  auto guarded(F f) {
    return dispatcher_.guarded(std::move(f));
  }
  dds_layer::Participant& participant() noexcept { return participant_; }
  // Where the service's Reader<T> / Writer<T> with handlers are made.
  dds_layer::Context dds() noexcept { return {participant_, dispatcher_}; }
  spdlog::logger& log() noexcept { return *log_; }
  const ShellOptions& options() const noexcept { return options_; }
  Lifecycle& lifecycle() noexcept { return lifecycle_; }
  Counters& counters() noexcept { return counters_; }
  // Whether the service may drive its outputs now: ENABLED, done listening,
  // and no other live instance of this component that started earlier.
  bool may_act() const;
  // Still listening for another live instance at start (see above).
  bool listening() const noexcept { return listening_; }
  // Another live instance of this component, if any (the senior one first).
  std::optional<Instance> other_instance() const;
  const Roster& roster() const noexcept { return roster_; }
  // safety::WriterEvidence: the writer process of `incarnation` is LOST or
  // shut down; an operator accepted `incarnation` (ACCEPT_WRITER).
  bool gone(std::uint64_t incarnation, std::int64_t now_ns) const noexcept override;
  bool accepted(std::uint64_t incarnation, std::int64_t now_ns) const noexcept override;
  // When this shell started (ns since the epoch), as carried in started_ns=.
  std::int64_t started_ns() const noexcept { return started_ns_; }

  // Service-specific commands: return nullopt for kinds the service does not
  // handle (the shell then handles lifecycle kinds or rejects).
  void set_command_handler(CommandHandler handler) { handler_ = std::move(handler); }
  // Called after every lifecycle transition.
  void set_state_hook(StateHook hook) { state_hook_ = std::move(hook); }
  // key=value text for ComponentStatus.detail.
  void set_detail(std::function<std::string()> detail) { detail_ = std::move(detail); }

  // Enters FAULT with a reason (logged, status published).
  void fault(const std::string& reason);
  // Sets input_late and publishes the change; with update_reason, a new
  // reason while late is a change too.
  void set_input_late(bool late, const std::string& why, bool update_reason = false);

  void publish_status();
  // Runs until SIGINT / SIGTERM or stop(); returns the process exit code.
  int run();
  void stop();

 private:
  struct Remembered {
    std::string issuer;
    std::uint64_t command_id = 0;
    std::vector<std::pair<mao_msg_AckResult, std::string>> acks;
  };
  void on_operator_command(const mao_msg_OperatorCommand& cmd);
  void on_status(const mao_msg_ComponentStatus& s);
  void handle_command(const mao_msg_OperatorCommand& cmd);
  // Runs a lifecycle command now; "" when done, else why refused.
  std::string lifecycle_command(mao_msg_OperatorCommandKind kind);
  CommandOutcome accept_writer(const mao_msg_OperatorCommand& cmd);
  void finish_command(const mao_msg_OperatorCommand& cmd, const CommandOutcome& outcome);
  void acknowledge(const mao_msg_OperatorCommand& cmd, mao_msg_AckResult result, const std::string& reason);
  void heartbeat();
  void end_listening();
  // Instances of this component that are still listening (a status writer
  // tagged with their start, nothing published yet) into the roster.
  void hear_listening_instances();
  dds_layer::QosPtr status_writer_qos() const;
  // Applies the one-instance rule and refreshes lost=; publishes on change.
  void check_roster();
  std::string refusal_for_other() const;
  Instance self() const;
  void transition(State from);

  boost::asio::io_context& io_;
  dds_layer::Dispatcher& dispatcher_;  // io_'s (Dispatcher::of)
  ShellOptions options_;
  std::shared_ptr<spdlog::logger> log_;
  Lifecycle lifecycle_;
  Counters counters_;
  CommandHandler handler_;
  StateHook state_hook_;
  std::function<std::string()> detail_;
  std::uint64_t status_sequence_ = 0;
  std::string late_reason_;
  std::int64_t started_ns_ = 0;
  bool listening_ = true;
  bool standing_by_ = false;  // --standby and an earlier instance is live
  std::optional<mao_msg_OperatorCommand> deferred_enable_;  // an ENABLE that came while listening
  Roster roster_;
  std::string lost_text_;   // lost= as published
  std::string other_text_;  // other_instance= as published
  std::deque<Remembered> remembered_;
  std::deque<std::uint64_t> heard_;          // incarnations whose status was heard (the latest kMaxRosterInstances)
  std::optional<std::uint64_t> accepted_;   // ACCEPT_WRITER's incarnation

  bool heard_status_ = false;  // another's status in this take: check the roster after it

  dds_layer::Participant participant_;
  dds_layer::StatusWriter status_writer_;  // in its own partition (status_partition.hpp)
  dds_layer::Writer<mao_msg_OperatorAck> ack_writer_;
  dds_layer::Reader<mao_msg_OperatorCommand, 16, dds_layer::ReceivedCommandTraits> command_reader_;
  dds_layer::StatusReader status_reader_;  // every service's partition
  boost::asio::steady_timer heartbeat_timer_;
  boost::asio::steady_timer listen_timer_;
  boost::asio::signal_set signals_;
  int exit_code_ = 0;
};

}  // namespace mao::service
