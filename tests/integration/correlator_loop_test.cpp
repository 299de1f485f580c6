// The loop closed through the correlator path, every part a real process on
// the loopback DDS configuration (domains 51, 52):
//
//   scenario player -> (w, elevation) -> mao-correlator-emulator -> VDIF/UDP
//   127.0.0.1 -> mao-sensor-bridge --source correlator -> mao_epl ->
//   controller -> actuator (simulated drive) -> mao_state -> emulator ...
//
// Profile nobeyama45m-paper-mm (the paper's loop in mm, feeds c t r b l,
// T = 0.1 s) and scenario paper-correlator (10 w1, 10 w2, 20 w1, 5 s each);
// 5 ms integrations on the pattern "c t r b l": 4 spectra per feed per period.

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <iterator>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <regex>
#include <sstream>
#include <thread>

#include "config/loader.hpp"
#include "dds_layer/clock.hpp"
#include "../unit/tool_run.hpp"
#include "loop_helpers.hpp"
#include "cosmos_emulator_process.hpp"
#include "free_port.hpp"
#include "service_process.hpp"
#include "sim/batch_simulator.hpp"
#include "test_bus.hpp"

namespace mao::testing {
namespace {

namespace fs = std::filesystem;

constexpr const char* kProfile = "nobeyama45m-paper-mm";
constexpr const char* kScenario = "paper-correlator";
constexpr double kPeriod = 0.1;   // s
constexpr double kMm = 1e3;       // telemetry is in metres; the profile in mm


std::vector<std::string> common_args(int domain) {
  return {"--domain", std::to_string(domain), "--profile", kProfile, "--sample-interval", std::to_string(kPeriod),
          "--enable", "--heartbeat", "0.2"};
}

struct Loop {
  std::unique_ptr<ServiceProcess> homology, actuator, controller, bridge, player, emulator;
};

std::unique_ptr<ServiceProcess> start_emulator(int domain, int port, const fs::path& log) {
  return std::make_unique<ServiceProcess>(
      "mao-correlator-emulator",
      std::vector<std::string>{"--domain", std::to_string(domain), "--profile", kProfile, "--to", "127.0.0.1:" + std::to_string(port),
       "--integration-ms", "5", "--snr", "30", "--seed", "7", "--report-interval", "2"},
      log, 90);
}

// cosmos_port > 0: the actuator drives COSMOS (its emulator on that port),
// whose pullwte elevation is the only one (the player sends none).
Loop start_loop(TestBus& bus, int domain, int port, const fs::path& logs, int cosmos_port = 0) {
  Loop l;
  const auto args = common_args(domain);
  l.homology = std::make_unique<ServiceProcess>("mao-homology", args, logs / "homology.log", 90);
  auto actuator_args = plus(args, {"--drive-rate", "500", "--state-rate", "500"});
  if (cosmos_port > 0) {
    // A fresh emulator holds 0, 0: assumed, and kept in a state file of this run.
    fs::remove(logs / "cosmos-offsets");
    actuator_args = plus(actuator_args, {"--backend", "cosmos", "--cosmos-port", std::to_string(cosmos_port),
                                         "--weather-interval", "0.5", "--cosmos-assume-zero", "--cosmos-state-file",
                                         (logs / "cosmos-offsets").string()});
  }
  l.actuator = std::make_unique<ServiceProcess>("mao-actuator", actuator_args, logs / "actuator.log", 90);
  l.controller = std::make_unique<ServiceProcess>("mao-controller", args, logs / "controller.log", 90);
  l.bridge = std::make_unique<ServiceProcess>(
      "mao-sensor-bridge",
      plus(args, {"--source", "correlator", "--vdif-listen", "127.0.0.1:" + std::to_string(port),
                  "--counters-log-interval", "2"}),
      logs / "sensor-bridge.log", 90);
  const bool up = loop_services_reported(bus, 20.0);
  EXPECT_TRUE(up) << "services did not report within 20 s; logs in " << logs;
  l.emulator = start_emulator(domain, port, logs / "emulator.log");
  // The bridge's first period of spectra becomes each feed's bandpass
  // calibration, the zero of its EPL, and the emulator sends only once it
  // hears the world from the player. The player's lead-in holds the
  // scenario's t = 0 state (w = 0) for 4 s so that the calibration is taken
  // there even when everything starts slowly (ThreadSanitizer); a calibration
  // inside the first segment would shift every later one by 10 w1.
  // calibration_before_first_step() checks it.
  auto player_args = plus(args, {"--scenario", kScenario, "--lead-in", "4"});
  if (cosmos_port > 0) player_args.push_back("--no-elevation");
  l.player = std::make_unique<ServiceProcess>("mao-scenario-player", player_args, logs / "scenario-player.log", 90);
  return l;
}

// The spectra the emulator skipped so far because it fell behind real time
// (its log's last "N spectra sent, M skipped (late)" report, or its final
// "sent N spectra (...), skipped M"); 0 when it has not reported.
long skipped_spectra(const fs::path& emulator_log) {
  std::ifstream in(emulator_log);
  std::stringstream text;
  text << in.rdbuf();
  const std::string all = text.str();
  static const std::regex kSkipped("skipped ([0-9]+)|([0-9]+) skipped");
  long skipped = 0;
  for (auto it = std::sregex_iterator(all.begin(), all.end(), kSkipped); it != std::sregex_iterator(); ++it) {
    skipped = std::stol((*it)[1].matched ? (*it)[1].str() : (*it)[2].str());
  }
  return skipped;
}

// The bridge's first published EPL period ends no earlier than its
// calibration period (the first it saw): before w's first step at 1 s, the
// EPL zero is the state at w = 0, as the batch simulator's is.
void expect_calibrated_before_first_step(const TestBus& bus, double offset_ns, const fs::path& logs) {
  ASSERT_FALSE(bus.epls.empty()) << "no EPL sample; logs in " << logs;
  const double t = (static_cast<double>(bus.epls.front().source_time_ns) - offset_ns) * 1e-9;
  EXPECT_LT(t, 1.0) << "the bridge's calibration period ended at scenario t >= " << t
                    << " s, after w's first step at 1 s; logs in " << logs;
}

TEST(CorrelatorLoop, ClosedThroughVdifItConvergesAsTheBatchSimulator) {
  use_loopback_dds();
  const int domain = 51;
  const int port = free_udp_port();
  const auto logs = log_dir("correlator-loop");
  TestBus bus(domain);
  auto loop = start_loop(bus, domain, port, logs);
  // The scenario lasts 20 s; the player exits at its end.
  ASSERT_TRUE(bus.poll_until([&] { return !loop.player->running(); }, 45.0)) << "logs in " << logs;
  bus.poll_for(0.3);
  const double offset_ns = scenario_offset_ns(bus.disturbances);
  expect_calibrated_before_first_step(bus, offset_ns, logs);
  const auto run = trajectory(bus.telemetry, offset_ns, kMm);
  // One sample per 0.1 s for ~20 s, less the start (calibration, discovery).
  ASSERT_GT(run.size(), 150U) << "closed-loop telemetry samples; logs in " << logs;
  std::size_t correlator_samples = 0;
  for (const auto& e : bus.epls) correlator_samples += text(e.source, sizeof e.source) == "correlator" ? 1 : 0;
  EXPECT_EQ(correlator_samples, bus.epls.size()) << "every EPL sample comes from the correlator source";
  // The samples look like the simulated source's: one per T, per-feed valid
  // flags, and for a valid feed a quality (the fit residual, m) below the
  // default --max-residual 1 mm and above 0 (the synthesized noise).
  std::size_t valid_feeds = 0;
  for (const auto& e : bus.epls) {
    EXPECT_NEAR(e.integration_s, kPeriod, 1e-9);
    ASSERT_EQ(e.radiator_count, 5);
    for (int i = 0; i < 5; ++i) {
      if (!e.valid[i]) continue;
      ++valid_feeds;
      EXPECT_GT(e.quality[i], 0.0);
      EXPECT_LT(e.quality[i], 1e-3);
    }
  }
  // Most feed-periods are valid: all but the calibration period and the
  // periods that straddle a step of w (or lost spectra under load).
  EXPECT_GT(static_cast<double>(valid_feeds), 0.9 * 5.0 * static_cast<double>(bus.epls.size()));

  // Settled values, averaged over the last second of each segment, against
  // values derived independently (numpy, quoted in tests/unit/paper_scenario_test.cpp
  // and services_test.cpp; the units here are mm). Tolerance 0.02 mm: the
  // estimator's EPL noise at snr 30 is ~1 um per feed and period (per-bin phase
  // noise 1 / (30 sqrt(2 x 32)) rad over 375 bins, x c / 2 pi f), and after
  // 4 s the loop's slowest mode (-1.57 rad/s) has decayed to e^-6.3 = 0.2 %
  // of a ~2.5 mm step, i.e. ~5 um; 0.02 mm leaves room for both.
  const double tol = 0.02;
  EXPECT_LT(mean_over(run, 5.0, 5.95, &Point::xi).cwiseAbs().maxCoeff(), tol) << "xi_hat -> 0 on 10 w1";
  EXPECT_LT((mean_over(run, 5.0, 5.95, &Point::u) - v2(-2.526419492061, -0.61348807051)).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT(mean_over(run, 11.0, 11.95, &Point::xi).cwiseAbs().maxCoeff(), tol) << "xi_hat -> 0 on 10 w2";
  EXPECT_LT((mean_over(run, 11.0, 11.95, &Point::u) - v2(-2.554, -2.552)).cwiseAbs().maxCoeff(), tol);
  Eigen::VectorXd q_w2(5);  // (I - Pi) 10 w2: w2 is not in Image M
  q_w2 << -4.136166871179e-03, 1.993924343110e-03, -1.863738816573, 5.284425105050e-04, 1.866261183427;
  EXPECT_LT((mean_over(run, 11.0, 11.95, &Point::q) - q_w2).cwiseAbs().maxCoeff(), tol);
  // 20 w1: u_1 held at -u_bar = -4 mm, v_1 = u_bar / k_i = 4 / 1.57, xi_1 = 1.0528 mm.
  for (const auto& p : run) {
    if (p.t > 14.5 && p.t < 17.95) {
      EXPECT_NEAR(p.u(0), -4.0, 1e-12) << "t = " << p.t;
    }
  }
  EXPECT_NEAR(mean_over(run, 17.0, 17.95, &Point::v)(0), 4.0 / 1.57, tol);
  EXPECT_NEAR(mean_over(run, 17.0, 17.95, &Point::xi)(0), 1.052838984122, tol);

  // Against the batch simulator at the same period (the same pure code,
  // instantaneous measurement): in the last 0.8 s of each segment within the
  // same 0.02 mm; elsewhere, from two periods after each step of w, within
  // 1 mm. Why that much: the correlator's EPL is each feed's average over a
  // period, the switch visits the feeds in turn, and the sample is published
  // at the period's end. The period that straddles a step of w gives each
  // feed a different w, so that one sample's xi_hat can be off by up to
  // |M^+ dw| ~ 5 mm (20 w1), moving v by T x 5 = 0.5 mm and u by k_i x 0.5 =
  // 0.8 mm, which then decays with the loop's own modes.
  auto profile = config::load_profile(kProfile);
  const auto scenario = config::load_scenario(kScenario, profile);
  sim::BatchSimulator batch(profile, scenario, kPeriod);
  std::vector<Eigen::VectorXd> batch_u;
  while (!batch.done()) batch_u.push_back(batch.advance().control->u);
  double worst = 0.0, worst_settled = 0.0;
  std::ofstream csv(logs / "u-vs-batch.csv");  // for a look when it fails
  csv << "t,u1,u2,batch_u1,batch_u2\n";
  for (const auto& p : run) {
    if (p.t < 0.5 || p.t > 19.8) continue;
    const double k = p.t / kPeriod;
    const auto i = static_cast<std::size_t>(k);
    if (i + 1 >= batch_u.size()) continue;
    const double s = k - static_cast<double>(i);
    const Eigen::VectorXd u_batch = (1.0 - s) * batch_u[i] + s * batch_u[i + 1];
    csv << p.t << "," << p.u(0) << "," << p.u(1) << "," << u_batch(0) << "," << u_batch(1) << "\n";
    const double d = (p.u - u_batch).cwiseAbs().maxCoeff();
    // From one period before a step of w (at 1, 6, 7, 12, 13, 18 s; the
    // batch u interpolated between its samples leans into the step) to two
    // periods after it, the loops see the step at different instants: not compared.
    bool near_step = false;
    for (double step : {1.0, 6.0, 7.0, 12.0, 13.0, 18.0}) {
      near_step = near_step || (p.t > step - kPeriod && p.t < step + 2.0 * kPeriod + 0.05);
    }
    if (near_step) continue;
    worst = std::max(worst, d);
    // The last 0.8 s of every segment, clear of the next step.
    const double into = std::fmod(p.t + 5.0, 6.0);  // segments start at 1, 7, 13 s
    if (into > 4.0 && into < 4.8) worst_settled = std::max(worst_settled, d);
  }
  EXPECT_LT(worst_settled, tol);
  // 1.5 mm: the 1 mm of the straddling period above, plus half a millimetre
  // for a few spectra lost on the way. The batch simulator sees every feed
  // in every period; when the emulator (a test instrument) falls behind real
  // time on a loaded host it skips spectra, the bridge marks the feeds of
  // those periods invalid, and the controller rightly estimates from the
  // feeds that remain (M_S^+ of fewer rows), so its transient is no longer
  // the batch's (168 skipped under a concurrent build gave 2.15 mm, 24 gave
  // 1.19 mm). Then the transient is not a judgement of the loop, and what is
  // judged is what the loop promises for lost data: the bridge counted it
  // (invalid feeds in its status) and the settled values above still hold.
  const long skipped = skipped_spectra(logs / "emulator.log");
  if (skipped <= 8) {
    EXPECT_LT(worst, 1.5) << skipped << " spectra skipped by the emulator";
  } else {
    const auto* b = bus.latest_status("sensor-bridge");
    ASSERT_NE(b, nullptr);
    static const std::regex kInvalid("invalid=([0-9]+)");
    std::smatch m;
    const std::string d = b->detail;
    ASSERT_TRUE(std::regex_search(d, m, kInvalid)) << d;
    EXPECT_GT(std::stol(m[1].str()), 0) << "the emulator skipped " << skipped
                                        << " spectra and the bridge counted no invalid feed: " << d;
    std::cout << "the emulator skipped " << skipped << " spectra (host behind real time): transient |du| " << worst
              << " mm not judged against the batch simulator\n";
  }
  std::cout << "correlator loop vs batch: max |du| " << worst << " mm overall, " << worst_settled << " mm settled; "
            << run.size() << " closed-loop samples\n";

  // The bridge's status shows the counters, and nothing was lost on loopback.
  const auto* bridge = bus.latest_status("sensor-bridge");
  ASSERT_NE(bridge, nullptr);
  const std::string detail = bridge->detail;
  EXPECT_NE(detail.find("source=correlator vdif=ok"), std::string::npos) << detail;
  EXPECT_NE(detail.find("trunc=0 foreign=0"), std::string::npos) << detail;
}

TEST(CorrelatorLoop, FromVdifToCosmosItConvergesAsTheSimulatedLoopWithinCosmosStepLimits) {
  // The whole real-interface path: scenario -> correlator emulator -> UDP ->
  // bridge -> controller -> actuator -> COSMOS emulator (TCP), the drive state
  // (modelled from what COSMOS confirmed) -> correlator emulator.
  use_loopback_dds();
  const int domain = 54;
  const int port = free_udp_port();
  const auto logs = log_dir("correlator-cosmos-loop");
  // Elevation fixed at 45 deg, at most 90 s.
  CosmosEmulatorProcess cosmos(logs / "cosmos-emulator.log", {"--el-start", "45", "--el-rate", "0"});
  const int cosmos_port = cosmos.port;
  TestBus bus(domain);
  auto loop = start_loop(bus, domain, port, logs, cosmos_port);
  ASSERT_TRUE(bus.poll_until([&] { return !loop.player->running(); }, 45.0)) << "logs in " << logs;
  bus.poll_for(0.3);
  const double offset_ns = scenario_offset_ns(bus.disturbances);
  expect_calibrated_before_first_step(bus, offset_ns, logs);
  const auto run = trajectory(bus.telemetry, offset_ns, kMm);
  ASSERT_GT(run.size(), 150U) << "closed-loop telemetry samples; logs in " << logs;

  // COSMOS's own limits apply on top of the profile's (which has none):
  // per command |dZ| <= 0.300 mm, |dX| <= 0.375 mm, and steps below 0.05 mm
  // are not sent. So u can rest up to 0.05 mm from the controller's command,
  // and xi_hat up to that from 0: tolerance 0.05 mm + the 0.02 mm of the
  // simulated-drive correlator loop above = 0.07 mm.
  const double tol = 0.07;
  EXPECT_LT(mean_over(run, 5.0, 5.95, &Point::xi).cwiseAbs().maxCoeff(), tol) << "xi_hat -> 0 on 10 w1";
  EXPECT_LT((mean_over(run, 5.0, 5.95, &Point::u) - v2(-2.526419492061, -0.61348807051)).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT(mean_over(run, 11.0, 11.95, &Point::xi).cwiseAbs().maxCoeff(), tol) << "xi_hat -> 0 on 10 w2";
  EXPECT_LT((mean_over(run, 11.0, 11.95, &Point::u) - v2(-2.554, -2.552)).cwiseAbs().maxCoeff(), tol);
  // 20 w1: the controller holds u_1 at -u_bar = -4 mm (exactly, its own
  // saturation), v_1 at u_bar / k_i; COSMOS confirmed Z within 0.05 mm of
  // -4 mm (it makes no step below 0.05 mm, so it may stop short of -4).
  for (const auto& p : run) {
    if (p.t > 15.0 && p.t < 17.95) {
      EXPECT_NEAR(p.u(0), -4.0, 1e-12) << "t = " << p.t;
    }
  }
  EXPECT_NEAR(mean_over(run, 17.0, 17.95, &Point::v)(0), 4.0 / 1.57, tol);
  bool z_at_limit = false;
  double last_z_mm = NAN;
  for (const auto& st : bus.states) {
    const double t = (static_cast<double>(st.source_time_ns) - offset_ns) * 1e-9;
    if (t > 17.0 && t < 17.95) {
      last_z_mm = st.target_m[0] * kMm;
      z_at_limit = std::abs(last_z_mm + 4.0) <= 0.05 + 1e-9;
    }
  }
  EXPECT_TRUE(z_at_limit) << "COSMOS's confirmed Z at the end of 20 w1: " << last_z_mm << " mm, wanted -4 +- 0.05 mm";

  // COSMOS saw pushsub commands, each within its limits.
  EXPECT_GT(cosmos.received_pushsub().size(), 50U) << "pushsub commands received by the COSMOS emulator";
  EXPECT_FALSE(cosmos.log_contains("limit-violation"));
  const auto* actuator = bus.latest_status("actuator");
  ASSERT_NE(actuator, nullptr);
  EXPECT_NE(std::string(actuator->detail).find("cosmos=connected"), std::string::npos) << actuator->detail;
  cosmos.process->stop();
}

TEST(CorrelatorLoop, StoppedVdifHoldsTheControllerAndARestartedEmulatorResumesIt) {
  use_loopback_dds();
  const int domain = 52;
  const int port = free_udp_port();
  const auto logs = log_dir("correlator-fault");
  TestBus bus(domain);
  auto loop = start_loop(bus, domain, port, logs);
  // Into the 10 w1 segment (1 .. 6 s): w stays constant until the emulator is back.
  ASSERT_TRUE(bus.poll_until(
      [&] { return !bus.disturbances.empty() && bus.disturbances.back().scenario_time_s > 3.5; }, 30.0))
      << "logs in " << logs;
  ASSERT_FALSE(bus.telemetry.empty()) << "no telemetry; logs in " << logs;
  loop.emulator->stop();
  const std::int64_t stopped_ns = dds_layer::now_ns();
  bus.drain();
  const Eigen::VectorXd u_before = Eigen::Map<const Eigen::VectorXd>(bus.telemetry.back().u_m, 2) * kMm;
  const Eigen::VectorXd v_before = Eigen::Map<const Eigen::VectorXd>(bus.telemetry.back().v_m_times_s, 2) * kMm;
  // The controller reports late EPL (its deadline 1.5 T, watchdog every T/2)...
  const auto late_after = [&](const char* component, const char* reason) {
    return bus.poll_until(
        [&] {
          for (const auto& s : bus.statuses) {
            if (text(s.service, sizeof s.service) == component && s.input_late && s.source_time_ns > stopped_ns &&
                std::string(s.reason).find(reason) != std::string::npos) {
              return true;
            }
          }
          return false;
        },
        3.0);
  };
  EXPECT_TRUE(late_after("controller", "EPL samples late")) << "logs in " << logs;
  // ... and the bridge says why: no VDIF.
  EXPECT_TRUE(late_after("sensor-bridge", "no VDIF spectra")) << "logs in " << logs;
  EXPECT_NE(std::string(bus.latest_status("sensor-bridge")->detail).find("vdif=silent"), std::string::npos)
      << bus.latest_status("sensor-bridge")->detail;
  ASSERT_TRUE(bus.poll_until([&] { return !bus.states.empty() && bus.states.back().holding; }, 2.0));
  // The bridge published nothing after the stream stopped (the last period
  // may complete up to one period after the stop; 0.25 s allows for delivery).
  bus.poll_for(0.5);
  for (const auto& e : bus.epls) {
    EXPECT_LT(e.source_time_ns, stopped_ns + 250'000'000) << "EPL published " << static_cast<double>(e.source_time_ns - stopped_ns) * 1e-9
                                                          << " s after the VDIF stream stopped";
  }

  // Restart the emulator: the loop resumes.
  const std::size_t telemetry_before = bus.telemetry.size();
  loop.emulator = start_emulator(domain, port, logs / "emulator-2.log");
  ASSERT_TRUE(bus.poll_until(
      [&] {
        for (std::size_t i = telemetry_before; i < bus.telemetry.size(); ++i) {
          if (bus.telemetry[i].mode == mao_msg_MODE_CLOSED_LOOP) return true;
        }
        return false;
      },
      15.0))
      << "logs in " << logs;
  ASSERT_TRUE(bus.poll_until([&] { auto* s = bus.latest_status("controller"); return s && !s->input_late; }, 2.0));
  ASSERT_TRUE(bus.poll_until([&] { auto* s = bus.latest_status("sensor-bridge"); return s && !s->input_late; }, 2.0));
  const mao_msg_ControllerTelemetry* resumed = nullptr;
  for (std::size_t i = telemetry_before; i < bus.telemetry.size() && !resumed; ++i) {
    if (bus.telemetry[i].mode == mao_msg_MODE_CLOSED_LOOP) resumed = &bus.telemetry[i];
  }
  ASSERT_NE(resumed, nullptr);
  ASSERT_LT(bus.disturbances.back().scenario_time_s, 5.9) << "the emulator came back after w changed: premise lost";
  // The first period after the restart is not published (the emulator may
  // have come back part way through it, leaving only the feeds the switch
  // visits last valid: M^+ of those rows would move xi_hat by M_S^+ (I - Pi)
  // 10 w1, u by up to 4.9 mm for two feeds, 1.59 mm for b and l - CI once saw
  // exactly that). So the first sample resumed with has every feed, ...
  const mao_msg_EplMeasurement* resumed_epl = nullptr;  // the first EPL sample after the gap seen here
  for (const auto& e : bus.epls) {
    if (e.source_time_ns > stopped_ns + 250'000'000 && !resumed_epl) resumed_epl = &e;
  }
  ASSERT_NE(resumed_epl, nullptr) << "no EPL sample after the restart; logs in " << logs;
  for (int i = 0; i < 5; ++i) {
    EXPECT_TRUE(resumed_epl->valid[i]) << "feed " << i << " of EPL sample " << resumed_epl->sequence_number
                                       << ", the first after the gap (the controller resumed on "
                                       << resumed->epl_sequence << ")";
  }
  // ... w did not change and the plant held, so xi_hat is where it was; the
  // integrator was frozen through the gap, so v resumes where it was but for
  // one period of xi_hat (|xi_hat| < 1 mm 2.5 s into the segment: |dv| < T x 1
  // = 0.1 mm), and u by k_p |dxi_hat| plus the noise: bound 1 mm, a quarter of u_bar.
  const Eigen::VectorXd u_after = Eigen::Map<const Eigen::VectorXd>(resumed->u_m, 2) * kMm;
  const Eigen::VectorXd v_after = Eigen::Map<const Eigen::VectorXd>(resumed->v_m_times_s, 2) * kMm;
  EXPECT_LT((v_after - v_before).cwiseAbs().maxCoeff(), 0.1)
      << "v before [" << v_before.transpose() << "], after [" << v_after.transpose() << "]";
  EXPECT_LT((u_after - u_before).cwiseAbs().maxCoeff(), 1.0)
      << "u before [" << u_before.transpose() << "], after [" << u_after.transpose() << "]";
  ASSERT_TRUE(bus.poll_until([&] { return !bus.states.empty() && !bus.states.back().holding; }, 2.0));
}

// The processes refuse bad options with exit code 2 and a message naming the option.
TEST(CorrelatorLoop, BadOptionsExitWithCode2NamingTheOption) {
  use_loopback_dds();
  const auto logs = log_dir("correlator-options");
  const int busy = free_udp_port();
  // A port already taken by another socket (no SO_REUSEADDR without a group).
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<std::uint16_t>(busy));
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  const std::vector<std::pair<std::string, std::string>> cases{
      {"mao-sensor-bridge --profile nobeyama45m-paper-mm --domain 53 --source correlator --epl-period 0.5",
       "--epl-period 0.5: longer than 1.25 T"},
      {"mao-sensor-bridge --profile nobeyama45m-paper-mm --domain 53 --source vdif", "--source"},
      {"mao-sensor-bridge --profile nobeyama45m-paper --domain 53 --source correlator",
       "--feed-pattern 'c t r b l': "},  // the paper profile's radiators are r1..r5
      {"mao-sensor-bridge --profile nobeyama45m-paper-mm --domain 53 --source correlator --vdif-listen 127.0.0.1:" +
           std::to_string(busy),
       "--vdif-listen 127.0.0.1:" + std::to_string(busy) + ": cannot bind"},
      {"mao-correlator-emulator --profile nobeyama45m-paper-mm --to 127.0.0.1:0", "--to: '127.0.0.1:0': port must be 1..65535"},
      {"mao-correlator-emulator --profile nobeyama45m-paper-mm --to 10.1.2.3:11111", "not a loopback address"},
      {"mao-correlator-emulator --profile nobeyama45m-paper-mm --integration-ms 7", "--integration-ms"},
      {"mao-correlator-emulator --profile nobeyama45m-paper-mm --pattern 'c t q'", "--pattern: 'c t q': "},
  };
  int k = 0;
  for (const auto& [command, says] : cases) {
    const auto space = command.find(' ');
    const auto r = run_tool_logged(command.substr(0, space), command.substr(space + 1),
                                   logs / ("case-" + std::to_string(k++) + ".log"), 30);
    EXPECT_EQ(r.exit_code, 2) << command << ": " << r.output;
    EXPECT_NE(r.output.find(says), std::string::npos) << command << ": " << r.output;
  }
  ::close(fd);
}

}  // namespace
}  // namespace mao::testing
