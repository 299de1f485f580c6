#include "services/mao_actuator/cosmos_backend.hpp"

#include <algorithm>
#include <boost/asio/post.hpp>
#include <cmath>
#include <limits>
#include <sstream>
#include <spdlog/spdlog.h>
#include <stdexcept>

#include "services/mao_actuator/cosmos_offsets_file.hpp"

namespace mao::services {

namespace {

Eigen::Index axis_index(const control::TelescopeProfile& p, char name) {
  Eigen::Index found = -1;
  for (std::size_t i = 0; i < p.axis_names.size(); ++i) {
    const std::string& n = p.axis_names[i];
    if (n.size() == 1 && (n[0] == name || n[0] == name - 'A' + 'a')) found = static_cast<Eigen::Index>(i);
  }
  if (found < 0 || p.axis_count() != 2 || p.axis_names.size() != 2) {
    std::string names;
    for (const auto& n : p.axis_names) names += (names.empty() ? "" : ", ") + n;
    throw std::invalid_argument("COSMOS drive: profile " + p.name + " has axes [" + names +
                                "]; COSMOS moves exactly the axes X and Z");
  }
  return found;
}

// The tighter of the profile's limits (converted to mm) and COSMOS's.
cosmos::AxisLimits effective(const control::TelescopeProfile& p, Eigen::Index i, double mm_per_unit,
                             const cosmos::AxisLimits& c, const char* name) {
  const double travel = p.travel_limit(i) * mm_per_unit;
  const double step_min = p.step_min(i) * mm_per_unit;
  const double step_max = p.step_max(i) * mm_per_unit;
  cosmos::AxisLimits l{std::min(travel, c.travel_mm), std::max(step_min, c.step_min_mm), std::min(step_max, c.step_max_mm)};
  if (!(travel <= c.travel_mm && step_min >= c.step_min_mm && step_max <= c.step_max_mm)) {
    spdlog::warn("COSMOS drive: axis {}: profile limits (travel {} mm, step {} .. {} mm) are looser than COSMOS's; "
                 "using travel {} mm, step {} .. {} mm",
                 name, travel, step_min, step_max, l.travel_mm, l.step_min_mm, l.step_max_mm);
  }
  return l;
}

double checked_mm_per_unit(double metres_per_unit) {
  if (!std::isfinite(metres_per_unit) || metres_per_unit <= 0.0) {
    throw std::invalid_argument("COSMOS drive: metres per unit " + std::to_string(metres_per_unit) + " must be > 0");
  }
  return metres_per_unit * 1000.0;
}

}  // namespace

CosmosDrive::CosmosDrive(boost::asio::io_context& io, const control::TelescopeProfile& profile,
                         double metres_per_unit, CosmosDriveOptions options)
    : mm_per_unit_(checked_mm_per_unit(metres_per_unit)),
      x_index_(axis_index(profile, 'X')),
      z_index_(axis_index(profile, 'Z')),
      options_(std::move(options)),
      limiter_(effective(profile, x_index_, mm_per_unit_, cosmos::kCosmosLimitsX, "X"),
               effective(profile, z_index_, mm_per_unit_, cosmos::kCosmosLimitsZ, "Z")),
      io_(io),
      client_(io, options_.client),
      plant_(profile.time_constant_s),
      target_(Eigen::VectorXd::Zero(2)),
      dry_run_(options_.dry_run),
      unknown_(Eigen::VectorXd::Constant(2, std::numeric_limits<double>::quiet_NaN())) {
  if (!std::isfinite(options_.weather_interval_s) || options_.weather_interval_s < 0.0) {
    throw std::invalid_argument("COSMOS drive: weather interval " + std::to_string(options_.weather_interval_s) +
                                " s must be >= 0");
  }
  if (!(options_.late_reply_s > 0.0)) {  // NaN too
    throw std::invalid_argument("COSMOS drive: late-reply bound " + std::to_string(options_.late_reply_s) +
                                " s must be > 0");
  }
  if (options_.state_file.empty()) {
    throw std::invalid_argument("COSMOS drive: no state file for COSMOS's offsets (--cosmos-state-file)");
  }
  for (const auto& n : profile.axis_names) {
    axis_order_ += (axis_order_.empty() ? "" : ",") + n;
    confirm_form_ += (confirm_form_.empty() ? "" : ",") + n + "=<m>";
  }
  for (Eigen::Index i = 0; i < profile.axis_count(); ++i) {
    if (std::isinf(profile.slew_limit_per_s(i))) {
      spdlog::warn("COSMOS drive: profile {} has no slew limit on axis {}: a flood of commands moves COSMOS by up "
                   "to step_max per exchange",
                   profile.name, profile.axis_names[static_cast<std::size_t>(i)]);
    }
  }
  next_weather_ = std::chrono::steady_clock::now();
  spdlog::info("COSMOS drive: {}:{}, X = axis {}, Z = axis {}, {} mm per unit{}, state file {}", options_.client.host,
               options_.client.port, x_index_, z_index_, mm_per_unit_, dry_run_ ? ", DRY RUN" : "",
               options_.state_file);
  if (options_.assume_zero) {
    const RestoredOffsets old = read_cosmos_offsets(options_.state_file, options_.telescope_id);
    if (old.offsets && (old.offsets->x_mm != 0.0 || old.offsets->z_mm != 0.0)) {
      spdlog::warn("COSMOS drive: state file {} said x {} mm, z {} mm; --cosmos-assume-zero overrides it",
                   options_.state_file, old.offsets->x_mm, old.offsets->z_mm);
    }
    set_known(0.0, 0.0);
    if (!persist()) throw std::invalid_argument("COSMOS drive: --cosmos-assume-zero: " + persist_error_);
    spdlog::warn("COSMOS drive: ASSUMING COSMOS holds x 0 mm, z 0 mm (--cosmos-assume-zero: a fresh emulator); "
                 "written to {}",
                 options_.state_file);
  } else {
    const RestoredOffsets r = read_cosmos_offsets(options_.state_file, options_.telescope_id);
    if (r.offsets) {
      const double tx = limiter_.limits(cosmos::Axis::kX).travel_mm, tz = limiter_.limits(cosmos::Axis::kZ).travel_mm;
      if (std::abs(r.offsets->x_mm) > tx || std::abs(r.offsets->z_mm) > tz) {
        std::ostringstream why;
        why << "state file " << options_.state_file << ": x " << r.offsets->x_mm << " mm, z " << r.offsets->z_mm
            << " mm is beyond the travel limits (" << tx << ", " << tz << " mm)";
        offsets_problem_ = why.str();
      } else {
        set_known(r.offsets->x_mm, r.offsets->z_mm);
        spdlog::info("COSMOS drive: restored COSMOS's offsets x {} mm, z {} mm from {}", r.offsets->x_mm,
                     r.offsets->z_mm, options_.state_file);
      }
    } else {
      offsets_problem_ = r.problem;
    }
    if (!offsets_known_) {
      counts_.last_error = offsets_problem_;
      spdlog::error("COSMOS drive: {}; nothing is sent until an operator confirms the offsets COSMOS holds: {}",
                    offsets_problem_, offsets_trouble());
    }
  }
  if (options_.link_at_start) set_link(true);
  link_ = client_.status();
}

CosmosDrive::~CosmosDrive() { client_.stop(); }

void CosmosDrive::stop() { set_link(false); }

void CosmosDrive::set_link(bool allowed) {
  if (allowed == link_open_) return;
  link_open_ = allowed;
  if (allowed) {
    client_.start();
  } else {
    client_.stop();
    spdlog::info("COSMOS drive: link to {}:{} closed: nothing is sent or polled until it may talk to COSMOS again",
                 options_.client.host, options_.client.port);
  }
  link_ = client_.status();
}

const char* CosmosDrive::kind() const noexcept {
  return dry_run_ ? "COSMOS pushsub (dry run: nothing sent)" : "COSMOS pushsub";
}

template <class F>
auto CosmosDrive::locked(F f) {
  return [this, alive = std::weak_ptr<int>(alive_), dispatcher = options_.dispatcher, f = std::move(f)](const auto& result) {
    const auto body = [&] {
      if (alive.expired()) return;
      f(result);
      link_ = client_.status();
    };
    if (dispatcher) {
      dispatcher->run(body);
    } else {
      body();
    }
  };
}

bool CosmosDrive::on_link_thread() const {
  return options_.dispatcher == nullptr || io_.get_executor().running_in_this_thread();
}

cosmos_net::LinkStatus CosmosDrive::link_status() const { return on_link_thread() ? client_.status() : link_; }

void CosmosDrive::post_pump() {
  if (pump_posted_) return;
  pump_posted_ = true;
  boost::asio::post(io_, [this, alive = std::weak_ptr<int>(alive_), dispatcher = options_.dispatcher] {
    dispatcher->run([&] {
      if (alive.expired()) return;
      pump_posted_ = false;
      pump();
    });
  });
}

bool CosmosDrive::set_dry_run(bool on) {
  if (on == dry_run_) return true;
  dry_run_ = on;
  // Leaving dry run: steps count again from what COSMOS holds.
  if (!on) limiter_.rebase(confirmed_x_mm_, confirmed_z_mm_);
  spdlog::info("COSMOS drive: dry run {}", on ? "on" : "off");
  return true;
}

void CosmosDrive::set_known(double x_mm, double z_mm) {
  confirmed_x_mm_ = x_mm;
  confirmed_z_mm_ = z_mm;
  limiter_.rebase(x_mm, z_mm);
  update_target();
  plant_.reset(target_);
  pending_ = false;  // computed against other offsets
  offsets_known_ = true;
  offsets_problem_.clear();
}

bool CosmosDrive::persist() { return persist(confirmed_x_mm_, confirmed_z_mm_); }

bool CosmosDrive::persist(double x_mm, double z_mm) {
  const std::string why = write_cosmos_offsets(options_.state_file, options_.telescope_id, CosmosOffsets{x_mm, z_mm});
  next_persist_retry_ = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  if (!why.empty()) {
    ++counts_.state_write_errors;
    if (persist_error_ != why) spdlog::error("COSMOS drive: {}: nothing is sent until it is written", why);
    persist_error_ = why;
    counts_.last_error = why;
    return false;
  }
  ++counts_.state_writes;
  if (!persist_error_.empty()) spdlog::info("COSMOS drive: state file {} written again", options_.state_file);
  persist_error_.clear();
  return true;
}

std::string CosmosDrive::offsets_trouble() const {
  if (!offsets_known_) {
    // The status reason holds 127 characters: the file's problem is in the detail (last_error) and the log.
    return "COSMOS offsets unknown: confirm with `" + options_.confirm_hint + " --offsets " + confirm_form_ + "`";
  }
  if (!persist_error_.empty()) return "COSMOS offsets not saved: " + persist_error_;
  return {};
}

std::string CosmosDrive::confirm_offsets(const Eigen::VectorXd& offsets) {
  if (offsets.size() != 2 || !offsets.allFinite()) return "expected 2 finite offsets (" + axis_order_ + ")";
  if (pushsub_in_flight_) return "a pushsub is in flight: confirm again once it is answered";
  const double x = cosmos::quantise_mm(offsets(x_index_) * mm_per_unit_);
  const double z = cosmos::quantise_mm(offsets(z_index_) * mm_per_unit_);
  const double tx = limiter_.limits(cosmos::Axis::kX).travel_mm, tz = limiter_.limits(cosmos::Axis::kZ).travel_mm;
  if (std::abs(x) > tx || std::abs(z) > tz) {
    std::ostringstream why;
    why << "x " << x << " mm, z " << z << " mm is beyond COSMOS's travel limits (" << tx << ", " << tz << " mm)";
    return why.str();
  }
  // Taken only once it is saved: a failed write changes nothing.
  if (!persist(x, z)) return persist_error_;
  const bool was_known = offsets_known_;
  const double old_x = confirmed_x_mm_, old_z = confirmed_z_mm_;
  set_known(x, z);
  spdlog::warn("COSMOS drive: the operator confirmed COSMOS holds x {} mm, z {} mm{}; written to {}", x, z,
               was_known ? " (was " + std::to_string(old_x) + ", " + std::to_string(old_z) + ")" : "",
               options_.state_file);
  return {};
}

void CosmosDrive::set_target(const Eigen::VectorXd& target) {
  ++counts_.targets;
  if (target.size() != 2 || !target.allFinite()) {
    ++counts_.targets_refused;
    std::ostringstream why;
    why << "target refused: [" << target.transpose() << "]: "
        << (target.size() != 2 ? std::to_string(target.size()) + " values, expected 2 (Z, X)" : "not finite");
    counts_.last_error = why.str();
    spdlog::warn("COSMOS drive: {}", counts_.last_error);
    return;
  }
  if (pending_) ++counts_.superseded;
  desired_x_mm_ = target(x_index_) * mm_per_unit_;
  desired_z_mm_ = target(z_index_) * mm_per_unit_;
  pending_ = true;
  // Dry run touches no link; otherwise the client is the io thread's.
  if (dry_run_ || on_link_thread()) {
    pump();
  } else {
    post_pump();
  }
}

void CosmosDrive::pump() {
  if (!pending_) return;
  if (!offsets_known_ || !persist_error_.empty()) {
    // Nothing is computed against offsets COSMOS may not hold, nor sent
    // while the last confirmation is not saved.
    if (offsets_known_ && std::chrono::steady_clock::now() >= next_persist_retry_ && persist()) {
      // saved now: go on
    } else {
      pending_ = false;
      ++counts_.held_unknown;
      return;
    }
  }
  if (!dry_run_ && (in_flight_ || !client_.idle())) return;  // waits for the link
  const cosmos::LimitedOffsets r = limiter_.apply(desired_x_mm_, desired_z_mm_);  // finite: checked
  pending_ = false;
  if (!r.any_send()) return;
  const std::optional<double> x = r.x.send ? std::optional<double>(r.x.offset_mm) : std::nullopt;
  const std::optional<double> z = r.z.send ? std::optional<double>(r.z.offset_mm) : std::nullopt;
  if (dry_run_) {
    ++counts_.dry_run_commands;
    spdlog::info("COSMOS drive (dry run, not sent): pushsub{}{}", x ? " x " + cosmos::format_mm(*x) : "",
                 z ? " z " + cosmos::format_mm(*z) : "");
    return;
  }
  ++counts_.commands_sent;
  in_flight_ = pushsub_in_flight_ = true;
  exchange_started_ = std::chrono::steady_clock::now();
  client_.send_offsets(x, z, locked([this](const cosmos_net::OffsetsResult& result) { on_sent(result); }));
}

void CosmosDrive::on_sent(const cosmos_net::OffsetsResult& result) {
  in_flight_ = pushsub_in_flight_ = false;
  const double before_x = confirmed_x_mm_, before_z = confirmed_z_mm_;
  if (result.x_mm) confirmed_x_mm_ = *result.x_mm;
  if (result.z_mm) confirmed_z_mm_ = *result.z_mm;
  update_target();
  // Every confirmation is saved before anything more is sent.
  if (confirmed_x_mm_ != before_x || confirmed_z_mm_ != before_z) persist();
  if (result.ok) {
    ++counts_.commands_confirmed;
    command_error_.clear();
    answered_connects_ = client_.status().counters.connects;
  } else {
    ++counts_.commands_failed;
    counts_.last_error = "command failed: " + result.error;
    // Until a command is confirmed: a pullwte answered meanwhile does not
    // make a refused command well (README, "Fault campaigns").
    command_error_ = counts_.last_error;
    limiter_.rebase(confirmed_x_mm_, confirmed_z_mm_);
  }
  pump();
}

void CosmosDrive::update_target() {
  target_(x_index_) = confirmed_x_mm_ / mm_per_unit_;
  target_(z_index_) = confirmed_z_mm_ / mm_per_unit_;
}

void CosmosDrive::advance(double dt_s) {
  if (dt_s > 0.0) plant_.step(target_, dt_s);
  if (!on_link_thread()) return;  // the next tick on the io thread does the rest
  link_ = client_.status();
  pump();
  if (options_.weather_interval_s <= 0.0 || pending_ || in_flight_ || !client_.idle()) return;
  const auto now = std::chrono::steady_clock::now();
  if (now < next_weather_) return;
  next_weather_ = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(options_.weather_interval_s));
  ++counts_.weather_polls;
  in_flight_ = true;
  exchange_started_ = now;
  client_.poll_weather(locked([this](const cosmos_net::WeatherResult& result) {
    in_flight_ = false;
    if (result.weather) {
      weather_ = TimedWeather{*result.weather, std::chrono::steady_clock::now()};
      exchange_error_.clear();
      answered_connects_ = client_.status().counters.connects;
      if (weather_sink_) weather_sink_(*result.weather);
    } else {
      ++counts_.weather_errors;
      counts_.last_error = "pullwte failed: " + result.error;
      exchange_error_ = counts_.last_error;
    }
    pump();
  }));
}

