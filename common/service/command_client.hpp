#pragma once
// The operator-command client: the other half of the service shell's command
// server (service_shell.hpp). maoctl is its command line; tests and tools
// call it in-process.
//
// send_command publishes an OperatorCommand on mao_operator_command once the
// TARGET's own command reader and ack writer have matched (their USER_DATA
// carries service/endpoint_tag.hpp's tag; for "*", every component in
// mao_status), re-sends it with the same command_id every kResendInterval
// until COMPLETED or REJECTED arrives from the target (the shell answers a
// re-sent command with the same acks and does not do it again) or the
// timeout expires, and returns every ack: ACCEPTED, then COMPLETED, or
// REJECTED with the service's reason. A timeout's reason says what was
// missing (no reader / ack writer of the target matched, no acknowledgement,
// no COMPLETED).
//
// read_status reads mao_status (latched: transient-local, so the latest
// status of every running component arrives at once).
//
// Both take a domain that is already configured (dds_layer::configure_domain,
// or CYCLONEDDS_URI) and create their own participant for the call.

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "mao.h"

namespace mao::service {

// A command not yet answered is written again this often.
inline constexpr std::chrono::milliseconds kResendInterval{200};
inline constexpr std::chrono::milliseconds kPoll{5};
// For "*": how long mao_status is read at least to learn the targets; the
// reading goes on while discovery still brings status writers (read_status),
// up to half the command's timeout.
inline constexpr std::chrono::milliseconds kEveryoneWindow{500};
// read_status's default bound on waiting for discovery to settle.
inline constexpr std::chrono::milliseconds kStatusSettleLimit{5000};

struct Connection {
  dds_domainid_t domain_id = 0;
  std::string telescope_id = "nobeyama45m";
};

struct CommandRequest {
  std::string service;  // target service; "*" addresses every service
  mao_msg_OperatorCommandKind kind = mao_msg_CMD_STATUS;
  std::vector<double> values;  // at most 64 (OperatorCommand.values)
  std::chrono::milliseconds timeout{3000};
  std::uint64_t command_id = 0;  // 0: next_command_id()
  std::string issuer;            // empty: default_issuer()
};

enum class SendOutcome { kCompleted, kRejected, kTimeout };

struct CommandResult {
  SendOutcome outcome = SendOutcome::kTimeout;
  std::uint64_t command_id = 0;
  bool sent = false;                     // false: the target's endpoints did not match in time
  int resends = 0;                       // writes after the first
  std::vector<mao_msg_OperatorAck> acks;  // every ack for this command, in arrival order
  std::string reason;                    // REJECTED: the service's reason; timeout: what was missing
};

// pid << 32 | a per-process counter (starting at 1): unique per issuer.
std::uint64_t next_command_id();
// "maoctl@<host name>" (at most 31 characters).
std::string default_issuer();

// For component "*" the targets are the components in mao_status, and it
// waits for each: REJECTED if any rejected, else COMPLETED if any completed.
// `on_ack` is called for each ack as it arrives (once per component and
// kind, however often re-sent). Throws dds_layer::DdsError when entities
// cannot be created; std::invalid_argument for more than 64 values or a
// name longer than 31.
CommandResult send_command(const Connection& connection, const CommandRequest& request,
                           const std::function<void(const mao_msg_OperatorAck&)>& on_ack = {});

// The latest ComponentStatus of every instance (component and writer
// incarnation: a second live instance is a row of its own) of
// `connection.telescope_id`, sorted by component name; `not_alive` (if
// given) gets the components whose instance is NOT_ALIVE at the end (writer
// gone).
//
// How long: at least `wait`, and then until discovery has settled - every
// status writer matched so far has delivered a sample and none newly matched
// within the last `wait` - but no longer than `limit` (or `wait`, if
// longer). With no status writer matched at all it reads until the limit. A fixed window alone misses components on a loaded host, where a
// fresh participant's discovery takes seconds (a sanitizer build with the
// whole system running).
std::vector<mao_msg_ComponentStatus> read_status(const Connection& connection, std::chrono::milliseconds wait,
                                                 std::set<std::string>* not_alive = nullptr,
                                                 std::chrono::milliseconds limit = kStatusSettleLimit);

}  // namespace mao::service
