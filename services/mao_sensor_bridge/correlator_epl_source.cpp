#include "services/mao_sensor_bridge/correlator_epl_source.hpp"

#include <boost/asio/ip/address.hpp>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "config/loader.hpp"
#include "correlator/utc_time.hpp"
#include "correlator/vdif.hpp"

namespace mao::services {

namespace {

[[noreturn]] void refuse(const std::string& option, const std::string& value, const std::string& why) {
  throw std::invalid_argument(option + " " + value + ": " + why);
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

std::string number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

void require_ip(const std::string& option, const std::string& text) {
  boost::system::error_code ec;
  boost::asio::ip::make_address(text, ec);
  if (ec) refuse(option, quoted(text), "not an IP address");
}

}  // namespace

CorrelatorSourceConfig make_correlator_config(const CorrelatorSourceSettings& s,
                                              const control::TelescopeProfile& profile) {
  CorrelatorSourceConfig c;
  // Where the stream comes from.
  try {
    const auto [host, port] = correlator_net::parse_host_port(s.vdif_listen);
    c.receiver.listen.address = host;
    c.receiver.listen.port = port;
  } catch (const std::invalid_argument& e) {
    refuse("--vdif-listen", quoted(s.vdif_listen), e.what());
  }
  if (!s.vdif_group.empty()) {
    boost::system::error_code ec;
    const auto group = boost::asio::ip::make_address(s.vdif_group, ec);
    if (ec || !group.is_multicast()) refuse("--vdif-group", quoted(s.vdif_group), "not a multicast group address");
    c.receiver.listen.group = s.vdif_group;
  }
  require_ip("--vdif-interface", s.vdif_interface);
  c.receiver.listen.interface_address = s.vdif_interface;
  if (s.thread_id < -1 || s.thread_id > 1023) {
    refuse("--thread-id", std::to_string(s.thread_id), "must be 0..1023 (or -1 for any)");
  }
  if (s.thread_id >= 0) c.receiver.assembler.thread_id = static_cast<std::uint32_t>(s.thread_id);

  // Feeds: the profile's radiators by name.
  auto& e = c.estimator;
  e.feed_names = profile.radiator_names;
  e.pattern = s.feed_pattern;
  std::optional<correlator::FeedPattern> pattern;
  try {
    pattern.emplace(s.feed_pattern, profile.radiator_names);
  } catch (const std::invalid_argument& ex) {
    std::string names;
    for (const auto& n : profile.radiator_names) names += (names.empty() ? "" : " ") + n;
    refuse("--feed-pattern", quoted(s.feed_pattern),
           std::string(ex.what()) + " (the profile '" + profile.name + "' has radiators: " + names + ")");
  }
  for (std::size_t i = 0; i < profile.radiator_names.size(); ++i) {
    if (pattern->occurrences(static_cast<int>(i)) == 0) {
      c.warnings.push_back("--feed-pattern '" + s.feed_pattern + "' never visits radiator '" +
                           profile.radiator_names[i] + "': it will always be invalid");
    }
  }
  const auto origin = correlator::parse_utc_ns(s.feed_origin);
  if (!origin) {
    refuse("--feed-origin", quoted(s.feed_origin),
           "not a UTC time (ISO 8601 such as 2026-12-13T08:00:00Z, or integer ns since 1970)");
  }
  e.feed_origin_ns = *origin;

  // The EPL period against the controller's deadline.
  const double T = profile.sample_interval_s;
  c.period_s = s.epl_period_s == 0.0 ? T : s.epl_period_s;
  if (!std::isfinite(c.period_s) || c.period_s <= 0.0) refuse("--epl-period", number(s.epl_period_s), "must be > 0 s");
  if (c.period_s > 1.25 * T + 1e-12) {
    refuse("--epl-period", number(c.period_s),
           "longer than 1.25 T = " + number(1.25 * T) +
               " s (T = the profile's sample interval): the EPL writer's offered deadline would be missed on every "
               "sample and the controller would hold; give --sample-interval " + number(c.period_s) + " instead");
  }
  if (std::abs(c.period_s - T) > 1e-9 * T) {
    c.warnings.push_back("--epl-period " + number(c.period_s) + " s differs from the profile's sample interval " +
                         number(T) + " s: the controller steps once per EPL period");
  }
  e.period_ns = std::llround(c.period_s * 1e9);
  if (e.period_ns % 1'000'000 != 0) refuse("--epl-period", number(c.period_s), "must be a whole number of ms");
  // Each visited feed needs min_spectra spectra per period: refused if even
  // 5 ms integrations cannot give them, warned if 10 ms ones cannot.
  for (int ms : {5, 10}) {
    std::string short_feeds;
    double fewest = 1e300;
    for (std::size_t i = 0; i < profile.radiator_names.size(); ++i) {
      const int occ = pattern->occurrences(static_cast<int>(i));
      if (occ == 0) continue;
      const double per_period = c.period_s / (static_cast<double>(pattern->length()) * ms * 1e-3) * occ;
      if (per_period + 1e-9 < e.min_spectra) {
        short_feeds += (short_feeds.empty() ? "" : ",") + profile.radiator_names[i];
        fewest = std::min(fewest, per_period);
      }
    }
    if (short_feeds.empty()) continue;
    const std::string msg = "with " + std::to_string(ms) + " ms integrations and the pattern '" + s.feed_pattern +
                            "', feeds " + short_feeds + " get as few as " + number(fewest) +
                            " spectra per period, fewer than the " + std::to_string(e.min_spectra) + " needed";
    if (ms == 5) refuse("--epl-period", number(c.period_s), msg);
    c.warnings.push_back("--epl-period " + number(c.period_s) + ": " + msg + " (they would always be invalid)");
  }

  // Spectral processing.
  if (s.bin_channels < 1 || s.bin_channels > correlator::kValidChannels) {
    refuse("--bin-channels", std::to_string(s.bin_channels), "must be 1.." + std::to_string(correlator::kValidChannels));
  }
  e.bin_channels = s.bin_channels;
  const double f_lo = correlator::channel_frequency_hz(0);
  const double f_hi = correlator::channel_frequency_hz(correlator::kValidChannels);
  for (auto [option, v] : {std::pair{"--freq-min", s.freq_min_hz}, std::pair{"--freq-max", s.freq_max_hz}}) {
    if (!std::isfinite(v) || v < f_lo || v > f_hi) {
      refuse(option, number(v), "must be within the correlator's valid band " + number(f_lo) + ".." + number(f_hi) + " Hz");
    }
  }
  if (s.freq_min_hz >= s.freq_max_hz) {
    refuse("--freq-min", number(s.freq_min_hz), "must be below --freq-max " + number(s.freq_max_hz));
  }
  if ((s.freq_max_hz - s.freq_min_hz) < 3.0 * s.bin_channels * correlator::kChannelWidthHz) {
    refuse("--freq-max", number(s.freq_max_hz),
           "the band --freq-min..--freq-max holds fewer than 3 bins of --bin-channels " + std::to_string(s.bin_channels));
  }
  e.min_frequency_hz = s.freq_min_hz;
  e.max_frequency_hz = s.freq_max_hz;
  if (!std::isfinite(s.calibration_interval_s) || s.calibration_interval_s <= 0.0) {
    refuse("--calibration-interval", number(s.calibration_interval_s), "must be > 0 s");
  }
  if (s.calibration_interval_s < 2.0 * c.period_s) {
    refuse("--calibration-interval", number(s.calibration_interval_s),
           "must be at least two EPL periods (" + number(2.0 * c.period_s) + " s)");
  }
  e.calibration_interval_ns = std::llround(s.calibration_interval_s * 1e9);
  if (!std::isfinite(s.max_residual_m) || s.max_residual_m <= 0.0) {
    refuse("--max-residual", number(s.max_residual_m), "must be > 0 m");
  }
  e.max_residual_m = s.max_residual_m;
  if (!std::isfinite(s.min_coverage) || s.min_coverage <= 0.0 || s.min_coverage > 1.0) {
    refuse("--min-coverage", number(s.min_coverage), "must be in (0, 1]: the share of the band's bins a feed needs");
  }
  e.min_coverage = s.min_coverage;
  // Loss: spectra that cannot complete are used for the bins that arrived.
  c.receiver.assembler.deliver_partial = true;

  // Time: the skew allowed between the VDIF time and the receiver's clock,
  // ahead (a spectrum is refused) and behind (a period is stale).
  if (!std::isfinite(s.max_skew_s) || s.max_skew_s < 0.0) {
    refuse("--vdif-max-skew", number(s.max_skew_s), "must be >= 0 s (0: max(2 EPL periods, 0.2 s))");
  }
  c.max_skew_s = s.max_skew_s == 0.0 ? std::max(2.0 * c.period_s, 0.2) : s.max_skew_s;
  if (c.max_skew_s < 0.02 || c.max_skew_s > 10.0) {
    refuse("--vdif-max-skew", number(s.max_skew_s),
           "must be 0.02..10 s: a spectrum is stamped at the start of an integration of up to 10 ms and arrives "
           "after it ends, and EPL older than 10 s must not reach the controller");
  }
  c.time_gate.max_ahead_of_clock_ns = std::llround(c.max_skew_s * 1e9);
  // The stream's own time must move with the clock however large the skew
  // allowed: a jump of more than max(2 periods, 0.2 s) is refused.
  c.time_gate.max_jump_ns = std::llround(std::max(2.0 * c.period_s, 0.2) * 1e9);
  c.end_of_stream_quiet_s = std::max(0.01, std::min(c.period_s / 2.0, c.max_skew_s / 2.0));
  // The estimator checks the whole again; its message names its setting.
  try {
    correlator::EplEstimator check(e);
  } catch (const std::invalid_argument& ex) {
    throw std::invalid_argument(std::string("correlator source: ") + ex.what());
  }
  return c;
}

CorrelatorEplSource::CorrelatorEplSource(boost::asio::io_context& io, const CorrelatorSourceConfig& config,
                                         const control::TelescopeProfile& profile, Sink sink,
                                         dds_layer::Dispatcher* dispatcher, UtcClock clock)
    : sink_(std::move(sink)),
      dispatcher_(dispatcher),
      metres_per_unit_(config::metres_per_unit(profile.length_unit)),
      period_s_(config.period_s),
      stale_after_ns_(config.time_gate.max_ahead_of_clock_ns),
      max_skew_s_(config.max_skew_s),
      clock_(std::move(clock)),
      names_(profile.radiator_names),
      last_status_(profile.radiator_names.size(), correlator::EplStatus::kTooFewSpectra),
      homology_(profile.homology),
      reference_ns_(profile.radiator_names.size(), 0),
      el_cal_rad_(Eigen::VectorXd::Constant(profile.radiator_count(), std::numeric_limits<double>::quiet_NaN())),
      g_cal_(Eigen::VectorXd::Zero(profile.radiator_count())),
      g_work_(Eigen::VectorXd::Zero(profile.radiator_count())),
      assembler_(config.receiver.assembler),
      gate_(config.time_gate),
      backlog_(correlator::BacklogGateConfig{config.time_gate.max_ahead_of_clock_ns,
                                             config.time_gate.max_ahead_of_clock_ns / 2, config.estimator.period_ns,
                                             config.estimator.period_origin_ns}),
      estimator_(config.estimator),
      quiet_(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(config.end_of_stream_quiet_s))),
      quiet_timer_(io),
      listener_(io, config.receiver.listen, [this](const std::uint8_t* data, std::size_t size) {
        entered([&] { on_datagram(data, size); });
      }) {
  const auto m = static_cast<Eigen::Index>(names_.size());
  reading_.epl = Eigen::VectorXd::Zero(m);
  reading_.valid.setConstant(m, false);
  reading_.quality = Eigen::VectorXd::Zero(m);
}

std::int64_t CorrelatorEplSource::now_ns() const {
  if (clock_) return clock_();
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

void CorrelatorEplSource::start() {
  running_ = true;
  listener_.start();
  arm_quiet_timer();
}

void CorrelatorEplSource::stop() {
  running_ = false;
  quiet_timer_.cancel();
  listener_.stop();
}

void CorrelatorEplSource::arm_quiet_timer() {
  quiet_timer_.expires_after(quiet_ / 2);
  quiet_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || !running_) return;  // cancelled (or destroyed: `this` is not touched then)
    entered([this] {
      const auto now = std::chrono::steady_clock::now();
      const std::uint64_t frames = assembler_.counters().frames_accepted;
      if (frames != datagrams_at_tick_) {
        datagrams_at_tick_ = frames;
        last_datagram_ = now;
        quiet_handled_ = false;
      } else if (!quiet_handled_ && now - last_datagram_ >= quiet_) {
        quiet_handled_ = true;
        end_of_stream();
      }
    });
    arm_quiet_timer();
  });
}

