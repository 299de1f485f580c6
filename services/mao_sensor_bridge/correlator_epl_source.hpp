#pragma once
// The sensor bridge's correlator source: EPL per radiator estimated from the
// correlator's VDIF stream (FACTS.md section 2), push-based - each completed
// EPL period is handed to the bridge's sink, which publishes it.
//
//   UDP datagrams -> SpectrumAssembler -> StreamTimeGate -> EplEstimator -> EplReading
//   (correlator_net::DatagramListener and the correlator library's parts)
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
// Time by principle (--vdif-max-skew, default max(2 periods, 0.2 s)): a
// spectrum stamped more than the skew ahead of the receiver's clock, or more
// than max(2 periods, 0.2 s) off the stream's established time, is refused and counted
// (correlator::StreamTimeGate) and never becomes the reference; 4
// consecutive spectra agreeing at a new time resynchronise (a real jump).
// While spectra are refused, refusal_text() says so (the service shows
// vdif=refusing and input_late with it). A period that ends more than the
// skew before it is completed (the stream stopped mid-period and resumed
// later) is not published but counted as stale, so no EPL from before a gap
// reaches the controller.
//
// Backlog (correlator::BacklogGate): a receiver that fell behind (a host
// stall, a starved core) finds its socket buffer full of spectra whose
// periods are already stale. Working through them at full cost kept a loaded
// bridge behind for good, every later period judged stale. Instead a datagram
// whose period ended more than the stale bound before now is dropped after
// reading its header, and so is every datagram after it until one is fresh
// again (no older than half the bound): the bridge resumes on fresh spectra.
// Dropped datagrams are counted (`backlog`, with `datagrams` still counting
// everything received); while it happens backlog_text() says so (the service
// shows vdif=dropping and input_late with it). A period that lost data to the
// drop (it starts at or before the newest sample time dropped) is not
// published but counted as after_gap, like the first period after any gap.
//
// Loss: spectra that never complete are used partially (the bins whose
// channel blocks arrived; a feed needs --min-coverage of the band's bins),
// counted `partial`. A spectrum of a period already closed is counted
// `late`. A period the stream did not reach the end of is not published
// (`cut`). When the stream falls quiet (no datagram for
// end_of_stream_quiet_s), the spectra still in flight are used as they are
// and the period being accumulated is published if it is whole, so the last
// period of a stream is not lost.
// The first period after a gap (one that does not follow the previous period
// estimated) is not published either, but counted as after_gap: the stream
// may have resumed part way through it, and a period with only the feeds the
// switch visited last valid would make the controller's M^+ of those rows
// jump (by k_p M_S^+ (I - Pi) w, up to several mm for two feeds). The
// controller holds one period longer instead.
//
// Threading: datagrams and the quiet timer are handled on the io_context's
// thread. With the service's `dispatcher` (dds_layer/events.hpp) they run
// under it - the sink and every update of the counters snapshot too - so
// counters() may be read from any of the service's handlers.

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "control/telescope_profile.hpp"
#include "correlator/backlog_gate.hpp"
#include "correlator/epl_estimator.hpp"
#include "correlator/spectrum_assembler.hpp"
#include "correlator/stream_time_gate.hpp"
#include "correlator_net/udp.hpp"
#include "dds_layer/events.hpp"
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
  double max_skew_s = 0.0;                    // --vdif-max-skew; 0: max(2 periods, 0.2 s)
  double min_coverage = 0.5;                  // --min-coverage, share of the band's bins
};

// The settings validated and turned into the pipeline's configuration.
struct CorrelatorSourceConfig {
  correlator_net::ReceiverConfig receiver;
  correlator::EplEstimatorConfig estimator;
  correlator::TimeGateConfig time_gate;  // max_ahead_of_clock_ns = the skew; max_jump_ns = max(2 periods, 0.2 s)
  double period_s = 0.0;
  double max_skew_s = 0.0;              // resolved: also the stale bound
  // No datagram for this long ends the stream (see above): max(10 ms, min(T / 2, skew / 2)).
  double end_of_stream_quiet_s = 0.0;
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
  std::uint64_t stale_periods = 0;        // not published (ended more than the skew before it completed)
  std::uint64_t after_gap = 0;            // not published (the first period after a gap, maybe partial)
  std::uint64_t cut_periods = 0;          // not published (the stream did not reach the period's end)
  std::uint64_t partial_spectra = 0;      // incomplete spectra used (their bins that arrived)
  std::uint64_t late_spectra = 0;         // spectra of a period already closed (ignored)
  std::uint64_t future = 0;               // spectra refused: ahead of the receiver's clock by more than the skew
  std::uint64_t off_stream = 0;           // spectra refused: implausible against the stream's time
  std::uint64_t resyncs = 0;              // the stream's time re-established at a new time
  std::uint64_t ends_of_stream = 0;       // the stream fell quiet (the period in progress was then settled)
  std::uint64_t invalid_feeds = 0;        // feed-periods with valid = false
  std::uint64_t receive_errors = 0;
  std::uint64_t backlog_dropped = 0;      // datagrams dropped unprocessed: their periods were already stale
  std::uint64_t backlogs = 0;             // times the source began dropping a backlog
};

class CorrelatorEplSource {
 public:
  // reading: the EPL, and the period it covers [start_ns, end_ns) (VDIF UTC ns).
  using Sink = std::function<void(const EplReading& reading, std::int64_t start_ns, std::int64_t end_ns)>;

  // The receiver's UTC clock, ns since 1970 (tests inject one).
  using UtcClock = std::function<std::int64_t()>;

