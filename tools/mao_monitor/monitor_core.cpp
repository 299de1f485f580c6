#include "monitor_core.hpp"

#include "dds_layer/names.hpp"
#include "service/expected.hpp"
#include "service/roster.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <limits>
#include <ostream>
#include <set>
#include <sstream>

namespace mao::monitor {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

template <std::size_t N>
std::string text(const char (&field)[N]) {
  return std::string(field, strnlen(field, N));
}

// "[a, b, c]" with 4 significant digits, at most `shown` entries then "...".
template <std::size_t N>
std::string values(const double (&v)[N], std::size_t count, std::size_t shown = 8) {
  count = std::min(count, N);
  std::ostringstream s;
  s << std::setprecision(4) << '[';
  for (std::size_t i = 0; i < count && i < shown; ++i) s << (i ? " " : "") << v[i];
  if (count > shown) s << " ...";
  s << ']';
  return s.str();
}

const char* state_name(mao_msg_LifecycleState state) { return dds_layer::name(state); }
const char* mode_name(mao_msg_ControllerMode mode) { return dds_layer::name(mode); }
const char* ack_name(mao_msg_AckResult result) { return dds_layer::name(result); }

std::string ms(double seconds) {
  if (std::isnan(seconds)) return "-";
  std::ostringstream s;
  s << std::fixed << std::setprecision(3) << seconds * 1e3;
  return s.str();
}

}  // namespace

const char* topic_name(TopicId topic) noexcept {
  static constexpr const char* kNames[kTopicCount] = {
      "mao_epl",   "mao_elevation", "mao_homology", "mao_disturbance",      "mao_command",
      "mao_state", "mao_telemetry", "mao_status",   "mao_operator_command", "mao_operator_ack",
      "mao_weather"};
  return kNames[static_cast<std::size_t>(topic)];
}

double rate_hz(std::uint64_t samples, double interval_s) noexcept {
  return interval_s > 0.0 ? static_cast<double>(samples) / interval_s : 0.0;
}

void EplTimeRing::add(std::uint64_t sequence, std::int64_t source_time_ns) noexcept {
  entries_[sequence % kSize] = Entry{sequence, source_time_ns, true};
}

std::optional<std::int64_t> EplTimeRing::find(std::uint64_t sequence) const noexcept {
  const Entry& e = entries_[sequence % kSize];
  if (e.used && e.sequence == sequence) return e.time_ns;
  return std::nullopt;
}

std::string compact(const mao_msg_EplMeasurement& s) {
  std::size_t invalid = 0;
  for (std::size_t i = 0; i < std::min<std::size_t>(s.radiator_count, mao_msg_kMaxRadiators); ++i) invalid += !s.valid[i];
  std::ostringstream o;
  o << "seq " << s.sequence_number << " y_m " << values(s.epl_m, s.radiator_count);
  if (invalid) o << " invalid " << invalid;
  o << " src " << text(s.source);
  return o.str();
}
std::string compact(const mao_msg_Elevation& s) {
  std::ostringstream o;
  o << "seq " << s.sequence_number << " el_deg " << std::setprecision(6) << s.elevation_deg;
  return o.str();
}
std::string compact(const mao_msg_Weather& s) {
  std::ostringstream o;
  o << "seq " << s.sequence_number << " wind_m_per_s " << std::setprecision(4) << s.wind_m_per_s << " tmp_c "
    << s.temperature_c << " el_deg " << std::setprecision(6) << s.elevation_deg << " src " << text(s.source);
  return o.str();
}
std::string compact(const mao_msg_HomologyCorrection& s) {
  std::ostringstream o;
  o << "seq " << s.sequence_number << " el_deg " << std::setprecision(6) << s.elevation_deg
    << " g_m " << values(s.g_m, s.radiator_count) << (s.in_range ? "" : " OUT-OF-RANGE");
  return o.str();
}
std::string compact(const mao_msg_Disturbance& s) {
  std::ostringstream o;
  o << "seq " << s.sequence_number << " t_s " << std::setprecision(6) << s.scenario_time_s
    << " w_m " << values(s.w_m, s.radiator_count);
  return o.str();
}
std::string compact(const mao_msg_SubreflectorCommand& s) {
  std::ostringstream o;
  o << "seq " << s.sequence_number << " epl " << s.epl_sequence << " u_m "
    << values(s.u_m, s.axis_count);
  bool any = false;
  for (std::size_t i = 0; i < std::min<std::size_t>(s.axis_count, mao_msg_kMaxAxes); ++i) {
    any |= s.saturated[i] != mao_msg_SATURATION_NONE;
  }
  if (any) o << " SATURATED";
  return o.str();
}
std::string compact(const mao_msg_SubreflectorState& s) {
  std::ostringstream o;
  o << "seq " << s.sequence_number << " cmd " << s.command_sequence << " p_m "
    << values(s.p_m, s.axis_count) << " target_m " << values(s.target_m, s.axis_count)
    << (s.holding ? " HOLDING" : "");
  return o.str();
}
std::string compact(const mao_msg_ControllerTelemetry& s) {
  std::ostringstream o;
  o << "seq " << s.sequence_number << " epl " << s.epl_sequence << " " << mode_name(s.mode)
    << " xi_m " << values(s.xi_hat_m, s.axis_count) << " v_m_times_s " << values(s.v_m_times_s, s.axis_count)
    << " u_m " << values(s.u_m, s.axis_count);
  return o.str();
}
std::string compact(const mao_msg_ComponentStatus& s) {
  return text(s.service) + " " + state_name(s.state);
}
std::string compact(const mao_msg_OperatorCommand& s) {
  std::ostringstream o;
  o << "id " << s.command_id << " to " << text(s.service) << " kind " << static_cast<int>(s.kind)
    << " from " << text(s.issuer);
  return o.str();
}
std::string compact(const mao_msg_OperatorAck& s) {
  return "id " + std::to_string(s.command_id) + " " + text(s.service) + " " + ack_name(s.result) +
         (s.reason[0] ? ": " + text(s.reason) : "");
}

