#pragma once
// maoctl: the operator's tool. Two kinds of use:
//
//  - `maoctl status [--wait S]` reads mao_status (latched: transient-local,
//    so the latest status of every running component arrives at once) for S
//    seconds and prints one row per component.
//  - `maoctl enable|disable|recover|reset|gains|epl-offset|dry-run <component> ...`
//    publishes one OperatorCommand on mao_operator_command and waits for the
//    OperatorAck(s) with the same command_id from that component on
//    mao_operator_ack: ACCEPTED, then COMPLETED, or REJECTED with a reason.
//
// Exit codes: 0 COMPLETED (status: at least one component answered),
// 1 status: no component answered, 2 bad argument, 3 REJECTED, 4 no
// COMPLETED / REJECTED within the timeout, 5 DDS could not be set up.
//
// The functions below take a domain that is already configured
// (dds_layer::configure_domain, or CYCLONEDDS_URI); run_maoctl configures it
// from --dds-config.

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "mao.h"

namespace mao::maoctl {

inline constexpr const char* kDefaultTelescope = "nobeyama45m";

struct Connection {
  dds_domainid_t domain_id = 0;
  std::string telescope_id = kDefaultTelescope;
};

struct CommandRequest {
  std::string component;  // target service; "*" addresses every service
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
  bool sent = false;                     // false: no command reader matched in time
  std::vector<mao_msg_OperatorAck> acks;  // every ack for this command, in arrival order
  std::string reason;                    // REJECTED: the service's reason; timeout: what was missing
};

// pid << 32 | a per-process counter (starting at 1): unique per issuer.
std::uint64_t next_command_id();
// "maoctl@<host name>".
std::string default_issuer();

// Publishes the command once a command reader and an ack writer are matched
// (so it is not lost at start-up), then waits for its acks until COMPLETED or
// REJECTED arrives from `component` or the timeout expires. For component
// "*" it collects acks from every service until the timeout: REJECTED if any
// rejected, else COMPLETED if any completed. `on_ack` is called for each ack
// as it arrives. Throws dds_layer::DdsError when entities cannot be created;
// std::invalid_argument for more than 64 values or a name longer than 31.
CommandResult send_command(const Connection& connection, const CommandRequest& request,
                           const std::function<void(const mao_msg_OperatorAck&)>& on_ack = {});

// The latest ComponentStatus of every component of `connection.telescope_id`
// seen within `wait`, sorted by component name.
std::vector<mao_msg_ComponentStatus> read_status(const Connection& connection,
                                                 std::chrono::milliseconds wait);

// The status table: component, state, reason, input_late, deadline_misses,
// samples_in, samples_out, rejected, detail, age (now - source_time) in s.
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