void CorrelatorEplSource::on_datagram(const std::uint8_t* data, std::size_t size) {
  // The backlog rule first, on the header alone (cheap): a receiver behind
  // the stream catches up by dropping what can only make stale periods.
  if (const correlator::DecodeResult h = correlator::decode_frame(data, size); h.ok()) {
    const std::int64_t floor = gate_.established() ? gate_.stream_time_ns() - gate_.config().max_jump_ns
                                                   : std::numeric_limits<std::int64_t>::min();
    if (backlog_.drop(h.header.sample_time_ns(), now_ns(), floor)) return;
  }
  const correlator::PushResult r = assembler_.push(data, size);
  if (r.status == correlator::PushStatus::kAccepted || r.status == correlator::PushStatus::kCompleted) {
    last_stored_ = std::chrono::steady_clock::now();
    unusable_at_store_ = unusable_count();
  }
  if (r.partial) on_spectrum(*r.partial);
  if (r.spectrum) on_spectrum(*r.spectrum);
}

void CorrelatorEplSource::on_spectrum(const correlator::SpectrumView& spectrum) {
  const correlator::TimeCheck check = gate_.check(spectrum.time_ns, now_ns());
  if (!check.accepted()) return;  // counted by the gate; it is not the stream's time
  ++accepted_spectra_;
  if (check.verdict == correlator::TimeVerdict::kResynchronised) {
    // The stream's time jumped: end what was gathered at the old time (the
    // publishing rules below judge it) and start afresh.
    while (estimator_.flush()) on_period(estimator_.result());
    estimator_.restart_time();
  }
  if (estimator_.add(spectrum, &assembler_)) on_period(estimator_.result());
  if (estimator_.settle(assembler_)) on_period(estimator_.result());
}