Eigen::VectorXd CosmosDrive::hold_point() const {
  Eigen::VectorXd p(2);
  p(x_index_) = limiter_.previous_mm(cosmos::Axis::kX) / mm_per_unit_;
  p(z_index_) = limiter_.previous_mm(cosmos::Axis::kZ) / mm_per_unit_;
  return p;
}

std::string CosmosDrive::trouble() const {
  // Unknown or unsaved offsets first: nothing moves until that is resolved.
  if (std::string t = offsets_trouble(); !t.empty()) return t;
  if (!link_open_) return {};  // closed on purpose (set_link): the actuator's state says why
  const cosmos_net::LinkStatus link = link_status();
  // The first connection attempt, nothing failed yet: not trouble.
  const bool first_attempt = link.state == cosmos_net::LinkState::kConnecting && link.last_error.empty();
  if (link.state != cosmos_net::LinkState::kConnected && !first_attempt) {
    std::string t = "COSMOS " + options_.client.host + ":" + std::to_string(options_.client.port) + " " +
                    cosmos_net::to_string(link.state);
    if (!link.last_error.empty()) t += ": " + link.last_error;
    return t;
  }
  // Connected again after a failure, and not yet answered: a connection
  // COSMOS accepted is not one it serves (the campaign's cosmos-disconnect:
  // every connection closed at once). Well again at the first reply.
  if (link.counters.connects > answered_connects_ && !link.last_error.empty()) {
    return "COSMOS reconnected, no reply yet (last error: " + link.last_error + ")";
  }
  if (!command_error_.empty()) return "COSMOS " + command_error_;
  if (!exchange_error_.empty()) return "COSMOS " + exchange_error_;
  if (in_flight_ && !dry_run_) {
    const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - exchange_started_).count();
    if (waited > options_.late_reply_s) {
      // Steady while it lasts (the status is republished when its reason changes).
      return "COSMOS reply late: " + std::string(pushsub_in_flight_ ? "pushsub" : "pullwte") + " unanswered for over " +
             std::to_string(std::lround(options_.late_reply_s * 1e3)) + " ms";
    }
  }
  return {};
}

