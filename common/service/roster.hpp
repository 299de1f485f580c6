#pragma once
// Who is on the bus (pure: std only). Every service shell, maoctl and
// mao-monitor keep one from mao_status, to apply two rules the same way:
//
//  - LOST: an instance whose status has not been heard for
//    kLostAfterHeartbeats of its own heartbeat periods (or whose writer's
//    liveliness was lost) is LOST. It is shown as LOST, never dropped: it
//    stays in the roster until a live instance of that component (any
//    incarnation) or its own SHUTDOWN status is heard.
//  - One live instance per role: of two live instances of one component
//    (same telescope and name, different incarnations) the one that started
//    earlier (started_ns; on a tie, the smaller incarnation) is the senior;
//    the other must not act.
//
// A status carries the shell's own keys at the END of its detail, after the
// service's (so text of the service's, which may quote untrusted replies,
// cannot stand in for them; the last "heartbeat_s=" starts them):
//
//   ... heartbeat_s=<period> started_ns=<ns since epoch> [lost=<c>@<host>:<pid>,...]
//       [other_instance=<host>:<pid>:<incarnation hex>] [standby=1]
//
// A status without them (an old writer) counts with kDefaultHeartbeatS and
// started_ns 0 (the senior).

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mao::service {

inline constexpr double kLostAfterHeartbeats = 3.0;
inline constexpr double kDefaultHeartbeatS = 0.5;
// The roster keeps at most this many instances (a flood of made-up names
// cannot grow it without bound); the oldest-heard lost one goes first.
inline constexpr std::size_t kMaxRosterInstances = 64;

// The shell's keys parsed from a status detail.
struct ShellKeys {
  double heartbeat_s = kDefaultHeartbeatS;
  std::int64_t started_ns = 0;
  std::string lost;            // as written: "controller@host:pid,..."
  std::string other_instance;  // as written
  bool standby = false;        // standby=1: a hot standby waiting for other_instance to go
};
// Never throws; a malformed value keeps the default.
ShellKeys parse_shell_keys(std::string_view detail);
// "heartbeat_s=<p> started_ns=<t>[ lost=..][ other_instance=...]".
std::string format_shell_keys(const ShellKeys& keys);
// `service_detail` then the shell's keys, within `capacity` characters: the
// service's part is cut, never the shell's keys.
std::string join_detail(const std::string& service_detail, const std::string& shell_keys, std::size_t capacity);

struct Instance {
  std::string service;
  std::uint64_t incarnation = 0;
  std::string host;
  std::int64_t pid = 0;
  std::int64_t started_ns = 0;
  double heartbeat_s = kDefaultHeartbeatS;
  bool shutdown = false;         // its last status said SHUTDOWN
  bool liveliness_lost = false;  // its writer is gone (DDS instance not alive)
  std::int64_t heard_ns = 0;     // when the last status arrived, on the receiver's clock
};

// "<host>:<pid>:<incarnation hex>".
std::string describe(const Instance& instance);
// Whether `a` is senior to `b` (started earlier; tie: smaller incarnation).
bool senior(const Instance& a, const Instance& b) noexcept;

// The USER_DATA of a shell's status writer: "mao-status telescope=<id>
// component=<name> incarnation=<hex> started_ns=<ns> pid=<pid> host=<host>".
// A shell that is still listening (and so publishes nothing yet) is known to
// another from DDS discovery alone, so two instances started together still
// find each other before either enables.
std::string status_writer_tag(const std::string& telescope_id, const Instance& self);
// The instance a tag names if it is of `telescope_id`, else nullopt.
std::optional<Instance> parse_status_writer_tag(std::string_view tag, const std::string& telescope_id);

class Roster {
 public:
  // A status of `instance` heard at instance.heard_ns.
  void heard(const Instance& instance);
  // The writer of (component, incarnation) lost its liveliness.
  void liveliness_lost(const std::string& component, std::uint64_t incarnation);

  bool lost(const Instance& instance, std::int64_t now_ns) const noexcept;
  // Every instance known (SHUTDOWN ones are not kept), by component.
  const std::vector<Instance>& instances() const noexcept { return instances_; }
  // Live (not lost) instances of `component` other than `incarnation`.
  std::vector<Instance> others(const std::string& component, std::uint64_t incarnation, std::int64_t now_ns) const;
  // The lost instances of components that have no live instance.
  std::vector<Instance> lost_components(std::int64_t now_ns) const;

 private:
  std::vector<Instance> instances_;
};

}  // namespace mao::service