MonitorState::MonitorState(std::string telescope_id, bool deadline_enabled)
    : telescope_id_(std::move(telescope_id)), deadline_enabled_(deadline_enabled) {}

bool MonitorState::mine(const char* telescope_id) const {
  return std::strncmp(telescope_id, telescope_id_.c_str(), 32) == 0;
}

MonitorState::Counter& MonitorState::count(TopicId topic) {
  Counter& c = counters_[static_cast<std::size_t>(topic)];
  ++c.interval;
  ++c.total;
  return c;
}

template <class T>
bool MonitorState::keep(TopicId topic, const T& s) {
  if (!mine(s.telescope_id)) return false;
  count(topic);
  std::get<std::optional<T>>(latest_) = s;
  return true;
}

void MonitorState::on_epl(const mao_msg_EplMeasurement& s, std::int64_t) {
  if (keep(TopicId::kEpl, s)) epl_times_.add(s.sequence_number, s.source_time_ns);
}
void MonitorState::on_elevation(const mao_msg_Elevation& s, std::int64_t) { keep(TopicId::kElevation, s); }
void MonitorState::on_homology(const mao_msg_HomologyCorrection& s, std::int64_t) { keep(TopicId::kHomology, s); }
void MonitorState::on_disturbance(const mao_msg_Disturbance& s, std::int64_t) { keep(TopicId::kDisturbance, s); }
void MonitorState::on_command(const mao_msg_SubreflectorCommand& s, std::int64_t) { keep(TopicId::kCommand, s); }
void MonitorState::on_state(const mao_msg_SubreflectorState& s, std::int64_t) {
  if (!keep(TopicId::kState, s)) return;
  if (s.command_sequence == 0) return;  // no command applied yet
  if (last_state_epl_sequence_ == s.epl_sequence) return;  // the same command again
  last_state_epl_sequence_ = s.epl_sequence;
  if (const auto epl_time = epl_times_.find(s.epl_sequence)) {
    drive_latency_.record(s.command_applied_time_ns - *epl_time);
  } else {
    ++unmatched_states_;
  }
}
void MonitorState::on_telemetry(const mao_msg_ControllerTelemetry& s, std::int64_t receive_ns) {
  if (keep(TopicId::kTelemetry, s)) telemetry_latency_.record(receive_ns - s.source_time_ns);
}
void MonitorState::on_status(const mao_msg_ComponentStatus& s, std::int64_t) {
  if (keep(TopicId::kStatus, s)) components_[text(s.service)] = s;
}
void MonitorState::on_operator_command(const mao_msg_OperatorCommand& s, std::int64_t) {
  keep(TopicId::kOperatorCommand, s);
}
void MonitorState::on_operator_ack(const mao_msg_OperatorAck& s, std::int64_t) { keep(TopicId::kOperatorAck, s); }
void MonitorState::on_weather(const mao_msg_Weather& s, std::int64_t) { keep(TopicId::kWeather, s); }
void MonitorState::on_deadline_missed(TopicId topic, std::uint32_t total_count) {
  Counter& c = counters_[static_cast<std::size_t>(topic)];
  c.deadline_total = std::max(c.deadline_total, total_count);
}
void MonitorState::on_incompatible_qos(TopicId topic) {
  counters_[static_cast<std::size_t>(topic)].incompatible = true;
}

