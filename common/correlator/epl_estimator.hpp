#pragma once
// Excess path length (EPL) per feed from correlator spectra.
//
// Per EPL period (0.5 s default), for each feed of the feed pattern:
//  1. sum the feed's spectra, channels binned N at a time (8 default), keeping
//     the bins inside [min_frequency_hz, max_frequency_hz) (19.5-22.5 GHz);
//  2. divide by the feed's bandpass-calibration spectrum C (z = S conj(C)),
//     taken from the data and retaken every calibration_interval_ns (10 s);
//  3. fit the phase of z to  phi(f) = 2 pi EPL f / c  (one parameter, through
//     the origin), with the 2 pi ambiguity resolved (fit_epl below), so the
//     result stays right past half a wavelength (~7.5 mm at 20 GHz).
//
// The EPL is relative to the calibration instant (FACTS.md: q = EPL - EPL_cal
// - G(el) + G(el_cal)); FeedEpl::reference_ns is that instant (the middle of
// the calibration period). With chain_calibrations (default) a retake only
// refreshes the bandpass: the retake period's EPL, measured against the old
// calibration, becomes the new offset, so the EPL stays relative to the first
// calibration (at the cost of one estimate's noise per retake, a random walk).
// Without it, each retake moves the reference (the group's tool's behaviour)
// and reference_ns changes.
//
// Partial spectra (SpectrumView::blocks not all set, e.g. datagrams lost):
// each bin is summed over the spectra that hold all of its channels, and the
// fit uses the bins that have data in both this period and the calibration.
// Their share of the band's bins is FeedEpl::coverage; below min_coverage
// the feed is invalid (kLowCoverage) and a first calibration is not taken.
// A bin missing from some spectra would hold its EPL at the mean time of the
// spectra it has, not of all the feed's spectra: while the EPL changes within
// a period, each channel block would then be measured at its own time and
// the fit biased (issue 24: 11 um at 0.5 mm/s, 31 um at 1.5 mm/s with 20 %
// of the datagrams lost). So each bin's sum is moved to the feed's mean time
// by a straight line through its own spectra in time (least squares on
// z(tau): sum + n (tau_feed - tau_bin) sum((tau - tau_bin) z) / sum((tau -
// tau_bin)^2)); a bin with every spectrum is unchanged, and for a change
// linear within the period the bias goes (second order is left).
//
// A feed's result is valid=false, with the reason, when it had fewer than
// min_spectra spectra, when it had no calibration before this period (its
// spectra then became the calibration), when its coverage is below
// min_coverage, or when the fit residual exceeds max_residual_m. `quality`
// for the bridge is FeedEpl::residual_m.
//
// Use: add() every spectrum (SpectrumAssembler's output, complete or
// partial); when add() returns true, result() holds a period that ended.
// Spectra may come out of time order by the assembler's window (a partial
// spectrum is delivered only when it falls out of it): given the assembler,
// add() keeps a period that has ended open ("pending") while the assembler
// still holds a spectrum of it in flight, and settle() closes it once none
// is left - so without loss a period closes on the next period's first
// spectrum, as before. A spectrum of a period already closed is counted late
// (late_total()) and ignored. flush() ends the pending period, or else the
// current one (call it until it returns false, e.g. when data stop);
// restart_time() then forgets the stream's time (after a real jump of it).
// EplPeriod::whole says whether spectra reached the period's end (a period
// the stream stopped part way through is not whole). add() and
// accumulation do not allocate; estimation does not allocate either.

#include <complex>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "correlator/feed_pattern.hpp"
#include "correlator/spectrum_assembler.hpp"