void CorrelatorEplSource::end_of_stream() {
  ++ends_;
  // The spectra still in flight will not complete: use what arrived of them.
  while (const correlator::SpectrumView* s = assembler_.deliver_oldest()) on_spectrum(*s);
  while (estimator_.has_pending() && estimator_.flush()) on_period(estimator_.result());
  // The period being gathered is published only if the stream reached its
  // end; otherwise it stays open (the stream may resume within it).
  if (estimator_.current_whole() && estimator_.flush()) on_period(estimator_.result());
  refresh();
}

void CorrelatorEplSource::on_period(const correlator::EplPeriod& period) {
  ++periods_;
  std::vector<std::string> new_reference;
  std::int64_t new_reference_ns = 0;
  for (std::size_t i = 0; i < period.feeds.size() && i < names_.size(); ++i) {
    const auto& f = period.feeds[i];
    const auto k = static_cast<Eigen::Index>(i);
    if (f.reference_ns != reference_ns_[i]) {  // a new calibration reference: its elevation is now
      reference_ns_[i] = f.reference_ns;
      el_cal_rad_(k) = std::numeric_limits<double>::quiet_NaN();
      if (f.reference_ns != 0) {
        new_reference.push_back(names_[i]);
        new_reference_ns = f.reference_ns;
      }
    }
    bool have_cal_elevation = true;
    if (elevation_rad_ && homology_) {
      if (f.reference_ns != 0 && std::isnan(el_cal_rad_(k))) {
        if (const auto el = elevation_rad_()) {
          el_cal_rad_(k) = *el;
          homology_->evaluate(*el, g_work_);
          g_cal_(k) = g_work_(k);
        }
      }
      have_cal_elevation = f.reference_ns == 0 || !std::isnan(el_cal_rad_(k));
      if (!have_cal_elevation) ++no_cal_elevation_;
    }
    reading_.epl(k) = f.epl_m / metres_per_unit_ + g_cal_(k);
    reading_.valid(k) = f.valid && have_cal_elevation;
    reading_.quality(k) = f.residual_m / metres_per_unit_;
    last_status_[i] = f.status;
    if (!reading_.valid(k)) ++invalid_;
  }
  if (!new_reference.empty() && reference_observer_) reference_observer_(new_reference, new_reference_ns);
  const std::int64_t age = now_ns() - period.end_ns;
  const bool after_gap = last_period_end_ns_ != 0 && period.start_ns != last_period_end_ns_;
  last_period_end_ns_ = period.end_ns;
  if (abandoning_) {
    ++cut_;
  } else if (age > stale_after_ns_) {
    ++stale_;
  } else if (!period.whole) {
    ++cut_;
  } else if (after_gap || period.start_ns <= backlog_.last_dropped_ns()) {
    ++after_gap_;
  } else if (sink_) {
    ++published_;
    sink_(reading_, period.start_ns, period.end_ns);
  }
  refresh();
}

