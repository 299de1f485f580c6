#pragma once
// The sensor bridge's correlator source: EPL per radiator estimated from the
// correlator's VDIF stream (FACTS.md section 2), push-based - each completed
// EPL period is handed to the bridge's sink, which publishes it.
//
//   UDP datagrams -> SpectrumAssembler -> EplEstimator -> EplReading
//   (correlator_net::CorrelatorEplPipeline)
//
// Feeds are the profile's radiators, matched by name: the feed pattern's
// tokens must be radiator names (or 'x'); reading(i) is radiator i of the
// profile whatever the order of the pattern. A radiator the pattern never
// visits is always invalid (warned at start-up).
//
// What a reading means (so the controller cannot tell this source from the
// simulated one): epl = the estimator's EPL relative to its first bandpass
// calibration, in the profile's length unit; valid = the estimator's verdict
// for that feed (enough spectra, calibrated, residual <= --max-residual);
// quality = the fit's rms phase residual as a path length (profile unit).
//
// A period that ends more than max(2 periods, 0.2 s) before it is completed
// (the stream stopped mid-period and resumed later) is not published but
// counted as stale, so no EPL from before a gap reaches the controller.
// The first period after a gap (one that does not follow the previous period
// estimated) is not published either, but counted as after_gap: the stream
// may have resumed part way through it, and a period with only the feeds the
// switch visited last valid would make the controller's M^+ of those rows
// jump (by k_p M_S^+ (I - Pi) w, up to several mm for two feeds). The
// controller holds one period longer instead.
//
// Threading: datagrams are handled on the io_context's thread. With a
// `lock` (the service's Dispatcher mutex) the period handler - the sink and
// every update of the counters snapshot - runs under it, so status() may be
// called from any thread that holds the lock.

#include <boost/asio/io_context.hpp>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "control/telescope_profile.hpp"
#include "correlator_net/udp.hpp"
#include "services/mao_sensor_bridge/epl_source.hpp"

namespace mao::services {

// The command-line settings of the correlator source, as given.
struct CorrelatorSourceSettings {
  std::string vdif_listen = "0.0.0.0:11111";  // --vdif-listen ADDR:PORT
  std::string vdif_group;                     // --vdif-group, multicast; empty: none
  std::string vdif_interface = "0.0.0.0";     // --vdif-interface, for the join
  std::string feed_pattern = "c t r b l";     // --feed-pattern
  std::string feed_origin = "0";              // --feed-origin, UTC (ISO 8601 or ns)
  double epl_period_s = 0.0;                  // --epl-period; 0: the profile's sample interval T
  int bin_channels = 8;                       // --bin-channels
  double freq_min_hz = 19.5e9;                // --freq-min
  double freq_max_hz = 22.5e9;                // --freq-max
  double calibration_interval_s = 10.0;       // --calibration-interval
  double max_residual_m = 1.0e-3;             // --max-residual
  int thread_id = -1;                         // --thread-id; -1: any
};

// The settings validated and turned into the pipeline's configuration.
struct CorrelatorSourceConfig {
  correlator_net::ReceiverConfig receiver;
  correlator::EplEstimatorConfig estimator;
  double period_s = 0.0;
  std::vector<std::string> warnings;  // for the log (e.g. a radiator the pattern never visits)
};

// Throws std::invalid_argument naming the option and the value, e.g.
// "--feed-pattern 'c t q': ...", "--epl-period 0.8: longer than 1.25 T ...".
CorrelatorSourceConfig make_correlator_config(const CorrelatorSourceSettings& settings,
                                              const control::TelescopeProfile& profile);

// Every outcome the source counts (cumulative since start).
struct CorrelatorCounters {
  std::uint64_t datagrams = 0;            // received
  std::uint64_t frames = 0;               // stored into a spectrum
  std::uint64_t lost = 0;                 // frames missing from incomplete spectra
  std::uint64_t duplicated = 0;
  std::uint64_t reordered = 0;
  std::uint64_t truncated = 0;            // wrong size (short or long)
  std::uint64_t foreign = 0;              // other thread id or integration length
  std::uint64_t undecodable = 0;
  std::uint64_t late = 0;                 // frames of a spectrum already dropped
  std::uint64_t spectra = 0;              // complete
  std::uint64_t incomplete_spectra = 0;   // dropped
  std::uint64_t periods = 0;              // EPL periods estimated
  std::uint64_t published = 0;            // readings handed to the sink
  std::uint64_t stale_periods = 0;        // not published (ended before a gap)
  std::uint64_t after_gap = 0;            // not published (the first period after a gap, maybe partial)
  std::uint64_t invalid_feeds = 0;        // feed-periods with valid = false
  std::uint64_t receive_errors = 0;
};

class CorrelatorEplSource {
 public:
  // reading: the EPL, and the period it covers [start_ns, end_ns) (VDIF UTC ns).
  using Sink = std::function<void(const EplReading& reading, std::int64_t start_ns, std::int64_t end_ns)>;