CosmosDriveStatus CosmosDrive::status() const {
  CosmosDriveStatus s = counts_;
  s.link = link_status();
  s.dry_run = dry_run_;
  s.x_limits = limiter_.counts(cosmos::Axis::kX);
  s.z_limits = limiter_.counts(cosmos::Axis::kZ);
  s.confirmed_x_mm = confirmed_x_mm_;
  s.confirmed_z_mm = confirmed_z_mm_;
  s.weather = weather_;
  s.offsets_known = offsets_known_;
  return s;
}

std::string CosmosDrive::detail() const {
  const CosmosDriveStatus s = status();
  const auto& c = s.link.counters;
  std::ostringstream d;
  // Most telling first (the status detail holds 511 characters).
  d << "cosmos=" << cosmos_net::to_string(s.link.state) << " offsets=" << (s.offsets_known ? "known" : "UNKNOWN")
    << " dry_run=" << s.dry_run << " sent=" << s.commands_sent
    << " confirmed=" << s.commands_confirmed << " failed=" << s.commands_failed << " timeouts=" << c.timeouts
    << " parse_errors=" << c.parse_errors << " reconnects=" << c.reconnects
    << " dry_run_commands=" << s.dry_run_commands << " x_mm=" << s.confirmed_x_mm << " z_mm=" << s.confirmed_z_mm
    << " exchanges=" << c.exchanges << " step_clamped=" << s.x_limits.step_clamped + s.z_limits.step_clamped
    << " below_step_min=" << s.x_limits.below_step_min + s.z_limits.below_step_min
    << " travel_clamped=" << s.x_limits.travel_clamped + s.z_limits.travel_clamped
    << " held_unknown=" << s.held_unknown << " state_write_errors=" << s.state_write_errors;
  if (s.weather) d << " el_deg=" << s.weather->weather.elevation_deg;
  const std::string& err = !s.last_error.empty() ? s.last_error : s.link.last_error;
  if (!err.empty()) d << " last_error=\"" << cosmos::quote_reply(err, 150) << "\"";
  return d.str();
}

}  // namespace mao::services