void CorrelatorEplSource::refresh() noexcept {
  const auto& a = assembler_.counters();
  snapshot_.datagrams = a.datagrams + backlog_.counters().dropped;
  snapshot_.frames = a.frames_accepted;
  snapshot_.lost = a.frames_lost;
  snapshot_.duplicated = a.duplicates;
  snapshot_.reordered = a.reordered;
  snapshot_.truncated = a.truncated + a.oversized;
  snapshot_.foreign = a.foreign_thread + a.wrong_integration;
  snapshot_.undecodable = a.undecodable;
  snapshot_.late = a.late;
  snapshot_.spectra = a.spectra_completed;
  snapshot_.incomplete_spectra = a.spectra_dropped;
  snapshot_.periods = periods_;
  snapshot_.published = published_;
  snapshot_.stale_periods = stale_;
  snapshot_.after_gap = after_gap_;
  snapshot_.invalid_feeds = invalid_;
  snapshot_.cut_periods = cut_;
  snapshot_.partial_spectra = estimator_.partial_total();
  snapshot_.late_spectra = estimator_.late_total();
  snapshot_.future = gate_.counters().ahead_of_clock;
  snapshot_.off_stream = gate_.counters().off_stream;
  snapshot_.resyncs = gate_.counters().resyncs;
  snapshot_.ends_of_stream = ends_;
  snapshot_.receive_errors = listener_.receive_errors();
  snapshot_.backlog_dropped = backlog_.counters().dropped;
  snapshot_.backlogs = backlog_.counters().backlogs;
}

