#include "service/service_shell.hpp"

#include "service/cpu_affinity.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>

#include <boost/asio/post.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <mutex>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include "config/loader.hpp"
#include "dds_layer/clock.hpp"
#include "dds_layer/dds_error.hpp"
#include "dds_layer/domain.hpp"
#include "dds_layer/topics.hpp"
#include "service/endpoint_tag.hpp"

namespace mao::service {

namespace {

mao_msg_LifecycleState to_wire(State s) {
  switch (s) {
    case State::kStandby: return mao_msg_STATE_STANDBY;
    case State::kEnabled: return mao_msg_STATE_ENABLED;
    case State::kFault: return mao_msg_STATE_FAULT;
    case State::kShutdown: return mao_msg_STATE_SHUTDOWN;
  }
  return mao_msg_STATE_FAULT;
}

// The operator-command QoS with this shell's endpoint tag in USER_DATA.
dds_layer::QosPtr tagged_operator_qos(const ShellOptions& o) {
  auto qos = dds_layer::make_qos(dds_layer::QosProfile::kOperatorCommand);
  const std::string tag = endpoint_tag(o.telescope_id, o.service);
  dds_qset_userdata(qos.get(), tag.data(), tag.size());
  return qos;
}

// mao_status as the roster reads it: the latched-state QoS, ignoring what
// this process writes: its own status is no news, and services composed in
// one process (mao-services) share its incarnation and live and die with it
// (the host refuses a service named twice).
dds_layer::QosPtr roster_qos() {
  auto qos = dds_layer::make_qos(dds_layer::QosProfile::kLatchedState);
  dds_qset_ignorelocal(qos.get(), DDS_IGNORELOCAL_PROCESS);
  return qos;
}

// The count of failed deferred writes last logged (this process).
std::atomic<std::uint64_t> g_logged_write_failures{0};

// This process's shells, for stop_all_services.
std::mutex g_shells_lock;
std::vector<ServiceShell*> g_shells;
bool g_stop_all = false;

template <std::size_t N>
std::string field(const char (&f)[N]) {
  return std::string(f, strnlen(f, N));
}

}  // namespace

std::int64_t now_ns() { return dds_layer::now_ns(); }

const std::string& host_name() {
  static const std::string name = [] {
    char buffer[256] = {};
    if (gethostname(buffer, sizeof buffer - 1) != 0) return std::string("?");
    return std::string(buffer);
  }();
  return name;
}

ServiceShell::ServiceShell(boost::asio::io_context& io, ShellOptions options)
    : io_(io),
      dispatcher_(dds_layer::Dispatcher::of(io)),
      options_(std::move(options)),
      log_(make_service_logger(options_)),
      started_ns_(now_ns()),
      participant_(join_domain(options_, *log_)),
      status_writer_(participant_, options_.service, status_writer_qos()),
      ack_writer_(participant_, tagged_operator_qos(options_)),
      command_reader_(dds(), {.sample = [this](const mao_msg_OperatorCommand& c) { on_operator_command(c); },
                              .incompatible_qos =
                                  [this](std::uint32_t policy) {
                                    log_->error("operator command reader: incompatible QoS (policy {})", policy);
                                  }},
                      tagged_operator_qos(options_)),
      status_reader_(dds(), {.sample = [this](const mao_msg_ComponentStatus& st) { on_status(st); },
                             .taken =
                                 [this] {
                                   if (std::exchange(heard_status_, false)) check_roster();
                                 }},
                     roster_qos()),
      heartbeat_timer_(io_),
      listen_timer_(io_),
      signals_(io_, SIGINT, SIGTERM) {
  status_reader_.on_refused([this](const std::string& what, std::uint64_t refusals) {
    if (refusals == 1 || refusals % 100 == 0) log_->error("{} ({} refused so far)", what, refusals);
  });
  signals_.async_wait(guarded([this](const boost::system::error_code& ec, int signal) {
    if (ec) return;
    log_->info("signal {}: stopping", signal);
    stop();
  }));
  const auto listen = std::max<std::chrono::nanoseconds>(seconds_ns(kListenHeartbeats * options_.heartbeat_s),
                                                         kMinListen);
  log_->info("{} for telescope {} in {}; listening {:.2f} s for another live {} before enabling",
             options_.service, options_.telescope_id, to_string(lifecycle_.state()),
             std::chrono::duration<double>(listen).count(), options_.service);
  listen_timer_.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(listen));
  listen_timer_.async_wait(guarded([this](const boost::system::error_code& ec) {
    if (!ec) end_listening();
  }));
  boost::asio::post(io_, guarded([this] { heartbeat(); }));
}

