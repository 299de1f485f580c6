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
                                         std::recursive_mutex* lock)
    : sink_(std::move(sink)),
      lock_(lock),
      metres_per_unit_(config::metres_per_unit(profile.length_unit)),
      period_s_(config.period_s),
      stale_after_ns_(std::max<std::int64_t>(2 * config.estimator.period_ns, 200'000'000)),
      names_(profile.radiator_names),
      last_status_(profile.radiator_names.size(), correlator::EplStatus::kTooFewSpectra),
      homology_(profile.homology),
      reference_ns_(profile.radiator_names.size(), 0),
      el_cal_rad_(Eigen::VectorXd::Constant(profile.radiator_count(), std::numeric_limits<double>::quiet_NaN())),
      g_cal_(Eigen::VectorXd::Zero(profile.radiator_count())),
      g_work_(Eigen::VectorXd::Zero(profile.radiator_count())),
      pipeline_(io, config.receiver, config.estimator,
                [this](const correlator::EplPeriod& p) { on_period(p); }) {
  const auto m = static_cast<Eigen::Index>(names_.size());
  reading_.epl = Eigen::VectorXd::Zero(m);
  reading_.valid.setConstant(m, false);
  reading_.quality = Eigen::VectorXd::Zero(m);
}

void CorrelatorEplSource::on_period(const correlator::EplPeriod& period) {
  std::unique_lock<std::recursive_mutex> guard;
  if (lock_) guard = std::unique_lock<std::recursive_mutex>(*lock_);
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
  const std::int64_t now_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  const std::int64_t age = now_ns - period.end_ns;
  const bool after_gap = last_period_end_ns_ != 0 && period.start_ns != last_period_end_ns_;
  last_period_end_ns_ = period.end_ns;
  if (age > stale_after_ns_) {
    ++stale_;
  } else if (after_gap) {
    ++after_gap_;
  } else if (sink_) {
    ++published_;
    sink_(reading_, period.start_ns, period.end_ns);
  }
  refresh();
}

void CorrelatorEplSource::refresh() noexcept {
  const auto& a = pipeline_.counters();
  snapshot_.datagrams = a.datagrams;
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
}

std::optional<std::chrono::steady_clock::duration> CorrelatorEplSource::poll() {
  const auto now = std::chrono::steady_clock::now();
  const std::uint64_t spectra = pipeline_.counters().spectra_completed;
  if (spectra != spectra_seen_) {
    spectra_seen_ = spectra;
    last_spectrum_ = now;
  }
  refresh();
  if (spectra_seen_ == 0) return std::nullopt;
  return now - last_spectrum_;
}

std::string CorrelatorEplSource::counters_text() const {
  const auto& c = snapshot_;
  return "frames=" + std::to_string(c.frames) + " lost=" + std::to_string(c.lost) +
         " dup=" + std::to_string(c.duplicated) + " reord=" + std::to_string(c.reordered) +
         " trunc=" + std::to_string(c.truncated) + " foreign=" + std::to_string(c.foreign + c.undecodable) +
         " incomplete=" + std::to_string(c.incomplete_spectra) + " invalid=" + std::to_string(c.invalid_feeds) +
         " stale=" + std::to_string(c.stale_periods) + " after_gap=" + std::to_string(c.after_gap);
}

std::string CorrelatorEplSource::last_period_text() const {
  std::string out;
  for (std::size_t i = 0; i < names_.size(); ++i) {
    out += (i == 0 ? "" : " ") + names_[i] + ":" + correlator::to_string(last_status_[i]);
  }
  return out;
}

}  // namespace mao::services
