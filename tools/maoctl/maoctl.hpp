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
//    sends an OperatorCommand through service/command_client.hpp (waits for
//    the target's endpoints, re-sends until answered or timed out) and
//    prints the acks: ACCEPTED, then COMPLETED, or REJECTED with a reason.
//    Values per axis or radiator (gains, epl-offset, confirm-offsets) are
//    NAME=VALUE lists, never positional: the names and their order come
//    from the target's status detail (node/axis_names.hpp; named_values.hpp).
//    confirm-offsets shows the per-axis difference from the offsets the
//    actuator holds (its mao_state) and, beyond step_max, sends only with
//    --force (the actuator's force flag).
//
// Exit codes: 0 COMPLETED (status: every expected component answered and
// none is LOST), 1 status: no component answered, 2 bad argument (also: a
// name the target does not have, or a confirmation beyond step_max without
// --force), 3 REJECTED, 4 no COMPLETED / REJECTED within the timeout (also:
// no status from the target to learn its axis names from), 5 DDS could not
// be set up, 6 status: a component is LOST or MISSING (expected - --expect,
// --site or the loop's five services - and not heard).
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
#include "service/command_client.hpp"

namespace mao::maoctl {

inline constexpr const char* kDefaultTelescope = "nobeyama45m";
inline constexpr int kExitLost = 6;
// The command client lives beside the command server (service/command_client.hpp).
using service::CommandRequest;
using service::CommandResult;
using service::Connection;
using service::default_issuer;
using service::kEveryoneWindow;
using service::kPoll;
using service::kResendInterval;
using service::next_command_id;
using service::read_status;
using service::send_command;
using CommandOutcome = service::SendOutcome;

struct StatusRow {
  mao_msg_ComponentStatus status{};  // from_peer / missing: only telescope, component (host, pid)
  bool lost = false;
  bool from_peer = false;            // known only from a live peer's lost=
  bool missing = false;              // expected, and nothing heard of it at all
  std::string lost_why;
};
// The statuses with the LOST rule applied at `now_ns`, plus a row for each
// component a live one reports lost and that is not among them, plus a
// MISSING row for each of `expected` (service/expected.hpp) that has neither.
std::vector<StatusRow> status_rows(const std::vector<mao_msg_ComponentStatus>& statuses,
                                   const std::set<std::string>& not_alive, std::int64_t now_ns,
                                   const std::vector<std::string>& expected = {});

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