ServiceShell::~ServiceShell() {
  const std::scoped_lock lock(g_shells_lock);
  g_shells.erase(std::remove(g_shells.begin(), g_shells.end(), this), g_shells.end());
}

void stop_all_services() {
  const std::scoped_lock lock(g_shells_lock);
  g_stop_all = true;
  for (ServiceShell* shell : g_shells) boost::asio::post(shell->io(), shell->guarded([shell] { shell->stop(); }));
}

void ServiceShell::stop() {
  if (lifecycle_.state() == State::kFault) {
    exit_code_ = kExitFault;
    log_->error("stopping in FAULT ({}): exit code {}", lifecycle_.reason(), kExitFault);
  }
  if (lifecycle_.state() != State::kShutdown) {
    const State from = lifecycle_.state();
    lifecycle_.shutdown();
    transition(from);
  }
  heartbeat_timer_.cancel();
  listen_timer_.cancel();
  signals_.cancel();
  io_.stop();
}

int ServiceShell::run() {
  dispatcher_.open();
  {
    const std::scoped_lock lock(g_shells_lock);
    g_shells.push_back(this);
    if (g_stop_all) boost::asio::post(io_, guarded([this] { stop(); }));
  }
  io_.run();
  dispatcher_.close();  // Cyclone may still deliver until the readers go
  return exit_code_;
}

void ServiceShell::heartbeat() {
  check_roster();
  publish_status();
  heartbeat_timer_.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(options_.heartbeat_s)));
  heartbeat_timer_.async_wait(guarded([this](const boost::system::error_code& ec) {
    if (!ec) heartbeat();
  }));
}

dds_layer::QosPtr ServiceShell::status_writer_qos() const {
  auto qos = dds_layer::make_qos(dds_layer::QosProfile::kLatchedState);
  const std::string tag = status_writer_tag(options_.telescope_id, self());
  dds_qset_userdata(qos.get(), tag.data(), tag.size());
  return qos;
}

void ServiceShell::publish_status() {
  // While listening in STANDBY nothing is published: the first status says
  // what the service is (ENABLED with --enable, or FAULT for a second
  // instance), so no one acts on a status that is about to change. Others
  // know this one meanwhile from its status writer's tag.
  if (listening_ && lifecycle_.state() == State::kStandby) return;
  mao_msg_ComponentStatus s{};
  copy_name(s.telescope_id, options_.telescope_id);
  copy_name(s.service, options_.service);
  s.sequence_number = ++status_sequence_;
  s.writer_incarnation = dds_layer::process_incarnation();
  s.source_time_ns = now_ns();
  copy_name(s.host, host_name());
  s.pid = static_cast<std::int64_t>(getpid());
  s.state = to_wire(lifecycle_.state());
  copy_name(s.reason, counters_.input_late ? late_reason_ : lifecycle_.reason());
  s.input_late = counters_.input_late;
  s.deadline_misses = counters_.deadline_misses;
  s.samples_in = counters_.samples_in;
  s.samples_out = counters_.samples_out;
  s.rejected = counters_.rejected;
  ShellKeys keys;
  keys.heartbeat_s = options_.heartbeat_s;
  keys.started_ns = started_ns_;
  keys.lost = lost_text_;
  keys.other_instance = other_text_;
  keys.standby = standing_by_;
  std::string detail = detail_ ? detail_() : std::string();
  // A write made under the service's lock is deferred (dds_layer/events.hpp)
  // and, should it fail then, counted instead of returned: said in every
  // status of this process, so a samples_out that includes it is not taken
  // for delivered; logged once per new count.
  if (const std::uint64_t failed = dds_layer::deferred_write_failures(); failed > 0) {
    detail += (detail.empty() ? "write_failures=" : " write_failures=") + std::to_string(failed);
    if (g_logged_write_failures.exchange(failed) != failed) {
      log_->warn("{} deferred DDS write(s) failed in this process (a sample counted as written was not)", failed);
    }
  }
  copy_name(s.detail, join_detail(detail, format_shell_keys(keys), sizeof s.detail - 1));
  if (status_writer_.write(s) < 0) log_->warn("status write failed");
}

void ServiceShell::transition(State from) {
  const State to = lifecycle_.state();
  log_->info("{} -> {}: {}", to_string(from), to_string(to), lifecycle_.reason());
  if (state_hook_ && from != to) state_hook_(from, to);
  publish_status();
}

