// The sensor bridge's correlator source in-process (no DDS): option
// validation with messages naming the option, feeds mapped to the profile's
// radiators by name, units, the counters, stale periods, and the safety
// cases of issue 9 (spectra with implausible times, a real jump of the
// stream's time, datagram loss, late spectra, the end of a stream).
// Datagrams go over UDP on 127.0.0.1 to an ephemeral port; the test runs the
// io_context itself, one spectrum at a time, and the source's UTC clock is
// the test's (it follows the stream), so nothing depends on timing except
// the end-of-stream tests, which wait for the stream's quiet.

#include <gtest/gtest.h>

#include <boost/asio/io_context.hpp>
#include <algorithm>
#include <chrono>
#include <cstring>
#include <vector>

#include <cmath>
#include <functional>
#include <iostream>
#include <optional>
#include <random>

#include "config/loader.hpp"
#include "correlator/synthesizer.hpp"
#include "correlator/utc_time.hpp"
#include "correlator_net/udp.hpp"
#include "services/mao_sensor_bridge/correlator_epl_source.hpp"
#include "services/mao_sensor_bridge/vdif_condition.hpp"

namespace mao::services {
namespace {

namespace corr = mao::correlator;

control::TelescopeProfile profile_mm() { return config::load_profile("nobeyama45m-paper-mm"); }  // T = 0.1 s, c t r b l

CorrelatorSourceSettings loopback_settings() {
  CorrelatorSourceSettings s;
  s.vdif_listen = "127.0.0.1:0";
  return s;
}

// The message of make_correlator_config's refusal ("" if accepted).
std::string refusal(const CorrelatorSourceSettings& s) {
  try {
    make_correlator_config(s, profile_mm());
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// Issue 24 item 14: what the bridge says of its VDIF input, one state with
// its own reason, judged afresh each check (vdif_condition.hpp). On main
// the reason of a refusal stood through a later backlog drop and silence,
// and a refused stream that stopped was "accepted again" (vdif=ok).
TEST(VdifCondition, EachStateIsItsOwnReasonAndNoNewsIsNotRecovery) {
  VdifObservation o;
  o.period_s = 0.5;
  o.since_start_s = 10.0;
  o.endpoint = "127.0.0.1:1";
  o.quiet_s = 0.01;
  o.accepted_since = true;
  EXPECT_EQ(classify_vdif(o).state, VdifState::kOk);
  // Refused since the last check: refusing, its reason.
  o.previous = VdifState::kOk;
  o.accepted_since = false;
  o.refusal = "VDIF time refused (3): 2.000 s off the stream";
  auto c = classify_vdif(o);
  EXPECT_EQ(c.state, VdifState::kRefusing);
  EXPECT_EQ(c.reason, "VDIF time refused (3): 2.000 s off the stream on 127.0.0.1:1");
  // The refusals stop and nothing is accepted (the stream stopped): still
  // refusing, not ok - until the quiet is 1.5 periods long: silent, its own reason.
  o.previous = c.state;
  o.refusal.clear();
  o.quiet_s = 0.7;
  EXPECT_EQ(classify_vdif(o).state, VdifState::kRefusing);
  EXPECT_TRUE(classify_vdif(o).reason.empty()) << "no news: the reason stands";
  o.quiet_s = 0.76;
  o.quiet_since_utc = "2026-12-22T07:00:00.000Z";
  c = classify_vdif(o);
  EXPECT_EQ(c.state, VdifState::kSilent);
  EXPECT_EQ(c.reason, "no VDIF spectra since 2026-12-22T07:00:00.000Z on 127.0.0.1:1");
  // A backlog drop replaces a refusal's reason.
  o.previous = VdifState::kRefusing;
  o.quiet_s = 0.01;
  o.backlog = "VDIF backlog dropped (40 datagrams, 40 in all): 1.2 s old, stale bound 1 s";
  c = classify_vdif(o);
  EXPECT_EQ(c.state, VdifState::kDropping);
  EXPECT_EQ(c.reason.rfind("VDIF backlog dropped (40 datagrams", 0), 0U) << c.reason;
  // Back to ok only on a spectrum accepted.
  o.previous = VdifState::kSilent;
  o.backlog.clear();
  EXPECT_EQ(classify_vdif(o).state, VdifState::kSilent) << "datagrams again, no spectrum accepted yet";
  o.accepted_since = true;
  EXPECT_EQ(classify_vdif(o).state, VdifState::kOk);
  // Nothing usable yet: waiting, then silent saying what arrived.
  VdifObservation fresh;
  fresh.period_s = 0.5;
  fresh.endpoint = "127.0.0.1:1";
  fresh.since_start_s = 1.9;
  EXPECT_EQ(classify_vdif(fresh).state, VdifState::kWaiting);
  fresh.since_start_s = 2.1;
  EXPECT_EQ(classify_vdif(fresh).reason, "no VDIF spectra yet on 127.0.0.1:1: nothing received");
  fresh.unusable = "640000 datagrams received, none usable (in all: 640000 of integration 1 ms (the stream's: 10 ms))";
  EXPECT_EQ(classify_vdif(fresh).reason, "no VDIF spectra yet on 127.0.0.1:1: " + fresh.unusable);
  EXPECT_STREQ(to_string(VdifState::kDropping), "dropping");
}

TEST(CorrelatorSourceOptions, EachBadValueIsRefusedNamingTheOption) {
  struct Case {
    void (*set)(CorrelatorSourceSettings&);
    const char* starts;  // the message begins with the option and value
    const char* says;
  };
  const std::vector<Case> cases{
      {[](auto& s) { s.vdif_listen = "localhost"; }, "--vdif-listen 'localhost'", "not ADDRESS:PORT"},
      {[](auto& s) { s.vdif_listen = "127.0.0.1:99999"; }, "--vdif-listen '127.0.0.1:99999'", "0..65535"},
      {[](auto& s) { s.vdif_listen = "nowhere:11111"; }, "--vdif-listen 'nowhere:11111'", "not an IP address"},
      {[](auto& s) { s.vdif_group = "10.0.0.1"; }, "--vdif-group '10.0.0.1'", "multicast"},
      {[](auto& s) { s.vdif_interface = "eth0"; }, "--vdif-interface 'eth0'", "not an IP address"},
      {[](auto& s) { s.feed_pattern = "c t q b l"; }, "--feed-pattern 'c t q b l'", "radiators: c t r b l"},
      {[](auto& s) { s.feed_pattern = ""; }, "--feed-pattern ''", ""},
      {[](auto& s) { s.feed_origin = "yesterday"; }, "--feed-origin 'yesterday'", "ISO 8601"},
      {[](auto& s) { s.feed_origin = "2026-02-30T00:00:00Z"; }, "--feed-origin", "not a UTC time"},
      {[](auto& s) { s.epl_period_s = -0.1; }, "--epl-period -0.1", "> 0"},
      // T = 0.1 s: the EPL writer offers 1.25 T, so 0.2 s would be late on every sample.
      {[](auto& s) { s.epl_period_s = 0.2; }, "--epl-period 0.2", "longer than 1.25 T = 0.125"},
      // 5 feeds x 5 ms: 0.05 s gives each feed 2 spectra < 3.
      {[](auto& s) { s.epl_period_s = 0.05; }, "--epl-period 0.05", "fewer than the 3 needed"},
      {[](auto& s) { s.epl_period_s = 0.0995; }, "--epl-period 0.0995", "whole number of ms"},
      {[](auto& s) { s.bin_channels = 0; }, "--bin-channels 0", "1..8192"},
      {[](auto& s) { s.freq_min_hz = 1e9; }, "--freq-min 1e+09", "valid band"},
      {[](auto& s) { s.freq_max_hz = 3e10; }, "--freq-max 3e+10", "valid band"},
      {[](auto& s) { s.freq_min_hz = 22e9; s.freq_max_hz = 21e9; }, "--freq-min 2.2e+10", "below --freq-max"},
      {[](auto& s) { s.calibration_interval_s = 0.0; }, "--calibration-interval 0", "> 0"},
      {[](auto& s) { s.calibration_interval_s = 0.1; }, "--calibration-interval 0.1", "two EPL periods"},
      {[](auto& s) { s.max_residual_m = 0.0; }, "--max-residual 0", "> 0"},
      {[](auto& s) { s.thread_id = 1024; }, "--thread-id 1024", "0..1023"},
      {[](auto& s) { s.max_skew_s = -1.0; }, "--vdif-max-skew -1", ">= 0 s"},
      {[](auto& s) { s.max_skew_s = std::nan(""); }, "--vdif-max-skew nan", ">= 0 s"},
      // 10 ms: a spectrum stamped at the start of a 10 ms integration is that far behind on arrival.
      {[](auto& s) { s.max_skew_s = 0.01; }, "--vdif-max-skew 0.01", "0.02..10 s"},
      {[](auto& s) { s.max_skew_s = 60.0; }, "--vdif-max-skew 60", "0.02..10 s"},
      {[](auto& s) { s.min_coverage = 0.0; }, "--min-coverage 0", "(0, 1]"},
      {[](auto& s) { s.min_coverage = 1.5; }, "--min-coverage 1.5", "(0, 1]"},
  };
  for (const auto& c : cases) {
    auto s = loopback_settings();
    c.set(s);
    const std::string message = refusal(s);
    EXPECT_EQ(message.rfind(c.starts, 0), 0U) << "message: '" << message << "', expected to start with " << c.starts;
    EXPECT_NE(message.find(c.says), std::string::npos) << "message: '" << message << "', expected: " << c.says;
  }
  EXPECT_EQ(refusal(loopback_settings()), "");
}

TEST(CorrelatorSourceOptions, DefaultsFollowTheProfileAndOddChoicesAreWarned) {
  auto s = loopback_settings();
  const auto c = make_correlator_config(s, profile_mm());
  EXPECT_DOUBLE_EQ(c.period_s, 0.1);  // the profile's sample interval
  EXPECT_EQ(c.estimator.period_ns, 100'000'000);
  EXPECT_EQ(c.estimator.feed_names, (std::vector<std::string>{"c", "t", "r", "b", "l"}));
  EXPECT_EQ(c.estimator.bin_channels, 8);
  EXPECT_EQ(c.estimator.calibration_interval_ns, 10'000'000'000);
  // 10 ms integrations would give each feed 2 spectra per 0.1 s: warned, not refused.
  ASSERT_EQ(c.warnings.size(), 1U);
  EXPECT_NE(c.warnings[0].find("with 10 ms integrations"), std::string::npos) << c.warnings[0];
  EXPECT_NE(c.warnings[0].find("feeds c,t,r,b,l get as few as 2 spectra"), std::string::npos) << c.warnings[0];
  EXPECT_FALSE(c.receiver.assembler.thread_id.has_value());
  // Time and loss: skew max(2 T, 0.2 s) = 0.2 s, the stream's own bound the
  // same; the stream ends after min(T/2, skew/2) = 50 ms quiet; partial spectra used.
  EXPECT_DOUBLE_EQ(c.max_skew_s, 0.2);
  EXPECT_EQ(c.time_gate.max_ahead_of_clock_ns, 200'000'000);
  EXPECT_EQ(c.time_gate.max_jump_ns, 200'000'000);
  EXPECT_DOUBLE_EQ(c.end_of_stream_quiet_s, 0.05);
  EXPECT_TRUE(c.receiver.assembler.deliver_partial);
  EXPECT_DOUBLE_EQ(c.estimator.min_coverage, 0.5);

  s.feed_pattern = "c t r b";  // l never visited
  s.epl_period_s = 0.12;       // <= 1.25 T but not T; 3 spectra per feed at 10 ms
  s.feed_origin = "2026-12-13T08:00:00.25Z";
  s.thread_id = 3;
  const auto w = make_correlator_config(s, profile_mm());
  ASSERT_EQ(w.warnings.size(), 2U);
  EXPECT_NE(w.warnings[0].find("never visits radiator 'l'"), std::string::npos) << w.warnings[0];
  EXPECT_NE(w.warnings[1].find("differs from the profile's sample interval"), std::string::npos) << w.warnings[1];
  // 2026-12-13 is day 20800 since 1970 (Python: date(2026,12,13) - date(1970,1,1)).
  EXPECT_EQ(w.estimator.feed_origin_ns, 20800LL * 86400 * 1'000'000'000 + 8LL * 3600 * 1'000'000'000 + 250'000'000);
  EXPECT_EQ(w.receiver.assembler.thread_id, 3U);
}

TEST(CorrelatorSourceOptions, UtcTextIsIso8601OrNanoseconds) {
  EXPECT_EQ(corr::parse_utc_ns("0"), 0);
  EXPECT_EQ(corr::parse_utc_ns("1765612800000000000"), 1765612800000000000LL);
  EXPECT_EQ(corr::parse_utc_ns("1970-01-02T00:00:01Z"), 86401LL * 1'000'000'000);
  EXPECT_EQ(corr::parse_utc_ns("2000-01-01 00:00:00.000000001"), 946684800LL * 1'000'000'000 + 1);  // date -d @946684800
  EXPECT_EQ(corr::parse_utc_ns("2024-02-29T12:00:00"), 1709208000LL * 1'000'000'000);              // a leap day
  for (const char* bad : {"", "2023-02-29T00:00:00", "2024-13-01T00:00:00", "2024-01-01T24:00:00", "2024-01-01",
                          "2024-01-01T00:00:00+09:00", "2024-01-01T00:00:00.", "12abc"}) {
    EXPECT_FALSE(corr::parse_utc_ns(bad).has_value()) << bad;
  }
}

// Sends synthesized spectra to a source in-process and collects its readings.
// The source's UTC clock is the harness's: `utc_ns` (0: the system clock);
// follow(t) sets it to just after the integration at t ends, as for a
// correlator sending in real time. The end-of-stream quiet is 30 s unless
// given, so that a test that is itself slow never ends its stream early.
class SourceHarness {
 public:
  explicit SourceHarness(CorrelatorSourceSettings settings, const control::TelescopeProfile& profile,
                         double end_of_stream_quiet_s = 30.0)
      : profile_(profile),
        config_(config_for(settings, profile, end_of_stream_quiet_s)),
        sut(
            io_, config_, profile_,
            [this](const EplReading& r, std::int64_t start, std::int64_t end) {
              readings.push_back(r);
              periods.emplace_back(start, end);
            },
            nullptr, [this] { return utc_ns != 0 ? utc_ns : system_utc_ns(); }),
        sender_(io_, "127.0.0.1", sut.local_endpoint().port()) {
    sut.start();
  }

  static std::int64_t system_utc_ns() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
        .count();
  }
  void follow(std::int64_t t_ns, std::int64_t integration_ns) { utc_ns = t_ns + integration_ns + 1'000'000; }

  // Sends one datagram and lets the source take it.
  void send(const std::uint8_t* data, std::size_t size) {
    ASSERT_TRUE(sender_.send(data, size)) << sender_.error();
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (datagrams() < received_ + 1 && std::chrono::steady_clock::now() < end) io_.run_one_for(std::chrono::milliseconds(1));
    ++received_;
  }
  void send_frames(const std::vector<std::uint8_t>& frames, const std::vector<int>& blocks) {
    for (int b : blocks) send(frames.data() + static_cast<std::size_t>(b) * corr::kFrameBytes, corr::kFrameBytes);
  }
  std::uint64_t datagrams() {
    sut.poll();
    return sut.counters().datagrams;
  }
  // Runs the source's io_context (its timers) for `d`, or until `done`.
  void run_for(std::chrono::milliseconds d, const std::function<bool()>& done = {}) {
    const auto end = std::chrono::steady_clock::now() + d;
    while (std::chrono::steady_clock::now() < end && !(done && done())) io_.run_one_for(std::chrono::milliseconds(2));
    sut.poll();
  }

  std::vector<EplReading> readings;
  std::vector<std::pair<std::int64_t, std::int64_t>> periods;
  std::int64_t utc_ns = 0;

 private:
  static CorrelatorSourceConfig config_for(const CorrelatorSourceSettings& settings,
                                           const control::TelescopeProfile& profile, double quiet_s) {
    CorrelatorSourceConfig c = make_correlator_config(settings, profile);
    c.end_of_stream_quiet_s = quiet_s;
    return c;
  }
  boost::asio::io_context io_;
  control::TelescopeProfile profile_;
  CorrelatorSourceConfig config_;

 public:
  CorrelatorEplSource sut;

 private:
  correlator_net::DatagramSender sender_;
  std::uint64_t received_ = 0;
};

std::vector<int> all_blocks() {
  std::vector<int> b(corr::kBlocksPerSpectrum);
  for (int i = 0; i < corr::kBlocksPerSpectrum; ++i) b[static_cast<std::size_t>(i)] = i;
  return b;
}

std::int64_t now_period_start(std::int64_t period_ns) {
  const std::int64_t now =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  return corr::floor_div(now, period_ns) * period_ns;
}

TEST(CorrelatorSource, FeedsAreMappedToRadiatorsByNameInTheProfilesUnit) {
  // The switch visits the feeds in the reverse of the profile's order.
  auto settings = loopback_settings();
  settings.feed_pattern = "l b r t c";
  const auto profile = profile_mm();
  SourceHarness h(settings, profile);
  corr::SynthesizerConfig sc;
  sc.feed_names = profile.radiator_names;  // c t r b l: epl_m[i] is radiator i
  sc.pattern = settings.feed_pattern;
  sc.integration_ms = 5;
  sc.snr = 100.0;
  corr::Synthesizer synth(sc);
  // Two periods at EPL 0 (the first becomes the bandpass calibration), then
  // radiator i at (i + 1) mm: c 1, t 2, r 3, b 4, l 5 mm; one spectrum of a
  // sixth period closes the fifth.
  const std::int64_t T = 100'000'000, dt = 5'000'000;
  const std::int64_t t0 = now_period_start(T);
  std::vector<std::uint8_t> frames(corr::kSpectrumFrameBytes);
  for (std::int64_t t = t0; t <= t0 + 5 * T; t += dt) {
    std::vector<double> epl(5, 0.0);
    if (t >= t0 + 2 * T) epl = {1e-3, 2e-3, 3e-3, 4e-3, 5e-3};
    h.follow(t, dt);  // the receiver's clock follows the stream: never stale, never ahead
    ASSERT_TRUE(synth.spectrum_frames(t, epl, frames.data()));
    h.send_frames(frames, all_blocks());
  }
  ASSERT_EQ(h.readings.size(), 5U) << h.sut.counters_text() << " periods " << h.sut.counters().periods << " published "
                                   << h.sut.counters().published << " spectra " << h.sut.counters().spectra;
  // Period 0: no calibration yet, every feed invalid.
  EXPECT_FALSE(h.readings[0].valid.any());
  EXPECT_EQ(h.periods[0].first, t0);
  EXPECT_EQ(h.periods[0].second, t0 + T);
  // Period 1: calibrated, EPL 0.
  EXPECT_TRUE(h.readings[1].valid.all());
  EXPECT_LT(h.readings[1].epl.cwiseAbs().maxCoeff(), 0.005);  // mm
  // Periods 2..4: each radiator's own EPL, in mm (the profile's unit).
  // Tolerance 5 um: at snr 100 the fit's standard error is < 1 um
  // (per-bin phase noise ~ 1 / (100 sqrt(2 x 8 x 4)) rad over 375 bins).
  for (std::size_t k = 2; k < 5; ++k) {
    ASSERT_TRUE(h.readings[k].valid.all()) << "period " << k;
    for (Eigen::Index i = 0; i < 5; ++i) {
      EXPECT_NEAR(h.readings[k].epl(i), static_cast<double>(i + 1), 0.005) << "radiator " << profile.radiator_names[static_cast<std::size_t>(i)];
      EXPECT_GT(h.readings[k].quality(i), 0.0);
      EXPECT_LT(h.readings[k].quality(i), 0.05);  // the residual, mm
    }
  }
  const auto& c = h.sut.counters();
  EXPECT_EQ(c.spectra, 101U);
  EXPECT_EQ(c.frames, 101U * 64);
  EXPECT_EQ(c.periods, 5U);
  EXPECT_EQ(c.published, 5U);
  EXPECT_EQ(c.invalid_feeds, 5U);  // the calibration period's five
  EXPECT_EQ(c.lost + c.duplicated + c.reordered + c.truncated + c.foreign + c.incomplete_spectra + c.stale_periods +
                c.partial_spectra + c.late_spectra + c.future + c.off_stream + c.cut_periods,
            0U);
}

TEST(CorrelatorSource, CountsEveryKindOfBadDatagram) {
  auto settings = loopback_settings();
  settings.thread_id = 0;
  const auto profile = profile_mm();
  SourceHarness h(settings, profile);
  corr::SynthesizerConfig sc;
  sc.feed_names = profile.radiator_names;
  sc.integration_ms = 5;
  corr::Synthesizer synth(sc);
  const std::int64_t T = 100'000'000, dt = 5'000'000;
  const std::int64_t t0 = now_period_start(T);
  h.follow(t0 + 10 * dt, dt);  // the receiver's clock: after the last spectrum sent
  std::vector<std::uint8_t> frames(corr::kSpectrumFrameBytes);
  const std::vector<double> epl(5, 0.0);

  // Spectrum 0: blocks in reverse order (63 reordered frames), block 7 twice (1 duplicate).
  ASSERT_TRUE(synth.spectrum_frames(t0, epl, frames.data()));
  std::vector<int> reverse = all_blocks();
  std::reverse(reverse.begin(), reverse.end());
  h.send_frames(frames, {7});
  h.send_frames(frames, reverse);
  // Spectrum 1: block 10 missing; it never completes, and is used partially
  // once it falls out of the window (block 10 holds channels 2304..2559,
  // outside the band used, so every bin of it is still there).
  ASSERT_TRUE(synth.spectrum_frames(t0 + dt, epl, frames.data()));
  std::vector<int> without_10;
  for (int b : all_blocks()) if (b != 9) without_10.push_back(b);
  h.send_frames(frames, without_10);
  // A truncated datagram and a frame of another thread id.
  h.send(frames.data(), 100);
  corr::SynthesizerConfig other = sc;
  other.thread_id = 5;
  corr::Synthesizer foreign(other);
  std::vector<std::uint8_t> foreign_frames(corr::kSpectrumFrameBytes);
  ASSERT_TRUE(foreign.spectrum_frames(t0 + 2 * dt, epl, foreign_frames.data()));
  h.send_frames(foreign_frames, {0, 1});
  // Eight more complete spectra push spectrum 1 out of the assembler's window (8 slots).
  for (int k = 2; k < 10; ++k) {
    ASSERT_TRUE(synth.spectrum_frames(t0 + k * dt, epl, frames.data()));
    h.send_frames(frames, all_blocks());
  }
  h.sut.poll();
  const auto& c = h.sut.counters();
  EXPECT_EQ(c.datagrams, 1U + 64 + 63 + 1 + 2 + 8 * 64);
  EXPECT_EQ(c.spectra, 9U);
  EXPECT_EQ(c.duplicated, 1U);
  // Reordered = frames stored with a (time, block) older than the newest
  // stored before them. Stored order: 8, 64, 63, ..., 9, (8 again: the
  // duplicate, not stored), 7, ..., 1 -> 63..9 (55) and 7..1 (7) are older: 62.
  EXPECT_EQ(c.reordered, 62U);
  EXPECT_EQ(c.incomplete_spectra, 0U);
  EXPECT_EQ(c.partial_spectra, 1U);
  EXPECT_EQ(c.lost, 1U);  // block 10 of spectrum 1
  EXPECT_EQ(c.truncated, 1U);
  EXPECT_EQ(c.foreign, 2U);
  const std::string text = h.sut.counters_text();
  EXPECT_NE(text.find("dup=1 reord=62 trunc=1 foreign=2 incomplete=0 partial=1"), std::string::npos) << text;
  EXPECT_NE(text.find("lost=1"), std::string::npos) << text;
}

// Spectra at EPL 0 from the profile's five feeds (5 ms integrations, default
// pattern), every spectrum in [from, to) sent to the harness whole.
struct ZeroEplStream {
  static constexpr std::int64_t kT = 100'000'000, kDt = 5'000'000;  // period, spectrum
  explicit ZeroEplStream(const control::TelescopeProfile& profile) : synth(config(profile)) {}
  static corr::SynthesizerConfig config(const control::TelescopeProfile& profile) {
    corr::SynthesizerConfig sc;
    sc.feed_names = profile.radiator_names;
    sc.integration_ms = 5;
    sc.snr = 100.0;
    return sc;
  }
  void send(SourceHarness& h, std::int64_t from, std::int64_t to) {
    for (std::int64_t t = from; t < to; t += kDt) {
      if (follow) h.follow(t, kDt);
      ASSERT_TRUE(synth.spectrum_frames(t, std::vector<double>(5, 0.0), frames.data()));
      h.send_frames(frames, all_blocks());
    }
  }
  corr::Synthesizer synth;
  std::vector<std::uint8_t> frames = std::vector<std::uint8_t>(corr::kSpectrumFrameBytes);
  bool follow = true;  // the harness's clock follows the stream
};

TEST(CorrelatorSource, DataWhosePeriodsAreAlreadyStaleAreDroppedAsBacklog) {
  const auto profile = profile_mm();
  SourceHarness h(loopback_settings(), profile);
  ZeroEplStream stream(profile);
  const std::int64_t T = ZeroEplStream::kT;
  // A stream 10 s in the past: every period ended more than max(2 T, 0.2 s)
  // before it arrives, so none can be published: each datagram is dropped
  // after its header (backlog), none is estimated. 2 T + one spectrum of 5 ms
  // = 41 spectra x 64 datagrams = 2624, all received, all dropped.
  const std::int64_t t0 = now_period_start(T) - 100 * T;
  stream.follow = false;  // the system clock
  stream.send(h, t0, t0 + 2 * T + ZeroEplStream::kDt);
  EXPECT_TRUE(h.readings.empty());
  EXPECT_EQ(h.sut.counters().periods, 0U);
  EXPECT_EQ(h.sut.counters().backlog_dropped, 41U * 64U);
  EXPECT_EQ(h.sut.counters().datagrams, 41U * 64U);
  EXPECT_EQ(h.sut.counters().backlogs, 1U);
  EXPECT_NE(h.sut.counters_text().find("backlog=2624"), std::string::npos) << h.sut.counters_text();
  // The harness polls after each datagram: the last poll saw the last one.
  EXPECT_EQ(h.sut.backlog_text().rfind("VDIF backlog dropped (1 datagrams, 2624 in all): ", 0), 0U)
      << h.sut.backlog_text();
  EXPECT_NE(h.sut.backlog_text().find(" s old, stale bound 0.200 s"), std::string::npos)
      << h.sut.backlog_text();
  h.sut.poll();  // nothing dropped since: no longer shown
  EXPECT_EQ(h.sut.backlog_text(), "");
}

TEST(CorrelatorSource, TheFirstPeriodAfterAGapIsNotPublished) {
  // Periods 0, 1, 2 whole; the stream stops; it resumes 3.5 periods later, in
  // the middle of period 5 (the switch's last feeds, b and l, only); periods 6
  // and 7 whole, one spectrum of 8 closes 7. Period 2 is published when the
  // stream falls quiet (the end of a stream: its spectra are all in). Period 5
  // follows no period: not published, counted after_gap. Published: 0 (the
  // calibration, invalid), 1, 2, 6, 7 - and 6 with every feed valid.
  const auto profile = profile_mm();
  SourceHarness h(loopback_settings(), profile, 0.05);  // the stream ends after 50 ms quiet
  ZeroEplStream stream(profile);
  const std::int64_t T = ZeroEplStream::kT, dt = ZeroEplStream::kDt;
  const std::int64_t t0 = now_period_start(T);
  stream.send(h, t0, t0 + 3 * T);
  h.run_for(std::chrono::milliseconds(2000), [&] { return h.readings.size() == 3; });
  ASSERT_EQ(h.readings.size(), 3U) << "period 2, the last before the gap, is published at the end of the stream; "
                                   << h.sut.counters_text();
  EXPECT_GE(h.sut.counters().ends_of_stream, 1U);
  stream.send(h, t0 + 5 * T + T / 2 + dt, t0 + 8 * T + dt);  // 0.55 T into period 5: feed pattern c t r b l, 20 ms each
  const auto& c = h.sut.counters();
  EXPECT_EQ(c.periods, 6U) << h.sut.counters_text();  // 0, 1, 2, 5, 6, 7
  EXPECT_EQ(c.after_gap, 1U) << h.sut.counters_text();
  EXPECT_EQ(c.stale_periods, 0U) << h.sut.counters_text();
  ASSERT_EQ(h.readings.size(), 5U) << h.sut.counters_text();
  const std::int64_t starts[] = {t0, t0 + T, t0 + 2 * T, t0 + 6 * T, t0 + 7 * T};
  for (std::size_t k = 0; k < 5; ++k) EXPECT_EQ(h.periods[k].first, starts[k]) << "reading " << k;
  EXPECT_TRUE(h.readings[3].valid.all()) << "the first period published after the gap is whole";
  EXPECT_NE(h.sut.counters_text().find("after_gap=1"), std::string::npos) << h.sut.counters_text();
}

}  // namespace
}  // namespace mao::services

namespace mao::services {
namespace {

// Sends `periods` periods of the 2024 profile's feeds at EPL 0 (10 ms
// integrations, 0.5 s periods, pattern c t r b l) plus one spectrum to close
// the last; `before_each_period(k)` runs before period k's first spectrum.
void send_zero_epl_periods(SourceHarness& h, const control::TelescopeProfile& profile, int periods,
                           const std::function<void(int)>& before_each_period) {
  corr::SynthesizerConfig sc;
  sc.feed_names = profile.radiator_names;
  sc.pattern = "c t r b l";
  sc.integration_ms = 10;
  sc.snr = 100.0;
  corr::Synthesizer synth(sc);
  const std::int64_t T = 500'000'000, dt = 10'000'000;
  const std::int64_t t0 = now_period_start(T);
  std::vector<std::uint8_t> frames(corr::kSpectrumFrameBytes);
  const std::vector<double> epl(5, 0.0);
  for (std::int64_t t = t0; t <= t0 + periods * T; t += dt) {
    if ((t - t0) % T == 0) before_each_period(static_cast<int>((t - t0) / T));
    h.follow(t, dt);
    ASSERT_TRUE(synth.spectrum_frames(t, epl, frames.data()));
    h.send_frames(frames, all_blocks());
  }
}

TEST(CorrelatorSource, ReadingsAddTheHomologyAtTheCalibrationElevation) {
  // The correlator measures EPL relative to its calibration; the bridge adds
  // G(el_cal) so the controller's q = y - G(el) is EPL - EPL_cal - G(el) +
  // G(el_cal) (FACTS). EPL 0 throughout, calibration at 30 deg, later the
  // telescope at 50 deg: every reading is G(30 deg) of the 2024 feed model,
  // G_i = A_i sin(30 - B_i) + C_i from the FACTS table (Python):
  // c -18.874606, t -29.492356, r -11.188073, b 8.218299, l -10.820782 mm.
  const auto profile = config::load_profile("nobeyama45m-2024");
  auto settings = loopback_settings();
  SourceHarness h(settings, profile);
  double elevation_deg = 30.0;
  h.sut.set_elevation_source([&]() -> std::optional<double> { return elevation_deg * M_PI / 180.0; });
  // A period's reading comes out with the next period's first spectrum, so
  // the elevation turns to 50 deg as period 2's reading is made.
  send_zero_epl_periods(h, profile, 3, [&](int k) { elevation_deg = k >= 3 ? 50.0 : 30.0; });
  ASSERT_EQ(h.readings.size(), 3U) << h.sut.counters_text();
  const double expected[5] = {-18.874606, -29.492356, -11.188073, 8.218299, -10.820782};
  for (std::size_t k = 1; k < 3; ++k) {  // period 0 is the calibration
    ASSERT_TRUE(h.readings[k].valid.all()) << "period " << k;
    for (Eigen::Index i = 0; i < 5; ++i) {
      // 5 um: the EPL fit's noise at snr 100 (< 1 um) and the 1e-6 mm rounding of the hand values.
      EXPECT_NEAR(h.readings[k].epl(i), expected[i], 0.005) << "radiator " << profile.radiator_names[static_cast<std::size_t>(i)];
    }
  }
  EXPECT_NEAR(h.sut.calibration_elevation_rad()(0), 30.0 * M_PI / 180.0, 1e-12);
}

TEST(CorrelatorSource, AFeedIsInvalidUntilItsCalibrationElevationIsKnown) {
  // No elevation heard while period 1's reading is made: invalid; then
  // 50 deg arrives and is taken as the calibration elevation:
  // G(50 deg) = c -0.500226, t -0.196565, r -0.044625, b 0.010599, l -0.057338 mm.
  const auto profile = config::load_profile("nobeyama45m-2024");
  SourceHarness h(loopback_settings(), profile);
  std::optional<double> elevation;
  h.sut.set_elevation_source([&] { return elevation; });
  send_zero_epl_periods(h, profile, 3, [&](int k) {  // readings come out with the next period's first spectrum
    if (k == 3) elevation = 50.0 * M_PI / 180.0;
  });
  ASSERT_EQ(h.readings.size(), 3U) << h.sut.counters_text();
  EXPECT_FALSE(h.readings[1].valid.any()) << "calibrated, but at an unknown elevation";
  ASSERT_TRUE(h.readings[2].valid.all());
  const double expected[5] = {-0.500226, -0.196565, -0.044625, 0.010599, -0.057338};
  for (Eigen::Index i = 0; i < 5; ++i) EXPECT_NEAR(h.readings[2].epl(i), expected[i], 0.005);
}

}  // namespace
}  // namespace mao::services

// Safety of the correlator path (issue 9): time by principle, loss, late
// spectra and the end of a stream. The paper-mm profile (T = 0.1 s, feeds
// c t r b l, 5 ms integrations: 4 spectra per feed per period).
namespace mao::services {
namespace {

// Spectra through a harness one at a time. `timeline` is when the spectrum
// was integrated (the receiver's clock follows it); `stamp` is the time the
// correlator put on it (normally the same).
struct PaperStream {
  static constexpr std::int64_t kT = 100'000'000, kDt = 5'000'000;
  explicit PaperStream(const control::TelescopeProfile& profile, double snr = 100.0) : synth(config(profile, snr)) {}
  static corr::SynthesizerConfig config(const control::TelescopeProfile& profile, double snr) {
    corr::SynthesizerConfig sc;
    sc.feed_names = profile.radiator_names;
    sc.integration_ms = 5;
    sc.snr = snr;
    return sc;
  }
  // Sends the spectrum stamped `stamp`, the clock at `timeline`; `keep(block)` false: that datagram is lost.
  void send(SourceHarness& h, std::int64_t timeline, std::int64_t stamp, const std::vector<double>& epl_m,
            const std::function<bool()>& keep = {}) {
    h.follow(timeline, kDt);
    ASSERT_TRUE(synth.spectrum_frames(stamp, epl_m, frames.data()));
    for (int b = 0; b < corr::kBlocksPerSpectrum; ++b) {
      if (keep && !keep()) continue;
      h.send(frames.data() + static_cast<std::size_t>(b) * corr::kFrameBytes, corr::kFrameBytes);
    }
  }
  corr::Synthesizer synth;
  std::vector<std::uint8_t> frames = std::vector<std::uint8_t>(corr::kSpectrumFrameBytes);
};

const std::vector<double> kZeroEpl(5, 0.0);

// (a), (b): one spectrum with a wrong time in the middle of a good stream.
// On main, +1000 s stopped all publishing for the rest of the stream (every
// later spectrum was "late" against the glitch) while the status said
// vdif=ok; +2 s blinded it for 2 s. Periods 0..5 whole, the glitch after the
// middle of period 3, one spectrum of period 6 closes 5: all six periods must
// be published, the glitch refused and counted, never the reference.
struct GlitchCase {
  double skew_s;         // --vdif-max-skew (0: default 0.2 s)
  std::int64_t ahead_ns; // the glitch's stamp minus its timeline
  bool by_clock;         // refused as ahead of the receiver's clock (else: of the stream's time)
  const char* says;
};

void run_glitch(const GlitchCase& g) {
  SCOPED_TRACE(g.says);
  const auto profile = profile_mm();
  auto settings = loopback_settings();
  settings.max_skew_s = g.skew_s;
  SourceHarness h(settings, profile);
  PaperStream stream(profile);
  const std::int64_t T = PaperStream::kT, dt = PaperStream::kDt;
  const std::int64_t t0 = now_period_start(T);
  const std::int64_t glitch_after = t0 + 3 * T + T / 2;
  for (std::int64_t t = t0; t <= t0 + 6 * T; t += dt) {
    stream.send(h, t, t, kZeroEpl);
    if (t == glitch_after) {
      // A copy of the integration 4 spectra back, stamped ahead: 1000 s and 2 s
      // are whole pattern cycles (20 integrations), so it is the same feed's.
      const std::int64_t earlier = t - 4 * dt;
      stream.send(h, t, earlier + g.ahead_ns, kZeroEpl);
      EXPECT_EQ(h.sut.counters().future + h.sut.counters().off_stream, 1U) << h.sut.counters_text();
      EXPECT_NE(h.sut.refusal_text().find(g.says), std::string::npos) << "[" << h.sut.refusal_text() << "]";
    }
  }
  const auto& c = h.sut.counters();
  EXPECT_EQ(c.future, g.by_clock ? 1U : 0U) << h.sut.counters_text();
  EXPECT_EQ(c.off_stream, g.by_clock ? 0U : 1U) << h.sut.counters_text();
  EXPECT_EQ(c.late_spectra + c.stale_periods + c.after_gap + c.cut_periods + c.resyncs, 0U) << h.sut.counters_text();
  ASSERT_EQ(h.readings.size(), 6U) << h.sut.counters_text();
  for (std::size_t k = 0; k < 6; ++k) {
    EXPECT_EQ(h.periods[k].first, t0 + static_cast<std::int64_t>(k) * T) << "period " << k;
    if (k == 0) continue;  // the calibration
    EXPECT_TRUE(h.readings[k].valid.all()) << "period " << k;
    EXPECT_LT(h.readings[k].epl.cwiseAbs().maxCoeff(), 0.005) << "period " << k;  // mm: EPL 0, fit noise < 1 um
  }
  EXPECT_TRUE(h.sut.refusal_text().empty()) << "the refusal is shown while it lasts: " << h.sut.refusal_text();
  EXPECT_NE(h.sut.counters_text().find(g.by_clock ? "future=1" : "off_stream=1"), std::string::npos)
      << h.sut.counters_text();
}

TEST(CorrelatorSourceTime, ASpectrumStamped1000SecondsAheadIsRefusedAndPublishingContinues) {
  // The copy is of the integration 4 back (20 ms), the clock 6 ms past the
  // spectrum just sent (its end + 1 ms): 1000 s - 26 ms ahead of it.
  run_glitch({0.0, 1000'000'000'000, true, "VDIF time refused (1): 999.974 s ahead of the receiver's clock, bound --vdif-max-skew 0.200 s"});
}

TEST(CorrelatorSourceTime, ATwoSecondGlitchIsRefusedWithoutBlindingTheStream) {
  // By the receiver's clock (default skew 0.2 s), and, with the skew allowed
  // 5 s (a correlator clock known to be off), by the stream's own time
  // (bound max(2 T, 0.2 s) = 0.2 s).
  // The clock as above: 2 s - 26 ms ahead of it.
  run_glitch({0.0, 2'000'000'000, true, "VDIF time refused (1): 1.974 s ahead of the receiver's clock, bound --vdif-max-skew 0.200 s"});
  // Against the stream: the copy of the integration 4 back is 2 s - 4 x 5 ms
  // ahead of the newest spectrum, and the clock has not moved since it came.
  run_glitch({5.0, 2'000'000'000, false,
              "VDIF time refused (1): 1.980 s ahead of the stream's time, bound 0.200 s (4 in a row resync)"});
}

TEST(CorrelatorSourceTime, AGenuineJumpOfTheStreamsTimeResynchronisesAfterFourSpectra) {
  // The correlator's time jumps by J (forward and backward, within the skew
  // allowed, 10 s) in the middle of period 3 and every later spectrum is at
  // the new time. Expected: the first 3 spectra at the new time refused
  // (off_stream = 3), the 4th resynchronises (resync = 1). Period 3, which
  // the stream left part way, is not published (cut = 1); the first period
  // at the new time began before the resynchronisation (after_gap = 1); the
  // next two, timeline periods 4 and 5 = stamps t0 + 4T + J and t0 + 5T + J,
  // are published whole and valid. Published: 0, 1, 2, and those two.
  for (const std::int64_t jump : {5'000'000'000LL, -5'000'000'000LL}) {
    SCOPED_TRACE(jump);
    const auto profile = profile_mm();
    auto settings = loopback_settings();
    settings.max_skew_s = 10.0;
    SourceHarness h(settings, profile);
    PaperStream stream(profile);
    const std::int64_t T = PaperStream::kT, dt = PaperStream::kDt;
    const std::int64_t t0 = now_period_start(T);
    const std::int64_t jump_at = t0 + 3 * T + T / 2;
    for (std::int64_t t = t0; t <= t0 + 6 * T; t += dt) {
      stream.send(h, t, t < jump_at ? t : t + jump, kZeroEpl);
      const auto& c = h.sut.counters();
      if (t == jump_at + 2 * dt) {
        EXPECT_EQ(c.off_stream, 3U) << h.sut.counters_text();
        EXPECT_EQ(c.resyncs, 0U) << h.sut.counters_text();
        EXPECT_NE(h.sut.refusal_text().find(jump > 0 ? "ahead of the stream's time" : "behind the stream's time"),
                  std::string::npos)
            << h.sut.refusal_text();
      }
      if (t == jump_at + 3 * dt) {
        EXPECT_EQ(c.resyncs, 1U) << h.sut.counters_text();
      }
    }
    const auto& c = h.sut.counters();
    EXPECT_EQ(c.off_stream, 3U) << h.sut.counters_text();
    EXPECT_EQ(c.resyncs, 1U) << h.sut.counters_text();
    EXPECT_EQ(c.cut_periods, 1U) << h.sut.counters_text();
    EXPECT_EQ(c.after_gap, 1U) << h.sut.counters_text();
    EXPECT_EQ(c.future + c.stale_periods, 0U) << h.sut.counters_text();
    ASSERT_EQ(h.readings.size(), 5U) << h.sut.counters_text();
    const std::int64_t starts[] = {t0, t0 + T, t0 + 2 * T, t0 + 4 * T + jump, t0 + 5 * T + jump};
    for (std::size_t k = 0; k < 5; ++k) {
      EXPECT_EQ(h.periods[k].first, starts[k]) << "reading " << k;
      if (k == 0) continue;
      EXPECT_TRUE(h.readings[k].valid.all()) << "reading " << k;
      EXPECT_LT(h.readings[k].epl.cwiseAbs().maxCoeff(), 0.005) << "reading " << k;
    }
  }
}

// (d) 20 % of datagrams lost at random (seeded). On main no spectrum
// completed (0.8^64 = 6e-7 of them do), so nothing was published. The same
// stream (same synthesizer seed, snr 30 as the emulator's default) is sent
// loss-free and lossy; every feed of every period after the calibration
// must be valid in both, and the lossy EPL within 5 um of the loss-free one
// (the fit's standard error at snr 30 is ~0.7 um with every bin, a little
// more with 80 % of the data per bin). EPL: 0 for the calibration period,
// then radiator i at (i + 1) mm plus 0.1 mm per period.
struct LossRun {
  std::vector<EplReading> readings;
  std::vector<std::pair<std::int64_t, std::int64_t>> periods;
  CorrelatorCounters counters;
};

LossRun run_with_loss(double loss, std::int64_t t0, int periods, double quiet_s = 30.0) {
  const auto profile = profile_mm();
  SourceHarness h(loopback_settings(), profile, quiet_s);
  PaperStream stream(profile, 30.0);
  std::mt19937_64 rng(20261215);
  std::bernoulli_distribution lost(loss);
  const auto keep = [&] { return !lost(rng); };
  const std::int64_t T = PaperStream::kT, dt = PaperStream::kDt;
  for (std::int64_t t = t0; t < t0 + periods * T; t += dt) {
    std::vector<double> epl(5, 0.0);
    const auto k = (t - t0) / T;
    if (k >= 1) {
      for (std::size_t i = 0; i < 5; ++i) epl[i] = (static_cast<double>(i + 1) + 0.1 * static_cast<double>(k)) * 1e-3;
    }
    stream.send(h, t, t, epl, keep);
  }
  if (quiet_s >= 30.0) {
    h.sut.end_of_stream();  // as when the stream falls quiet
  } else {
    h.run_for(std::chrono::milliseconds(3000), [&] { return h.readings.size() == static_cast<std::size_t>(periods); });
  }
  h.sut.poll();
  return {h.readings, h.periods, h.sut.counters()};
}

TEST(CorrelatorSourceLoss, TwentyPercentDatagramLossKeepsEveryFeedValidWithinFiveMicrometres) {
  const std::int64_t t0 = now_period_start(PaperStream::kT);
  constexpr int kPeriods = 10;
  const LossRun clean = run_with_loss(0.0, t0, kPeriods);
  const LossRun lossy = run_with_loss(0.2, t0, kPeriods);
  ASSERT_EQ(clean.readings.size(), static_cast<std::size_t>(kPeriods));
  ASSERT_EQ(lossy.readings.size(), static_cast<std::size_t>(kPeriods))
      << "partial spectra: " << lossy.counters.partial_spectra << ", periods " << lossy.counters.periods;
  double max_diff_mm = 0.0;
  for (std::size_t k = 1; k < kPeriods; ++k) {
    max_diff_mm = std::max(max_diff_mm, (lossy.readings[k].epl - clean.readings[k].epl).cwiseAbs().maxCoeff());
    EXPECT_EQ(lossy.periods[k], clean.periods[k]);
    ASSERT_TRUE(clean.readings[k].valid.all()) << "period " << k;
    ASSERT_TRUE(lossy.readings[k].valid.all()) << "period " << k;
    for (Eigen::Index i = 0; i < 5; ++i) {
      const double truth = static_cast<double>(i + 1) + 0.1 * static_cast<double>(k);  // mm
      EXPECT_NEAR(lossy.readings[k].epl(i), clean.readings[k].epl(i), 0.005) << "period " << k << " radiator " << i;
      EXPECT_NEAR(clean.readings[k].epl(i), truth, 0.005) << "period " << k << " radiator " << i;
    }
  }
  std::cout << "max |EPL lossy - loss-free| = " << max_diff_mm * 1e3 << " um\n";
  // 200 spectra; each loses 64 x 0.2 = 12.8 datagrams on average: all are partial.
  EXPECT_EQ(clean.counters.partial_spectra, 0U);
  EXPECT_GE(lossy.counters.partial_spectra, 198U);
  EXPECT_EQ(lossy.counters.late_spectra + lossy.counters.cut_periods + lossy.counters.after_gap, 0U);
  // 20 % of 200 x 64 datagrams: 2560 expected, binomial sigma 45.
  EXPECT_NEAR(static_cast<double>(lossy.counters.lost), 2560.0, 5 * 45.0);
}

// (e) A spectrum that arrives after its period was closed: counted late.
TEST(CorrelatorSourceLoss, ASpectrumArrivingAfterItsPeriodClosedIsCountedLate) {
  // Periods 0..3 and one spectrum of 4; the first spectrum of period 1
  // (feed c) is held back and sent after period 2's third spectrum, when
  // period 1 has been closed. Period 1 still has 3 spectra of c (>= 3): valid.
  const auto profile = profile_mm();
  SourceHarness h(loopback_settings(), profile);
  PaperStream stream(profile);
  const std::int64_t T = PaperStream::kT, dt = PaperStream::kDt;
  const std::int64_t t0 = now_period_start(T);
  for (std::int64_t t = t0; t <= t0 + 4 * T; t += dt) {
    if (t == t0 + T) continue;
    stream.send(h, t, t, kZeroEpl);
    if (t == t0 + 2 * T + 2 * dt) stream.send(h, t, t0 + T, kZeroEpl);  // 0.11 s late: within the stream's bound
  }
  const auto& c = h.sut.counters();
  EXPECT_EQ(c.late_spectra, 1U) << h.sut.counters_text();
  EXPECT_NE(h.sut.counters_text().find(" late=1 "), std::string::npos) << h.sut.counters_text();
  EXPECT_EQ(c.off_stream + c.future, 0U) << h.sut.counters_text();
  ASSERT_EQ(h.readings.size(), 4U) << h.sut.counters_text();
  EXPECT_TRUE(h.readings[1].valid.all());
}

// (f) The last period of a stream is published when the stream falls quiet
// (on main it never was: a period was only closed by the next one's first
// spectrum), loss-free and at 20 % loss; a stream that stops part way
// through a period does not publish that period.
TEST(CorrelatorSourceLoss, TheLastPeriodIsPublishedWhenTheStreamEnds) {
  const std::int64_t T = PaperStream::kT;
  const std::int64_t t0 = now_period_start(T);
  for (const double loss : {0.0, 0.2}) {
    SCOPED_TRACE(loss);
    const LossRun run = run_with_loss(loss, t0, 4, 0.05);  // periods 0..3 exactly, 50 ms quiet ends the stream
    ASSERT_EQ(run.readings.size(), 4U) << "periods " << run.counters.periods;
    EXPECT_EQ(run.periods[3].first, t0 + 3 * T);
    EXPECT_TRUE(run.readings[3].valid.all());
    EXPECT_GE(run.counters.ends_of_stream, 1U);
  }
  const auto profile = profile_mm();
  SourceHarness h(loopback_settings(), profile, 0.05);
  PaperStream stream(profile);
  for (std::int64_t t = t0; t < t0 + 3 * T + T / 2; t += PaperStream::kDt) stream.send(h, t, t, kZeroEpl);
  h.run_for(std::chrono::milliseconds(300));
  EXPECT_GE(h.sut.counters().ends_of_stream, 1U);
  EXPECT_EQ(h.readings.size(), 3U) << "period 3 was left part way: not published; " << h.sut.counters_text();
}

}  // namespace
}  // namespace mao::services