std::uint64_t CorrelatorEplSource::unusable_count() const noexcept {
  const auto& a = assembler_.counters();
  return a.truncated + a.oversized + a.undecodable + a.foreign_thread + a.wrong_integration + a.duplicates + a.late +
         backlog_.counters().dropped;
}

std::string CorrelatorEplSource::unusable_text() const {
  const std::uint64_t n = unusable_count() - unusable_at_store_;
  if (n == 0) return {};
  const auto& a = assembler_.counters();
  std::ostringstream out;
  out << n << " datagrams " << (last_stored_ ? "since the last usable one" : "received") << ", none usable (in all: ";
  const char* sep = "";
  const auto part = [&](std::uint64_t count, const std::string& what) {
    if (count == 0) return;
    out << sep << count << " " << what;
    sep = ", ";
  };
  part(a.wrong_integration, "of integration " + std::to_string(a.last_wrong_integration_ms) + " ms (the stream's: " +
                                std::to_string(assembler_.integration_ms()) + " ms)");
  part(a.foreign_thread, "of thread " + std::to_string(a.last_foreign_thread) + " (--thread-id " +
                             (assembler_.config().thread_id ? std::to_string(*assembler_.config().thread_id) : "any") +
                             ")");
  part(a.truncated + a.oversized, "not 1312 bytes");
  part(a.undecodable, std::string("undecodable (") + correlator::to_string(a.last_decode_error) + ")");
  part(a.duplicates, "duplicated");
  part(a.late, "late");
  part(backlog_.counters().dropped, "dropped as backlog");
  out << ")";
  return out.str();
}