void ServiceShell::fault(const std::string& reason) {
  const State from = lifecycle_.state();
  lifecycle_.fault(reason);
  log_->error("FAULT: {}", reason);
  transition(from);
}

void ServiceShell::set_input_late(bool late, const std::string& why, bool update_reason) {
  if (late == counters_.input_late && (!late || !update_reason || why == late_reason_)) return;
  counters_.input_late = late;
  late_reason_ = why;
  if (late) {
    log_->warn("input late: {}", why);
  } else {
    log_->info("input resumed");
  }
  publish_status();
}

void ServiceShell::acknowledge(const mao_msg_OperatorCommand& cmd, mao_msg_AckResult result,
                               const std::string& reason) {
  mao_msg_OperatorAck ack{};
  copy_name(ack.telescope_id, options_.telescope_id);
  copy_name(ack.service, options_.service);
  ack.command_id = cmd.command_id;
  std::memcpy(ack.issuer, cmd.issuer, sizeof ack.issuer);
  ack.result = result;
  copy_name(ack.reason, reason);
  // The command itself, as received (idl/mao.idl: the acks are the audit
  // trail). A foreign writer's number that names no kind cannot be written
  // as the enum (the write would fail and the ack be lost): CMD_UNKNOWN, the
  // reason giving the number.
  ack.kind = dds_layer::is_command_kind(dds_layer::received_kind(cmd)) ? cmd.kind : mao_msg_CMD_UNKNOWN;
  ack.value_count = cmd.value_count;
  std::memcpy(ack.values, cmd.values, sizeof ack.values);
  if (ack_writer_.write(ack) < 0) log_->warn("ack write failed for command {}", cmd.command_id);
}

void ServiceShell::on_operator_command(const mao_msg_OperatorCommand& cmd) {
  const std::string target = field(cmd.service);
  if (target != options_.service && target != "*") return;  // the telescope: our partition
  handle_command(cmd);
}

void ServiceShell::handle_command(const mao_msg_OperatorCommand& cmd) {
  const std::string issuer = field(cmd.issuer);
  for (const auto& r : remembered_) {
    if (r.command_id == cmd.command_id && r.issuer == issuer) {
      // Re-sent (maoctl retries until acknowledged): the same answers, not done again.
      // The issuer sent it once and it was done once: to the issuer the
      // answer is the one it would have had (COMPLETED with what was done),
      // never "already done", which would say someone else had done it.
      log_->info("operator command {} from {} again: answered as before, not done again", cmd.command_id, issuer);
      for (const auto& [result, reason] : r.acks) acknowledge(cmd, result, reason);
      return;
    }
  }
  if (remembered_.size() >= kRememberedCommands) remembered_.pop_front();
  remembered_.push_back(Remembered{issuer, cmd.command_id, {{mao_msg_ACK_ACCEPTED, "received"}}});
  // The kind as an integer first: a foreign writer's may name no kind
  // (dds_layer/received_command.hpp), and is answered, never dropped.
  const std::uint32_t kind = dds_layer::received_kind(cmd);
  log_->info("operator command {} (kind {}) from {}", cmd.command_id, kind, issuer);
  acknowledge(cmd, mao_msg_ACK_ACCEPTED, "received");
  if (!dds_layer::is_command_kind(kind)) {
    finish_command(cmd, {false, "unknown command kind " + std::to_string(kind) + " (the kinds are 0 to " +
                                    std::to_string(dds_layer::kLastCommandKind) + ")"});
    return;
  }
  if (cmd.kind == mao_msg_CMD_ENABLE && listening_ && lifecycle_.state() == State::kStandby) {
    if (deferred_enable_) {  // a newer ENABLE replaces the earlier one, which is answered now
      finish_command(*deferred_enable_, {false, "superseded by ENABLE " + std::to_string(cmd.command_id)});
    }
    deferred_enable_ = cmd;
    log_->info("command {}: ENABLE when done listening for another live {}", cmd.command_id, options_.service);
    return;
  }
  std::optional<CommandOutcome> outcome;
  if (cmd.kind == mao_msg_CMD_ACCEPT_WRITER) {
    outcome = accept_writer(cmd);
  } else if (handler_) {
    outcome = handler_(cmd);
  }
  if (!outcome) {
    const std::string refused = lifecycle_command(cmd.kind);
    outcome = CommandOutcome{refused.empty(), refused.empty() ? std::string("done") : refused};
  }
  finish_command(cmd, *outcome);
}