Report MonitorState::take_report(double interval_s, std::int64_t now_ns) {
  Report r;
  r.interval_s = interval_s;
  static_assert(std::tuple_size_v<decltype(latest_)> == kTopicCount);
  const auto latests = std::apply(
      [](const auto&... sample) {
        return std::array<std::string, kTopicCount>{(sample ? compact(*sample) : std::string())...};
      },
      latest_);
  for (std::size_t i = 0; i < kTopicCount; ++i) {
    Counter& c = counters_[i];
    TopicReport& t = r.topics[i];
    t.topic = static_cast<TopicId>(i);
    t.samples = c.interval;
    t.total = c.total;
    t.rate_hz = rate_hz(c.interval, interval_s);
    if (deadline_enabled_) t.deadline_misses = c.deadline_total - c.deadline_reported;
    t.latest = latests[i];
    if (c.incompatible) r.incompatible_qos.emplace_back(topic_name(t.topic));
    c.deadline_reported = c.deadline_total;
    c.interval = 0;
  }
  r.epl_to_drive = drive_latency_.summary();
  r.epl_to_telemetry = telemetry_latency_.summary();
  r.unmatched_states = unmatched_states_;
  drive_latency_.reset();
  telemetry_latency_.reset();
  unmatched_states_ = 0;
  for (const auto& [name, s] : components_) {
    const double age_s = static_cast<double>(now_ns - s.source_time_ns) * 1e-9;
    const auto keys = service::parse_shell_keys(text(s.detail));
    ComponentReport c{name, state_name(s.state), text(s.reason), s.input_late, age_s, false};
    if (s.state != mao_msg_STATE_SHUTDOWN && age_s > service::kLostAfterHeartbeats * keys.heartbeat_s) {
      std::ostringstream why;
      why << std::fixed << std::setprecision(1) << "no status for " << age_s << " s (heartbeat " << keys.heartbeat_s
          << " s); was " << c.state << (c.reason.empty() ? "" : ": " + c.reason);
      c.state = "LOST";
      c.reason = why.str();
      c.lost = true;
      c.input_late = false;  // what it last said, not now
    }
    r.components.push_back(c);
  }
  // Components a live one reports lost= that this monitor never heard.
  const std::size_t heard = r.components.size();
  for (std::size_t i = 0; i < heard; ++i) {
    if (r.components[i].lost) continue;
    const auto& s = components_.at(r.components[i].service);
    std::stringstream list(service::parse_shell_keys(text(s.detail)).lost);
    for (std::string entry; std::getline(list, entry, ',');) {
      const std::string name = entry.substr(0, entry.find('@'));
      if (name.empty() || components_.count(name) != 0) continue;
      const bool listed = std::any_of(r.components.begin(), r.components.end(),
                                      [&](const ComponentReport& x) { return x.service == name; });
      if (listed) continue;
      r.components.push_back({name, "LOST", "reported lost by " + r.components[i].service + " (" + entry + ")",
                              false, std::numeric_limits<double>::quiet_NaN(), true});
    }
  }
  std::set<std::string> heard_names;
  for (const auto& c : r.components) heard_names.insert(c.service);
  for (const auto& name : service::missing_components(expected_, heard_names)) {
    r.components.push_back({name, "MISSING", "expected, but no status heard from it", false,
                            std::numeric_limits<double>::quiet_NaN(), true});
  }
  return r;
}

void print_report(std::ostream& out, const Report& r) {
  std::ostringstream o;
  o << "--- interval " << std::fixed << std::setprecision(2) << r.interval_s << " s\n";
  for (const auto& t : r.topics) {
    o << std::left << std::setw(21) << topic_name(t.topic) << std::right << std::fixed
      << std::setprecision(1) << std::setw(8) << t.rate_hz << " Hz " << std::setw(6) << t.samples
      << " (total " << t.total << ")";
    if (t.deadline_misses) o << " deadline_misses " << *t.deadline_misses;
    if (!t.latest.empty()) o << "  " << t.latest;
    o << '\n';
  }
  // Source timestamps from another host's clock: an impossible figure says
  // the clocks disagree, and is not printed (stats::clock_offset_suspicion).
  auto latency = [&o](const char* what, const LatencySummary& s) {
    if (const std::string why = stats::clock_offset_suspicion(s); !why.empty()) {
      o << what << ": n " << s.count << " clock offset suspected: " << why;
      return;
    }
    o << what << ": n " << s.count << " p50 " << ms(s.p50_s) << " ms p99 " << ms(s.p99_s) << " ms p99.9 " << ms(s.p999_s)
      << " ms max " << ms(s.max_s) << " ms";
  };
  latency("latency epl->drive (command applied)", r.epl_to_drive);
  if (r.unmatched_states) o << " (" << r.unmatched_states << " states without their EPL sample)";
  o << '\n';
  latency("latency epl->telemetry (received here)", r.epl_to_telemetry);
  o << '\n';
  for (const auto& c : r.components) {
    o << "component " << c.service << ": " << c.state << (c.input_late ? " INPUT-LATE" : "");
    if (!c.reason.empty()) o << " (" << c.reason << ")";
    if (std::isnan(c.age_s)) {
      o << " age - s\n";
    } else {
      o << " age " << std::fixed << std::setprecision(1) << c.age_s << " s\n";
    }
  }
  for (const auto& name : r.incompatible_qos) {
    o << "warning: " << name << ": a writer offers QoS incompatible with this reader\n";
  }
  out << o.str() << std::flush;
}

}  // namespace mao::monitor
