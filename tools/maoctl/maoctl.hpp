#pragma once
// maoctl: the operator's tool. Two kinds of use:
//
//  - `maoctl status [--wait S]` reads mao_status (latched: transient-local,
//    so the latest status of every running component arrives at once) for S
//    seconds and prints one row per component. A component is LOST (shown,
//    never dropped) when its status is older than kLostAfterHeartbeats of
//    its heartbeat periods (heartbeat_s= in its detail), when its writer's
//    liveliness is lost (the instance is NOT_ALIVE), or when a live
//    component names it in its detail's lost= (its writer is gone, so its
//    own status no longer arrives); service/roster.hpp.
//  - `maoctl enable|disable|recover|reset|gains|epl-offset|dry-run|confirm-offsets <component> ...`
//    publishes an OperatorCommand on mao_operator_command once the TARGET's
//    own command reader and ack writer have matched (their USER_DATA carries
//    service/endpoint_tag.hpp's tag; for "*", every component in mao_status),
//    re-sends it with the same command_id every kResendInterval until
//    COMPLETED or REJECTED arrives from the target (a service answers a
//    re-sent command with the same acks and does not do it again) or the
//    timeout expires, and prints the acks: ACCEPTED, then COMPLETED, or
//    REJECTED with a reason.
//
// Exit codes: 0 COMPLETED (status: every component answered and none is
// LOST), 1 status: no component answered, 2 bad argument, 3 REJECTED, 4 no
// COMPLETED / REJECTED within the timeout, 5 DDS could not be set up,
// 6 status: a component is LOST.
//
// The functions below take a domain that is already configured
// (dds_layer::configure_domain, or CYCLONEDDS_URI); run_maoctl configures it
// from --dds-config.

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <set>
#include <string>
#include <vector>

#include "mao.h"

namespace mao::maoctl {

inline constexpr const char* kDefaultTelescope = "nobeyama45m";
inline constexpr int kExitLost = 6;
// A command not yet answered is written again this often.
inline constexpr std::chrono::milliseconds kResendInterval{200};
inline constexpr std::chrono::milliseconds kPoll{5};
// For "*": how long mao_status is read to learn the targets (at most half the timeout).
inline constexpr std::chrono::milliseconds kEveryoneWindow{500};

struct Connection {
  dds_domainid_t domain_id = 0;
  std::string telescope_id = kDefaultTelescope;
};

struct CommandRequest {
  std::string service;  // target service; "*" addresses every service
  mao_msg_OperatorCommandKind kind = mao_msg_CMD_STATUS;
  std::vector<double> values;  // at most 64 (OperatorCommand.values)
  std::chrono::milliseconds timeout{3000};
  std::uint64_t command_id = 0;  // 0: next_command_id()
  std::string issuer;            // empty: default_issuer()
};

enum class CommandOutcome { kCompleted, kRejected, kTimeout };

struct CommandResult {
  CommandOutcome outcome = CommandOutcome::kTimeout;
  std::uint64_t command_id = 0;
  bool sent = false;                     // false: the target's endpoints did not match in time
  int resends = 0;                       // writes after the first
  std::vector<mao_msg_OperatorAck> acks;  // every ack for this command, in arrival order
  std::string reason;                    // REJECTED: the service's reason; timeout: what was missing
};

// pid << 32 | a per-process counter (starting at 1): unique per issuer.
std::uint64_t next_command_id();
// "maoctl@<host name>".
std::string default_issuer();

// Publishes the command once the target's command reader and ack writer are
// matched (so it is not lost at start-up), re-sends it until COMPLETED or
// REJECTED arrives from `component` or the timeout expires. For component
// "*" the targets are the components in mao_status, and it waits for each:
// REJECTED if any rejected, else COMPLETED if any completed. `on_ack` is
// called for each ack as it arrives (once per component and kind, however
// often re-sent). Throws dds_layer::DdsError when entities cannot be
// created; std::invalid_argument for more than 64 values or a name longer
// than 31.
CommandResult send_command(const Connection& connection, const CommandRequest& request,
                           const std::function<void(const mao_msg_OperatorAck&)>& on_ack = {});

// The latest ComponentStatus of every instance (component and writer
// incarnation: a second live instance is a row of its own) of
// `connection.telescope_id` seen within `wait`, sorted by component name; `not_alive` (if given) gets
// the components whose instance is NOT_ALIVE at the end (writer gone).
std::vector<mao_msg_ComponentStatus> read_status(const Connection& connection, std::chrono::milliseconds wait,
                                                 std::set<std::string>* not_alive = nullptr);

struct StatusRow {
  mao_msg_ComponentStatus status{};  // from_peer: only telescope, component, host, pid
  bool lost = false;
  bool from_peer = false;            // known only from a live peer's lost=
  std::string lost_why;
};
// The statuses with the LOST rule applied at `now_ns`, plus a row for each
// component a live one reports lost and that is not among them.
std::vector<StatusRow> status_rows(const std::vector<mao_msg_ComponentStatus>& statuses,
                                   const std::set<std::string>& not_alive, std::int64_t now_ns);

// The status table: component, state (LOST for a lost one), reason,
// input_late, deadline_misses, samples_in, samples_out, rejected, detail
// (with host= pid=), age (now - source_time) in s.
void print_status_table(std::ostream& out, const std::vector<StatusRow>& rows, std::int64_t now_ns);
void print_status_table(std::ostream& out, const std::vector<mao_msg_ComponentStatus>& statuses,
                        std::int64_t now_ns);

// One line: "<component>: ACCEPTED|REJECTED|COMPLETED [: reason]".
std::string format_ack(const mao_msg_OperatorAck& ack);

int exit_code(CommandOutcome outcome) noexcept;

const char* to_string(mao_msg_LifecycleState state) noexcept;
const char* to_string(mao_msg_OperatorCommandKind kind) noexcept;
const char* to_string(mao_msg_AckResult result) noexcept;

// The command line (argv[0] is the program name). Output on `out`, errors on `err`.
int run_maoctl(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace mao::maoctl
