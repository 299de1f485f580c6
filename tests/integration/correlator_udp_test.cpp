// The correlator path over real UDP on 127.0.0.1 (ephemeral ports only):
//  1. synthesizer -> DatagramSender -> VdifReceiver -> EplEstimator, in
//     process, with a datagram lost on the way;
//  2. `mao-vdif emulate` -> `mao-vdif record` -> file -> `mao-vdif replay` ->
//     CorrelatorEplPipeline: the EPLs the emulator was given come back.
// Every child runs under timeout(1) and is stopped by the test.

#include <gtest/gtest.h>

#include <array>
#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <regex>
#include <sstream>
#include <thread>

#include "correlator/epl_estimator.hpp"
#include "correlator/synthesizer.hpp"
#include "correlator_net/udp.hpp"
#include "../unit/tool_run.hpp"
#include "service_process.hpp"

namespace mao::correlator {
namespace {

namespace fs = std::filesystem;
constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kT0 = 1709251200LL * 1'000'000'000;  // 2024-03-01, a 0.5 s boundary

using testing::slurp;
fs::path fresh_dir(const std::string& name) { return testing::fresh_dir("mao-correlator-udp", name); }

TEST(CorrelatorUdp, SenderToReceiverToEstimatorRecoversEpl) {
  boost::asio::io_context io;
  EplEstimator estimator(EplEstimatorConfig{});
  std::vector<EplPeriod> periods;
  correlator_net::ReceiverConfig rc;  // 127.0.0.1, ephemeral port
  correlator_net::VdifReceiver sut(io, rc, [&](const SpectrumView& s) {
    if (estimator.add(s)) periods.push_back(estimator.result());
  });
  sut.start();
  const auto port = sut.local_endpoint().port();
  ASSERT_NE(port, 0);
  correlator_net::DatagramSender sender(io, "127.0.0.1", port);

  Synthesizer synth(SynthesizerConfig{.snr = 30.0, .seed = 21});
  const std::array<double, 5> step{0.001, -0.004, 0.012, 0.025, 0.0075};
  std::vector<std::uint8_t> frames(kSpectrumFrameBytes);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  for (int j = 0; j < 150; ++j) {  // 1.5 s at 10 ms: calibration period, then two periods of `step`
    const std::int64_t t = kT0 + j * 10 * kMs;
    const std::array<double, 5> e = t >= kT0 + 500 * kMs ? step : std::array<double, 5>{};
    ASSERT_TRUE(synth.spectrum_frames(t, e, frames.data()));
    std::uint64_t expected = sut.counters().datagrams;
    for (int b = 0; b < 64; ++b) {
      if (j == 77 && b == 30) continue;  // lost on the way: spectrum 77 (feed r) never completes
      ASSERT_TRUE(sender.send(frames.data() + b * kFrameBytes, kFrameBytes)) << sender.error();
      ++expected;
    }
    // One spectrum at a time (84 KB) fits the socket buffer: wait until it is in.
    while (sut.counters().datagrams < expected) {
      ASSERT_LT(std::chrono::steady_clock::now(), deadline) << "datagrams did not arrive";
      io.run_for(std::chrono::milliseconds(5));
    }
  }
  ASSERT_TRUE(estimator.flush());
  periods.push_back(estimator.result());
  ASSERT_EQ(periods.size(), 3u);
  const AssemblerCounters& c = sut.counters();
  EXPECT_EQ(c.datagrams, 150u * 64u - 1u);
  EXPECT_EQ(c.spectra_completed, 149u);
  EXPECT_EQ(c.spectra_dropped, 1u);  // left the window (8 slots) when spectrum 85 opened
  EXPECT_EQ(sut.assembler().in_flight(), 0u);
  // Spectrum 77 is in period 1 (0.5..1.0 s), step 77 mod 5 = 2 = feed r: 9 spectra, not 10.
  EXPECT_EQ(periods[1].feeds[2].spectra, 9);
  // Tolerance 2.5 um, as in the unit test: expected standard error ~0.45 um at SNR 30.
  for (std::size_t p = 1; p < 3; ++p)
    for (std::size_t i = 0; i < 5; ++i) {
      EXPECT_TRUE(periods[p].feeds[i].valid) << p << "/" << i;
      EXPECT_NEAR(periods[p].feeds[i].epl_m, step[i], 2.5e-6) << "period " << p << " feed " << i;
    }
}

// Waits up to `seconds` for `pattern` in the file; returns the first group.
std::string wait_for(const fs::path& log, const std::regex& pattern, int seconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  std::smatch m;
  while (std::chrono::steady_clock::now() < deadline) {
    const std::string text = slurp(log);
    if (std::regex_search(text, m, pattern)) return m[1];
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return {};
}

int run_bounded(const std::string& args, const fs::path& log) {
  return testing::run_tool_logged("mao-vdif", args, log, 60).exit_code;
}

TEST(CorrelatorUdp, EmulateRecordReplayRoundTrip) {
  const fs::path dir = fresh_dir("roundtrip");
  const fs::path recording = dir / "stream.vdifrec";
  // EPL step 1 s after the start: before it the calibration, after it the values to recover.
  {
    std::ofstream csv(dir / "epl.csv");
    csv << "time_s,c,t,r,b,l\n0,0,0,0,0,0\n0.999,0,0,0,0,0\n1.0,0.002,-0.003,0.0125,-0.02,0.0\n";
  }
  testing::ServiceProcess recorder(
      "mao-vdif", {"record", "--listen", "127.0.0.1:0", "--out", recording.string(), "--duration", "40"},
      dir / "record.log", 60);
  const std::string port = wait_for(dir / "record.log", std::regex("listening on 127\\.0\\.0\\.1:([0-9]+)"), 20);
  ASSERT_FALSE(port.empty()) << slurp(dir / "record.log");
  ASSERT_EQ(run_bounded("emulate --to 127.0.0.1:" + port + " --epl-csv " + (dir / "epl.csv").string() +
                            " --snr 30 --seed 4 --duration 2.5",
                        dir / "emulate.log"),
            0)
      << slurp(dir / "emulate.log");
  const std::string t0_text = wait_for(dir / "emulate.log", std::regex("from ([0-9]+) ns UTC"), 1);
  ASSERT_FALSE(t0_text.empty()) << slurp(dir / "emulate.log");
  const std::int64_t t0 = std::stoll(t0_text);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the last datagrams into the file
  // SIGTERM long before --duration 40: the recorder must still close the file and report
  // (timeout(1) re-raises the signal, so its exit status says nothing).
  recorder.stop();
  const std::string recorded_text = wait_for(dir / "record.log", std::regex("recorded ([0-9]+) datagrams"), 1);
  ASSERT_FALSE(recorded_text.empty()) << slurp(dir / "record.log");
  const std::uint64_t recorded = std::stoull(recorded_text);
  // 2.5 s x 100 spectra/s x 64 frames; the loopback may drop a little on a loaded machine.
  EXPECT_GE(recorded, 16000u * 9 / 10);
  EXPECT_LE(recorded, 16000u);

  // Replay at twice the pace into a receiver in this process.
  boost::asio::io_context io;
  std::vector<EplPeriod> periods;
  correlator_net::CorrelatorEplPipeline sut(io, correlator_net::ReceiverConfig{}, EplEstimatorConfig{},
                                            [&](const EplPeriod& p) { periods.push_back(p); });
  sut.start();
  const auto replay_port = std::to_string(sut.local_endpoint().port());
  auto guard = boost::asio::make_work_guard(io);
  std::thread io_thread([&io] { io.run(); });
  const auto start = std::chrono::steady_clock::now();
  const int replay_rc = run_bounded("replay " + recording.string() + " --to 127.0.0.1:" + replay_port + " --speed 2",
                                    dir / "replay.log");
  const double replay_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  boost::asio::post(io, [&] {
    sut.flush();
    sut.stop();
    guard.reset();
    io.stop();
  });
  io_thread.join();
  ASSERT_EQ(replay_rc, 0) << slurp(dir / "replay.log");
  EXPECT_NE(slurp(dir / "replay.log").find("replayed " + std::to_string(recorded) + " datagrams"), std::string::npos);
  // The recording spans ~2.5 s; at speed 2 the replay takes ~1.25 s (not instant, not 2.5 s).
  EXPECT_GT(replay_s, 1.0);
  EXPECT_LT(replay_s, 2.4);
  EXPECT_GE(sut.counters().datagrams, recorded * 99 / 100);
  EXPECT_EQ(sut.counters().undecodable, 0u);

  // Periods wholly after the step (t0 + 1 s) and before the end (t0 + 2.5 s).
  const std::array<double, 5> expected{0.002, -0.003, 0.0125, -0.02, 0.0};
  int checked = 0;
  for (const EplPeriod& p : periods) {
    if (p.start_ns < t0 + 1000 * kMs || p.end_ns > t0 + 2500 * kMs) continue;
    ++checked;
    for (std::size_t i = 0; i < 5; ++i) {
      EXPECT_TRUE(p.feeds[i].valid) << "feed " << i << ": " << to_string(p.feeds[i].status);
      // 5 um: SNR 30, 10 spectra per feed gives ~0.45 um; slack for spectra lost on a loaded loopback.
      EXPECT_NEAR(p.feeds[i].epl_m, expected[i], 5e-6) << "feed " << i;
    }
  }
  EXPECT_GE(checked, 2);
}

TEST(MaoVdif, BadInputExitsTwoNamingTheProblem) {
  const fs::path dir = fresh_dir("bad-input");
  {
    std::ofstream csv(dir / "bad.csv");
    csv << "time_s,c,t\n0,0.001,0\n0,0.002,0\n";
  }
  {
    std::ofstream junk(dir / "junk.rec");
    junk << "not a recording";
  }
  struct Case {
    std::string args;
    std::string message;
  };
  const std::vector<Case> cases{
      {"emulate --to 10.1.2.3:5000", "not a loopback address"},
      {"emulate --to 239.0.0.1:11111", "not a loopback address"},
      {"emulate --to 127.0.0.1:5000 --epl q=0.001", "unknown feed 'q'"},
      {"emulate --to 127.0.0.1:5000 --epl c=abc", "'abc' is not a finite number"},
      {"emulate --to 127.0.0.1:5000 --pattern 'c t z'", "unknown feed 'z' at position 3"},
      {"emulate --to 127.0.0.1:5000 --integration-ms 7", "7 not in {5,10}"},
      {"emulate --to 127.0.0.1:5000 --snr -1", "--snr: -1 is out of range"},
      {"emulate --to 127.0.0.1:5000 --epl-csv " + (dir / "bad.csv").string(), "bad.csv:3: time_s 0 does not increase"},
      {"emulate --to 127.0.0.1 --duration 1", "is not ADDRESS:PORT"},
      {"replay " + (dir / "junk.rec").string() + " --to 127.0.0.1:5000", "not a mao-vdif recording"},
      {"replay " + (dir / "missing.rec").string() + " --to 127.0.0.1:5000", "cannot read"},
      {"record --listen 127.0.0.1:99999 --out " + (dir / "x.rec").string(), "not a number 0..65535"},
      {"", "A subcommand is required"},
  };
  for (const Case& c : cases) {
    const int rc = run_bounded(c.args, dir / "out.log");
    const std::string out = slurp(dir / "out.log");
    EXPECT_EQ(rc, 2) << c.args << "\n" << out;
    EXPECT_NE(out.find(c.message), std::string::npos) << c.args << "\n" << out;
  }
}

}  // namespace
}  // namespace mao::correlator