namespace mao::correlator {

struct EplEstimatorConfig {
  std::vector<std::string> feed_names{"c", "t", "r", "b", "l"};  // the profile's radiator names
  std::string pattern = "c t r b l";
  std::int64_t feed_origin_ns = 0;     // UTC ns where pattern step 0 begins
  std::int64_t period_ns = 500'000'000;
  std::int64_t period_origin_ns = 0;   // periods are [origin + k period, origin + (k+1) period)
  int bin_channels = 8;
  double min_frequency_hz = 19.5e9;
  double max_frequency_hz = 22.5e9;
  std::int64_t calibration_interval_ns = 10'000'000'000;
  bool chain_calibrations = true;
  int min_spectra = 3;             // per feed per period
  double max_residual_m = 1.0e-3;  // rms phase residual as path length at the band centre
  double min_coverage = 0.5;       // share of the band's bins with data, (0, 1]
};

enum class EplStatus : std::uint8_t {
  kOk,
  kTooFewSpectra,
  kNoCalibration,     // no calibration before this period (this period's spectra became it)
  kResidualTooHigh,
  kLowCoverage,       // too few of the band's bins had data (partial spectra)
};
const char* to_string(EplStatus s) noexcept;

struct FeedEpl {
  double epl_m = 0.0;       // relative to the calibration instant
  double residual_m = 0.0;  // rms phase residual x c / (2 pi f_centre)
  double sigma_m = 0.0;     // standard error of epl_m from the residual (this period's fit only)
  int spectra = 0;
  int partial_spectra = 0;  // of `spectra`, incomplete ones
  double coverage = 0.0;    // share of the bins fitted (data in this period and the calibration)
  bool valid = false;
  EplStatus status = EplStatus::kTooFewSpectra;
  std::int64_t reference_ns = 0;  // calibration instant epl_m is relative to (0 = none yet)
  bool bandpass_taken = false;    // the bandpass calibration was (re)taken from this period
};

struct EplPeriod {
  std::int64_t start_ns = 0;
  std::int64_t end_ns = 0;
  std::vector<FeedEpl> feeds;  // in feed_names order
  int skipped_spectra = 0;     // on an 'x' step of the pattern
  int late_spectra = 0;        // of closed periods, since the previous result (ignored)
  bool whole = false;          // spectra reached the end of the period
};

// The phase fit of one feed on n bins of uniformly spaced, increasing f:
//  a. coarse slope from the mean phase step between neighbouring bins
//     (arg sum u_i conj(u_{i-1}), u = z/|z|), refined by a least-squares line
//     on the residual phases: EPL_slope = slope c / (2 pi);
//  b. the phase phi_0 at the band centre f0 is measured modulo 2 pi; the
//     cycle count n = round((2 pi EPL_slope f0 / c - phi_0) / 2 pi) that the
//     slope predicts gives EPL_1 = (phi_0 + 2 pi n) c / (2 pi f0);
//  c. refit through the origin on the phases unwrapped about EPL_1.
// Step b needs the slope's EPL within half a wavelength (~7 mm) of the truth;
// its standard error is ~2.8 mm x the per-bin phase noise (rad) for 375 bins.
struct PhaseFit {
  double epl_m = 0.0;
  double slope_epl_m = 0.0;  // step a
  double residual_rad = 0.0;
  double residual_m = 0.0;
  double sigma_m = 0.0;
};
// f_hz increasing; bins may be missing (gaps): step a uses only neighbours
// closer than 1.5 df_hz (df_hz = 0: the mean spacing, for a gapless band).
PhaseFit fit_epl(const std::complex<double>* z, const double* f_hz, std::size_t n, double df_hz = 0.0) noexcept;

class EplEstimator {
 public:
  // Throws std::invalid_argument naming the bad setting.
  explicit EplEstimator(EplEstimatorConfig config);