  // Binds the socket (throws std::runtime_error / std::invalid_argument naming
  // --vdif-listen / --vdif-group). Does not receive until start().
  CorrelatorEplSource(boost::asio::io_context& io, const CorrelatorSourceConfig& config,
                      const control::TelescopeProfile& profile, Sink sink, std::recursive_mutex* lock = nullptr);

  // The correlator's EPL is relative to its bandpass calibration (FACTS:
  // q = EPL - EPL_cal - G(el) + G(el_cal)). So that the controller, which
  // subtracts G(el), sees what the simulated source gives, each feed's
  // reading is EPL_rel + G(el_cal), with el_cal the elevation when that
  // feed's calibration reference was taken (from `elevation`, the newest
  // mao_elevation; nullopt = none heard yet). A feed whose calibration
  // elevation is not known yet is invalid; it takes the first elevation heard
  // afterwards. Without an elevation
  // function no term is added (tests of the estimation path).
  void set_elevation_source(std::function<std::optional<double>()> elevation_rad) {
    elevation_rad_ = std::move(elevation_rad);
  }
  // Called (under the lock) when feeds take a new calibration reference - at
  // the first period each feed sees, and on a retake without chaining - with
  // those feeds' names and the reference instant (UTC ns). The EPLs are
  // relative to the surface and subreflector at that instant, so the service
  // logs it for the operator.
  using ReferenceObserver = std::function<void(const std::vector<std::string>& feeds, std::int64_t reference_ns)>;
  void set_reference_observer(ReferenceObserver observer) { reference_observer_ = std::move(observer); }
  // The elevation (rad) each feed's calibration reference was taken at; NaN: not known yet.
  const Eigen::VectorXd& calibration_elevation_rad() const noexcept { return el_cal_rad_; }

  void start() { pipeline_.start(); }
  void stop() { pipeline_.stop(); }
  const char* kind() const noexcept { return "correlator"; }

  // Call periodically on the io_context's thread (under the lock): refreshes
  // the counters snapshot. Returns the time since the last spectrum (nullopt
  // before the first).
  std::optional<std::chrono::steady_clock::duration> poll();

  const CorrelatorCounters& counters() const noexcept { return snapshot_; }
  // Short key=value text for the status detail, e.g.
  // "frames=12800 lost=0 dup=0 reord=0 trunc=0 foreign=0 incomplete=0 invalid=5 stale=0".
  std::string counters_text() const;
  // Per feed, the last period's verdict: "c:ok t:ok r:residual too high ...".
  std::string last_period_text() const;
  boost::asio::ip::udp::endpoint local_endpoint() const { return pipeline_.local_endpoint(); }
  double period_s() const noexcept { return period_s_; }

 private:
  void on_period(const correlator::EplPeriod& period);
  void refresh() noexcept;

  Sink sink_;
  std::recursive_mutex* lock_;
  double metres_per_unit_;
  double period_s_;
  std::int64_t stale_after_ns_;
  std::vector<std::string> names_;
  EplReading reading_;
  CorrelatorCounters snapshot_;
  std::uint64_t periods_ = 0, published_ = 0, stale_ = 0, after_gap_ = 0, invalid_ = 0;
  std::int64_t last_period_end_ns_ = 0;  // of the previous period estimated (0: none yet)
  std::uint64_t spectra_seen_ = 0;
  std::chrono::steady_clock::time_point last_spectrum_{};
  std::vector<correlator::EplStatus> last_status_;
  std::shared_ptr<const control::HomologyModel> homology_;
  std::function<std::optional<double>()> elevation_rad_;
  ReferenceObserver reference_observer_;
  std::vector<std::int64_t> reference_ns_;  // per feed: the calibration reference el_cal belongs to
  Eigen::VectorXd el_cal_rad_;              // per feed, NaN: not known
  Eigen::VectorXd g_cal_;                   // per feed G(el_cal), profile unit
  Eigen::VectorXd g_work_;
  std::uint64_t no_cal_elevation_ = 0;      // feed-periods invalid for want of it
  correlator_net::CorrelatorEplPipeline pipeline_;
};

}  // namespace mao::services