CommandOutcome ServiceShell::accept_writer(const mao_msg_OperatorCommand& cmd) {
  const auto half = [&](int k, std::uint64_t& out) {
    const double v = cmd.values[k];
    if (!(v >= 0.0 && v <= 4294967295.0) || v != std::floor(v)) return false;
    out = static_cast<std::uint64_t>(v);
    return true;
  };
  std::uint64_t high = 0, low = 0;
  if (cmd.value_count != 2 || !half(0, high) || !half(1, low)) {
    return {false, "ACCEPT_WRITER needs 2 values, the incarnation's high and low 32 bits as whole numbers 0..4294967295"};
  }
  accepted_ = (high << 32U) | low;
  char hex[24];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(*accepted_));
  log_->warn("operator accepted writer {}: every stream of {} it writes follows it from its next sample", hex,
             options_.service);
  return {true, std::string("writer ") + hex + " accepted: every stream of " + options_.service +
                    " it writes follows it from its next sample"};
}

std::string ServiceShell::lifecycle_command(mao_msg_OperatorCommandKind kind) {
  const State from = lifecycle_.state();
  std::string refused;
  switch (kind) {
    case mao_msg_CMD_ENABLE:
    case mao_msg_CMD_RECOVER:
      refused = refusal_for_other();
      if (refused.empty()) refused = kind == mao_msg_CMD_ENABLE ? lifecycle_.enable() : lifecycle_.recover();
      break;
    case mao_msg_CMD_DISABLE: refused = lifecycle_.disable(); break;
    case mao_msg_CMD_STATUS: publish_status(); return {};
    default: return "not a command for the " + options_.service;
  }
  if (refused.empty()) transition(from);
  return refused;
}

void ServiceShell::finish_command(const mao_msg_OperatorCommand& cmd, const CommandOutcome& outcome) {
  if (!outcome.ok) ++counters_.rejected;
  const auto result = outcome.ok ? mao_msg_ACK_COMPLETED : mao_msg_ACK_REJECTED;
  const std::string issuer = field(cmd.issuer);
  for (auto& r : remembered_) {
    if (r.command_id == cmd.command_id && r.issuer == issuer) {
      r.acks = {{mao_msg_ACK_ACCEPTED, "received"}, {result, outcome.reason}};
    }
  }
  acknowledge(cmd, result, outcome.reason);
  log_->info("command {}: {} ({})", cmd.command_id, outcome.ok ? "completed" : "rejected", outcome.reason);
}

void ServiceShell::end_listening() {
  listening_ = false;
  hear_listening_instances();
  check_roster();
  if (options_.start_enabled && lifecycle_.state() == State::kStandby) {
    const State from = lifecycle_.state();
    std::string refused = refusal_for_other();
    if (refused.empty()) refused = lifecycle_.enable();
    if (refused.empty()) {
      transition(from);
    } else if (standing_by_) {
      log_->info("--enable --standby: hot standby while {} is live", other_text_);
    } else {
      log_->error("--enable: not enabled: {}", refused);
    }
  }
  if (deferred_enable_) {
    const auto cmd = *deferred_enable_;
    deferred_enable_.reset();
    const std::string refused = lifecycle_command(mao_msg_CMD_ENABLE);
    finish_command(cmd, {refused.empty(), refused.empty() ? std::string("done") : refused});
  }
  publish_status();
}

void ServiceShell::hear_listening_instances() {
  std::array<dds_instance_handle_t, 256> handles{};
  const dds_return_t n = dds_get_matched_publications(status_reader_.get(options_.service), handles.data(), handles.size());
  const Instance me = self();
  for (std::size_t k = 0; k < std::min<std::size_t>(n > 0 ? static_cast<std::size_t>(n) : 0, handles.size()); ++k) {
    dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(status_reader_.get(options_.service), handles[k]);
    if (ep == nullptr) continue;
    void* value = nullptr;
    std::size_t size = 0;
    if (ep->qos != nullptr && dds_qget_userdata(ep->qos, &value, &size) && value != nullptr) {
      auto other = parse_status_writer_tag(std::string_view(static_cast<const char*>(value), size),
                                           options_.telescope_id);
      if (other && other->service == me.service && other->incarnation != me.incarnation) {
        const bool known = std::any_of(roster_.instances().begin(), roster_.instances().end(), [&](const Instance& i) {
          return i.service == other->service && i.incarnation == other->incarnation;
        });
        if (!known) {  // still listening itself (nothing published yet): live as of now
          other->heard_ns = now_ns();
          roster_.heard(*other);
        }
      }
      dds_free(value);
    }
    dds_builtintopic_free_endpoint(ep);
  }
}