void CorrelatorEplSource::abandon_unfinished() {
  const auto end = estimator_.current_end_ns();
  if (!end || estimator_.has_pending() || estimator_.current_whole()) return;
  if (now_ns() - *end <= stale_after_ns_) return;  // the stream may still complete it in time
  abandoning_ = true;
  if (estimator_.flush()) on_period(estimator_.result());
  abandoning_ = false;
}

CorrelatorEplSource::Activity CorrelatorEplSource::poll() {
  const auto now = std::chrono::steady_clock::now();
  refresh();
  const auto& g = gate_.counters();
  if (g.refused() != refused_at_poll_) {
    const correlator::TimeCheck& last = gate_.last_refusal();
    const double off_s = static_cast<double>(last.off_ns) * 1e-9;
    // Short: it is the status's reason too (127 characters with the endpoint).
    std::ostringstream out;
    out.setf(std::ios::fixed);
    out.precision(3);
    out << "VDIF time refused (" << (g.refused() - refused_at_poll_) << "): " << std::abs(off_s) << " s "
        << correlator::to_string(last.verdict);
    if (last.verdict == correlator::TimeVerdict::kAheadOfClock) {
      out << ", bound --vdif-max-skew " << max_skew_s_ << " s";
    } else {
      out << ", bound " << static_cast<double>(gate_.config().max_jump_ns) * 1e-9 << " s ("
          << gate_.config().resync_spectra << " in a row resync)";
    }
    refusal_text_ = out.str();
    refused_at_poll_ = g.refused();
  } else {
    refusal_text_.clear();
  }
  const std::uint64_t dropped = backlog_.counters().dropped;
  if (dropped != dropped_at_poll_) {
    std::ostringstream out;
    out.setf(std::ios::fixed);
    out.precision(3);
    out << "VDIF backlog dropped (" << (dropped - dropped_at_poll_) << " datagrams, " << dropped
        << " in all): " << static_cast<double>(backlog_.last_dropped_age_ns()) * 1e-9 << " s old, stale bound "
        << max_skew_s_ << " s";
    backlog_text_ = out.str();
    dropped_at_poll_ = dropped;
  } else {
    backlog_text_.clear();
  }
  Activity activity;
  if (last_stored_) activity.quiet = now - *last_stored_;
  activity.accepted_spectra = accepted_spectra_;
  activity.unusable = unusable_text();
  return activity;
}

std::string CorrelatorEplSource::counters_text() const {
  const auto& c = snapshot_;
  return "frames=" + std::to_string(c.frames) + " lost=" + std::to_string(c.lost) +
         " dup=" + std::to_string(c.duplicated) + " reord=" + std::to_string(c.reordered) +
         " trunc=" + std::to_string(c.truncated) + " foreign=" + std::to_string(c.foreign + c.undecodable) +
         " incomplete=" + std::to_string(c.incomplete_spectra) + " partial=" + std::to_string(c.partial_spectra) +
         " late=" + std::to_string(c.late_spectra) + " future=" + std::to_string(c.future) +
         " off_stream=" + std::to_string(c.off_stream) + " resync=" + std::to_string(c.resyncs) +
         " invalid=" + std::to_string(c.invalid_feeds) + " stale=" + std::to_string(c.stale_periods) +
         " after_gap=" + std::to_string(c.after_gap) + " cut=" + std::to_string(c.cut_periods) +
         " backlog=" + std::to_string(c.backlog_dropped);
}

std::string CorrelatorEplSource::last_period_text() const {
  std::string out;
  for (std::size_t i = 0; i < names_.size(); ++i) {
    out += (i == 0 ? "" : " ") + names_[i] + ":" + correlator::to_string(last_status_[i]);
  }
  return out;
}

}  // namespace mao::services