  // Folds one spectrum in. True: a period ended and result() holds it. With
  // `in_flight` (the assembler the spectrum came from), a period that ends
  // while it still holds spectra of that period stays pending; call
  // settle(*in_flight) after each add() then.
  bool add(const SpectrumView& spectrum, const SpectrumAssembler* in_flight = nullptr) noexcept;
  // Closes the pending period if `in_flight` holds no spectrum of it; true if result() was produced.
  bool settle(const SpectrumAssembler& in_flight) noexcept;
  // Ends the pending period, or else the one being accumulated, if it has
  // any spectra; true if result() was produced (call until false).
  bool flush() noexcept;
  // After flush(): forgets the periods seen, so the next spectrum starts a
  // period whatever its time (the stream's time jumped, e.g. backwards).
  void restart_time() noexcept;
  const EplPeriod& result() const noexcept { return result_; }
  // The period being accumulated: whether it has spectra up to its end, and no pending one before it.
  bool current_whole() const noexcept;
  bool has_pending() const noexcept { return pending_.active; }
  std::uint64_t late_total() const noexcept { return late_total_; }
  std::uint64_t partial_total() const noexcept { return partial_total_; }

  // Lower-level: the feed of a spectrum (or FeedPattern::kSkip), accumulate
  // one spectrum for one feed into the current period, and estimate from what was accumulated (then reset).
  int feed_of(const SpectrumView& spectrum) const noexcept;
  void accumulate(int feed, const SpectrumView& spectrum) noexcept;
  const EplPeriod& estimate(std::int64_t start_ns, std::int64_t end_ns) noexcept;

  std::size_t bins() const noexcept { return bin_frequency_hz_.size(); }
  int first_channel() const noexcept { return first_channel_; }
  const std::vector<double>& bin_frequency_hz() const noexcept { return bin_frequency_hz_; }
  const EplEstimatorConfig& config() const noexcept { return config_; }
  const FeedPattern& pattern() const noexcept { return pattern_; }

 private:
  // What one period has gathered.
  struct Accumulator {
    std::vector<std::complex<double>> sums;  // feeds x bins
    std::vector<std::complex<double>> time_sums;  // feeds x bins: sum of tau z (tau: s into the period)
    std::vector<double> bin_t1, bin_t2;      // feeds x bins: sum of tau, of tau^2 over the spectra holding the bin
    std::vector<double> feed_t1;             // feeds: sum of tau over the feed's spectra (counts)
    std::int64_t tau_origin_ns = 0;          // tau = 0: the first spectrum folded in
    bool have_tau_origin = false;
    std::vector<int> bin_counts;             // feeds x bins: spectra holding the bin
    std::vector<int> counts;                 // feeds
    std::vector<int> partial;                // feeds
    std::int64_t period = 0;
    std::int64_t newest_end_ns = 0;          // latest end of a spectrum in it
    int skipped = 0;
    bool have_data = false;
    bool active = false;
  };
  void reset(Accumulator& a) noexcept;
  // Moves each of feed f's bin sums to the mean time of the feed's spectra
  // (the loss-free time), from the times its own spectra cover.
  void balance_times(std::size_t f) noexcept;
  void fold(Accumulator& a, const SpectrumView& s) noexcept;
  const EplPeriod& estimate(Accumulator& a) noexcept;  // then reset
  std::int64_t start_of(std::int64_t period) const noexcept { return config_.period_origin_ns + period * config_.period_ns; }

  EplEstimatorConfig config_;
  FeedPattern pattern_;
  int first_channel_ = 0;
  double bin_spacing_hz_ = 0.0;
  std::vector<double> bin_frequency_hz_;
  std::vector<std::uint64_t> bin_blocks_;          // bins: the channel blocks a bin needs
  Accumulator current_, pending_;
  std::vector<std::complex<double>> calibration_;  // feeds x bins
  std::vector<std::uint8_t> calibration_has_;      // feeds x bins: the calibration had data there
  std::vector<bool> has_calibration_;
  std::vector<std::int64_t> bandpass_end_ns_;      // end of the period the bandpass came from
  std::vector<std::int64_t> reference_ns_;
  std::vector<double> offset_m_;
  std::vector<std::complex<double>> work_;         // bins
  std::vector<double> work_f_;                     // bins
  std::int64_t closed_ = 0;                        // newest period closed (valid with have_closed_)
  bool have_closed_ = false;
  int late_ = 0;
  std::uint64_t late_total_ = 0;
  std::uint64_t partial_total_ = 0;
  EplPeriod result_;
};

}  // namespace mao::correlator