Instance ServiceShell::self() const {
  Instance me;
  me.service = options_.service;
  me.incarnation = dds_layer::process_incarnation();
  me.host = host_name();
  me.pid = static_cast<std::int64_t>(getpid());
  me.started_ns = started_ns_;
  me.heartbeat_s = options_.heartbeat_s;
  return me;
}

std::optional<Instance> ServiceShell::other_instance() const {
  const Instance me = self();
  auto others = roster_.others(me.service, me.incarnation, now_ns());
  if (others.empty()) return std::nullopt;
  return others.front();  // the roster keeps a component's instances senior first
}

std::string ServiceShell::refusal_for_other() const {
  const auto other = other_instance();
  if (!other || !senior(*other, self())) return {};
  return "another " + options_.service + " of " + options_.telescope_id + " is live: " + describe(*other) +
         " started earlier; this one (" + describe(self()) + ") does not act until it is gone";
}

bool ServiceShell::may_act() const {
  return lifecycle_.state() == State::kEnabled && !listening_ && refusal_for_other().empty();
}

void ServiceShell::on_status(const mao_msg_ComponentStatus& s) {
  const std::string component = field(s.service);
  if (component == options_.service && s.writer_incarnation == dds_layer::process_incarnation()) return;  // own
  const ShellKeys keys = parse_shell_keys(field(s.detail));
  Instance i;
  i.service = component;
  i.incarnation = s.writer_incarnation;
  i.host = field(s.host);
  i.pid = s.pid;
  i.started_ns = keys.started_ns;
  i.heartbeat_s = keys.heartbeat_s;
  i.shutdown = s.state == mao_msg_STATE_SHUTDOWN;
  i.heard_ns = now_ns();
  if (std::find(heard_.begin(), heard_.end(), i.incarnation) == heard_.end()) {
    if (heard_.size() >= kMaxRosterInstances) heard_.pop_front();
    heard_.push_back(i.incarnation);
  }
  roster_.heard(i);
  heard_status_ = true;
}

// Heard, and now LOST, or no longer in the roster: it shut down, or a live
// instance of its component replaced it once it was LOST (roster.hpp).
bool ServiceShell::gone(std::uint64_t incarnation, std::int64_t now) const noexcept {
  if (std::find(heard_.begin(), heard_.end(), incarnation) == heard_.end()) return false;
  for (const auto& i : roster_.instances()) {
    if (i.incarnation == incarnation) return roster_.lost(i, now);
  }
  return true;
}

bool ServiceShell::accepted(std::uint64_t incarnation, std::int64_t) const noexcept {
  return accepted_ && *accepted_ == incarnation;
}

void ServiceShell::check_roster() {
  const std::int64_t now = now_ns();
  std::string lost;
  for (const auto& i : roster_.lost_components(now)) {
    if (!lost.empty()) lost += ",";
    lost += i.service + "@" + i.host + ":" + std::to_string(i.pid);
  }
  const auto other = other_instance();
  const std::string other_text = other ? describe(*other) : std::string();
  bool changed = lost != lost_text_ || other_text != other_text_;
  if (lost != lost_text_) {
    if (!lost.empty()) log_->warn("LOST (no status for {} heartbeat periods): {}", kLostAfterHeartbeats, lost);
  }
  if (other_text != other_text_ && other) {
    log_->error("another live {} of {}: {} ({} this one {})", options_.service, options_.telescope_id, other_text,
                senior(*other, self()) ? "started before" : "started after", describe(self()));
  }
  lost_text_ = lost;
  other_text_ = other_text;
  const std::string refused = refusal_for_other();
  if (!refused.empty() && lifecycle_.state() != State::kFault && lifecycle_.state() != State::kShutdown) {
    if (!options_.hot_standby) {
      fault(refused);  // publishes
      return;
    }
    if (lifecycle_.state() == State::kEnabled) {  // cannot be while listening first; a late-heard senior
      const State from = lifecycle_.state();
      lifecycle_.disable();
      transition(from);
    }
    standing_by_ = true;
  } else if (refused.empty() && standing_by_) {
    standing_by_ = false;
    log_->warn("hot standby: no other live {} now: taking over", options_.service);
    if (options_.start_enabled && !listening_ && lifecycle_.state() == State::kStandby) {
      const State from = lifecycle_.state();
      if (lifecycle_.enable().empty()) transition(from);
      return;
    }
    changed = true;
  }
  if (changed) publish_status();
}

}  // namespace mao::service