  // Binds the socket (throws std::runtime_error / std::invalid_argument naming
  // --vdif-listen / --vdif-group). Does not receive until start().
  CorrelatorEplSource(boost::asio::io_context& io, const CorrelatorSourceConfig& config,
                      const control::TelescopeProfile& profile, Sink sink, dds_layer::Dispatcher* dispatcher = nullptr,
                      UtcClock clock = {});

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

  void start();
  void stop();
  const char* kind() const noexcept { return "correlator"; }

  // What poll() sees of the stream.
  struct Activity {
    // Since the last datagram stored into a spectrum (nullopt: none yet).
    std::optional<std::chrono::steady_clock::duration> quiet;
    std::uint64_t accepted_spectra = 0;  // spectra the time gate accepted, in all
    // Datagrams received since the last one stored (or ever, before the
    // first), none of them stored: how many and why, e.g. "640000 datagrams
    // since the last usable one, none usable: 640000 of integration 1 ms
    // (the stream's: 10 ms)". Empty when there were none.
    std::string unusable;
  };
  // Call periodically on the io_context's thread (under the lock): refreshes
  // the counters snapshot and the refusal and backlog texts.
  Activity poll();
  // A period the stream stopped part way through, which can no longer be
  // completed in time (its end more than the stale bound ago): estimated
  // and counted as `cut` (not published), so a stream that stops for good
  // leaves no period counted nowhere. Call while the stream is silent.
  void abandon_unfinished();
  // Non-empty while spectra are being refused for their time (some since the
  // previous poll()): how many since then and why, e.g. "VDIF time refused
  // (1): 999.974 s ahead of the receiver's clock, bound --vdif-max-skew 0.200 s".
  const std::string& refusal_text() const noexcept { return refusal_text_; }
  // Non-empty while a backlog is being dropped (datagrams dropped since the
  // previous poll()): e.g. "VDIF backlog dropped (3600 datagrams, 3600 in
  // all): 0.950 s old, stale bound 0.200 s" (the last one's age). Short: it
  // is the status's reason too.
  const std::string& backlog_text() const noexcept { return backlog_text_; }
  // The stream's end, as when it falls quiet (the quiet timer calls it).
  void end_of_stream();

  const CorrelatorCounters& counters() const noexcept { return snapshot_; }
  // Short key=value text for the status detail, e.g. "frames=12800 lost=0
  // dup=0 reord=0 trunc=0 foreign=0 incomplete=0 partial=0 late=0 future=0
  // off_stream=0 resync=0 invalid=5 stale=0 after_gap=0 cut=0 backlog=0".
  std::string counters_text() const;
  // Per feed, the last period's verdict: "c:ok t:ok r:residual too high ...".
  std::string last_period_text() const;
  boost::asio::ip::udp::endpoint local_endpoint() const { return listener_.local_endpoint(); }
  double period_s() const noexcept { return period_s_; }

 private:
  // Runs f now, under the dispatcher if there is one (an io-thread entry).
  template <class F>
  void entered(F&& f) {
    if (dispatcher_) {
      dispatcher_->run(std::forward<F>(f));
    } else {
      f();
    }
  }
  void on_datagram(const std::uint8_t* data, std::size_t size);
  void on_spectrum(const correlator::SpectrumView& spectrum);
  void on_period(const correlator::EplPeriod& period);
  void refresh() noexcept;
  // Datagrams not stored into any spectrum, in all; what they were since the last one stored.
  std::uint64_t unusable_count() const noexcept;
  std::string unusable_text() const;
  void arm_quiet_timer();
  std::int64_t now_ns() const;

  Sink sink_;
  dds_layer::Dispatcher* dispatcher_;  // nullptr: single-threaded use (tests)
  double metres_per_unit_;
  double period_s_;
  std::int64_t stale_after_ns_;
  double max_skew_s_;
  UtcClock clock_;
  std::vector<std::string> names_;
  EplReading reading_;
  CorrelatorCounters snapshot_;
  std::uint64_t periods_ = 0, published_ = 0, stale_ = 0, after_gap_ = 0, cut_ = 0, invalid_ = 0, ends_ = 0;
  std::uint64_t refused_at_poll_ = 0;
  std::string refusal_text_;
  std::uint64_t dropped_at_poll_ = 0;
  std::string backlog_text_;
  std::int64_t last_period_end_ns_ = 0;  // of the previous period estimated (0: none yet)
  std::uint64_t accepted_spectra_ = 0;
  bool abandoning_ = false;  // on_period: the period is abandon_unfinished()'s
  // The last datagram stored into a spectrum, and the refusal counts then.
  std::optional<std::chrono::steady_clock::time_point> last_stored_;
  std::uint64_t unusable_at_store_ = 0;
  std::vector<correlator::EplStatus> last_status_;
  std::shared_ptr<const control::HomologyModel> homology_;
  std::function<std::optional<double>()> elevation_rad_;
  ReferenceObserver reference_observer_;
  std::vector<std::int64_t> reference_ns_;  // per feed: the calibration reference el_cal belongs to
  Eigen::VectorXd el_cal_rad_;              // per feed, NaN: not known
  Eigen::VectorXd g_cal_;                   // per feed G(el_cal), profile unit
  Eigen::VectorXd g_work_;
  std::uint64_t no_cal_elevation_ = 0;      // feed-periods invalid for want of it
  correlator::SpectrumAssembler assembler_;
  correlator::StreamTimeGate gate_;
  correlator::BacklogGate backlog_;
  correlator::EplEstimator estimator_;
  std::chrono::steady_clock::duration quiet_;
  std::uint64_t datagrams_at_tick_ = 0;
  std::chrono::steady_clock::time_point last_datagram_{};
  bool quiet_handled_ = true;               // the current quiet spell was handled (or none began)
  boost::asio::steady_timer quiet_timer_;
  bool running_ = false;
  correlator_net::DatagramListener listener_;  // last: its handler uses the members above
};

}  // namespace mao::services
