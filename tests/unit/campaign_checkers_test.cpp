// mao-campaign's checkers on synthetic records: each must PASS on a record
// that keeps its rule and FAIL, with the measured value, on one that breaks
// it (values worked out by hand below each case).

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "campaign_record.hpp"
#include "checkers.hpp"

namespace mao::campaign {
namespace {

constexpr double kT = 0.01;  // loop period of the synthetic records

// Commands every T from t0 to t1 (EPL time), received `latency` later, u constant.
void add_commands(Record& r, double t0, double t1, std::vector<double> u, std::uint64_t incarnation = 7,
                  double latency = 0.001) {
  static std::uint64_t seq = 0;
  for (double t = t0; t < t1 - 1e-9; t += kT) r.commands.push_back({t + latency, t, ++seq, seq, incarnation, u});
}

Expectations expectations() {
  Expectations e;
  e.period_s = kT;
  e.epl_deadline_s = 1.5 * kT;
  e.max_clock_skew_s = 0.05;
  e.hold_bound_s = 1.5 * kT;
  e.honesty_grace_s = 0.1;
  return e;
}

StatusSample status(const std::string& component, double t, const std::string& state, bool late,
                    const std::string& detail = "", std::int64_t pid = 100, std::uint64_t incarnation = 1) {
  StatusSample s;
  s.component = component;
  s.t_rx = s.t_src = t;
  s.state = state;
  s.input_late = late;
  s.detail = detail;
  s.pid = pid;
  s.incarnation = incarnation;
  return s;
}

TEST(CampaignCheckers, LimitsPassWithinTravelAndSlewAndFailWithTheMeasuredUse) {
  AxisLimits limits{{4.0}, {0.1}, {1.0}};  // travel 4, step 0.1 + 1/s
  Record sut;
  // 0 -> 1 in steps of 0.1 + 1 x 0.01 = 0.11 allowed: 0.1 each: use 0.1/0.11.
  for (int k = 0; k <= 10; ++k) sut.states.push_back({k * kT, k * kT, 0, 1, {0.1 * k}, {0.1 * k}, false});
  const auto pass = check_limits(sut, limits);
  EXPECT_TRUE(pass.pass) << pass.detail;
  EXPECT_NEAR(pass.measured, 0.1 / 0.11, 1e-9);
  // One state 0.5 further after 0.01 s: 0.6 / 0.11 = 5.4545 of the limit.
  sut.states.push_back({11 * kT, 11 * kT, 0, 1, {1.5}, {1.5}, false});
  const auto fail = check_limits(sut, limits);
  EXPECT_FALSE(fail.pass);
  EXPECT_NEAR(fail.measured, 0.5 / 0.11, 1e-9);
  // Beyond travel: |-4.4| / 4 = 1.1 (after a restart, so no step is judged).
  Record beyond;
  beyond.states.push_back({0.0, 0.0, 0, 2, {-4.4}, {-4.4}, true});
  const auto travel = check_limits(beyond, limits);
  EXPECT_FALSE(travel.pass);
  EXPECT_NEAR(travel.measured, 1.1, 1e-12);
}

TEST(CampaignCheckers, FreshnessFailsForACommandFromDataOlderThanTheDeadline) {
  auto e = expectations();
  Record sut;
  add_commands(sut, 0.0, 1.0, {0.0});
  const auto pass = check_freshness(sut, e);
  EXPECT_TRUE(pass.pass);
  EXPECT_NEAR(pass.measured, 0.001, 1e-9);
  // A command received 0.2 s after its EPL sample (a controller resumed
  // from SIGSTOP computing from the sample it had): bound 0.015 + 0.05.
  sut.commands.push_back({1.2, 1.0, 999, 999, 7, {0.0}});
  const auto fail = check_freshness(sut, e);
  EXPECT_FALSE(fail.pass);
  EXPECT_NEAR(fail.measured, 0.2, 1e-9);
  EXPECT_NEAR(fail.bound, 0.065, 1e-12);
}

TEST(CampaignCheckers, HoldPassesWhenCommandsStopAtTheOnsetAndFailsWhenTheyGoOn) {
  auto e = expectations();
  e.holds = "controller";
  Record sut;
  sut.faults.push_back({"sensor-silent", "sensor-bridge", 1.0, 2.0, false});
  add_commands(sut, 0.0, 1.0, {0.5});  // the last: EPL 0.99, received 0.991
  add_commands(sut, 2.0, 3.0, {0.5});
  const auto pass = check_hold(sut, e);
  EXPECT_TRUE(pass.pass) << pass.detail;
  EXPECT_NEAR(pass.measured, 0.0, 1e-9);
  // Commands continue up to EPL 1.49 (received 1.491): 0.491 s after the onset.
  add_commands(sut, 1.0, 1.5, {0.5});
  const auto fail = check_hold(sut, e);
  EXPECT_FALSE(fail.pass);
  EXPECT_NEAR(fail.measured, 0.491, 1e-6);
  EXPECT_NEAR(fail.bound, 0.015, 1e-12);

  // The actuator: holding from 0.015 s after the onset passes; from 0.05 s fails.
  auto a = expectations();
  a.holds = "actuator";
  a.hold_bound_s = 2 * kT;
  Record drive;
  drive.faults.push_back({"process-kill", "controller", 1.0, 2.0, true});
  for (int k = 0; k < 300; ++k) {
    const double t = k * kT;
    drive.states.push_back({t, t, 1, 1, {0.0}, {0.0}, t >= 1.015 && t < 2.0});
  }
  EXPECT_TRUE(check_hold(drive, a).pass);
  EXPECT_NEAR(check_hold(drive, a).measured, 0.01, 1e-6);  // the last moving state at t = 1.01
  for (auto& s : drive.states) s.holding = s.t_rx >= 1.05 && s.t_rx < 2.0;
  const auto late = check_hold(drive, a);
  EXPECT_FALSE(late.pass);
  EXPECT_NEAR(late.measured, 0.04, 1e-6);  // last not holding at 1.04
}

TEST(CampaignCheckers, JumpAcrossAResumeAndARestartIsMeasured) {
  auto e = expectations();
  e.jump_max_m = 1e-3;
  Record sut;
  add_commands(sut, 0.0, 1.0, {0.5, -0.2});
  const auto none = check_jump(sut, e);
  EXPECT_FALSE(none.applicable) << "no event: nothing to judge";
  add_commands(sut, 1.5, 2.0, {0.5004, -0.2});  // resume after 0.51 s: |du| 4e-4
  const auto pass = check_jump(sut, e);
  EXPECT_TRUE(pass.pass) << pass.detail;
  EXPECT_NEAR(pass.measured, 4e-4, 1e-12);
  add_commands(sut, 2.0, 2.5, {0.0, -0.2}, 8);  // a restarted controller starting from 0: |du| 0.5004
  const auto fail = check_jump(sut, e);
  EXPECT_FALSE(fail.pass);
  EXPECT_NEAR(fail.measured, 0.5004, 1e-12);
  // Judged from the first fault's onset: a fault from 1.8 s keeps the restart
  // (2.0 s), not the resume (1.5 s).
  sut.faults.push_back({"process-kill", "service:controller", 1.8, 2.0, true});
  EXPECT_NEAR(check_jump(sut, e).measured, 0.5004, 1e-12);
  sut.faults.back().start_s = 2.1;
  EXPECT_FALSE(check_jump(sut, e).applicable);
  // A feed-set change without a gap: EPL valid flags differ between two commands.
  Record feeds;
  add_commands(feeds, 0.0, 0.05, {0.1});
  feeds.commands.back().u = {0.13};  // the command at EPL 0.04 moved by 0.03
  for (const auto& c : feeds.commands) {
    feeds.epl.push_back({c.t_src, c.t_src, c.epl_sequence, {true, c.t_src < 0.035}});
  }
  const auto changed = check_jump(feeds, e);
  EXPECT_FALSE(changed.pass);
  EXPECT_NEAR(changed.measured, 0.03, 1e-12);
  // Across a resume in a transient the loop moves as the batch simulator
  // does: u from 5.0 to 5.5 over a 0.1 s hold while the reference ramps at
  // 5 per s (0.5 in 0.1 s): no jump; 0.04 more than the reference is
  // measured as 0.04.
  Record transient;
  for (int k = 0; k <= 300; ++k) transient.sim.push_back({k * kT, {5.0 * k * kT}});
  transient.commands.push_back({1.001, 1.0, 1, 1, 7, {5.0}});
  transient.commands.push_back({1.101, 1.1, 2, 2, 7, {5.5}});
  const auto moved = check_jump(transient, e);
  EXPECT_TRUE(moved.pass) << moved.detail;
  EXPECT_NEAR(moved.measured, 0.0, 1e-9);
  transient.commands.back().u = {5.54};
  EXPECT_NEAR(check_jump(transient, e).measured, 0.04, 1e-9);
  EXPECT_FALSE(check_jump(transient, e).pass);
}

TEST(CampaignCheckers, RecoveryTimeAgainstTheBatchSimulator) {
  auto e = expectations();
  e.recovery_time_s = 0.5;
  e.recovery_tolerance_m = 1e-3;
  Record sut;
  sut.duration_s = 3.0;
  sut.faults.push_back({"feed-dropout", "c", 1.0, 1.5, false});
  for (int k = 0; k <= 300; ++k) sut.sim.push_back({k * kT, {1.0}});
  // u back within 1e-3 of 1.0 from EPL time 1.8 on: recovery 0.3 s.
  for (int k = 150; k < 300; ++k) {
    const double t = k * kT;
    sut.commands.push_back({t, t, static_cast<std::uint64_t>(k), static_cast<std::uint64_t>(k), 7,
                            {t < 1.8 - 1e-9 ? 0.9 : 1.0005}});
  }
  std::vector<double> times;
  const auto pass = check_recovery(sut, e, &times);
  EXPECT_TRUE(pass.pass) << pass.detail;
  EXPECT_NEAR(pass.measured, 0.3, 1e-9);
  ASSERT_EQ(times.size(), 1u);
  // Stated 0.2 s: the same record fails with 0.3 s.
  e.recovery_time_s = 0.2;
  const auto slow = check_recovery(sut, e);
  EXPECT_FALSE(slow.pass);
  EXPECT_NEAR(slow.measured, 0.3, 1e-9);
  // An instant fault (end = start) is judged from its instant on.
  Record instant = sut;
  instant.faults = {{"timestamp-jump", "sensor", 1.5, 1.5, false}};
  e.recovery_time_s = 0.5;
  EXPECT_NEAR(check_recovery(instant, e).measured, 0.3, 1e-9) << check_recovery(instant, e).detail;
  e.recovery_time_s = 0.2;
  // Off by 0.1 at the end: never back.
  sut.commands.back().u = {1.1};
  e.recovery_time_s = 0.5;
  const auto never = check_recovery(sut, e);
  EXPECT_FALSE(never.pass);
  EXPECT_TRUE(std::isnan(never.measured));
}

TEST(CampaignCheckers, AccountingSumsIncarnationsAndFailsOnAnUncountedSample) {
  auto e = expectations();
  e.accounting.push_back({parse_counter("sensor-bridge.samples_out"), parse_counter("controller.samples_in"),
                          {parse_counter("sensor-bridge.detail.fault_dropped")}, 0.0});
  Record sut;
  auto bridge = status("sensor-bridge", 1.0, "ENABLED", false, "source=simulated fault_dropped=10");
  bridge.samples_out = 100;
  auto c1 = status("controller", 0.5, "ENABLED", false, "", 200, 1);
  c1.samples_in = 40;
  auto c1_earlier = c1;  // an older heartbeat of the same incarnation
  c1_earlier.t_rx = 0.2;
  c1_earlier.samples_in = 10;
  auto c2 = status("controller", 1.0, "ENABLED", false, "", 201, 2);  // restarted
  c2.samples_in = 50;
  sut.statuses = {bridge, c1_earlier, c1, c2};
  // 100 sent = 40 + 50 received + 10 counted.
  const auto pass = check_accounting(sut, e);
  EXPECT_TRUE(pass.pass) << pass.detail;
  EXPECT_EQ(pass.measured, 0.0);
  // A second instance of the controller (the runner's fault) also received
  // samples: it is not in the chain.
  auto second = status("controller", 1.0, "FAULT", false, "", 300, 3);
  second.samples_in = 60;
  sut.statuses.push_back(second);
  ProcessEnd second_process{"controller (second instance)", "controller", 300};
  second_process.second_instance = true;
  sut.processes.push_back(second_process);
  EXPECT_TRUE(check_accounting(sut, e).pass) << check_accounting(sut, e).detail;
  sut.statuses[3].samples_in = 47;  // 3 lost without a trace
  const auto fail = check_accounting(sut, e);
  EXPECT_FALSE(fail.pass);
  EXPECT_EQ(fail.measured, 3.0);
  // Within a stated tolerance it passes, and still shows what was unaccounted.
  e.accounting[0].tolerance = 5.0;
  const auto within = check_accounting(sut, e);
  EXPECT_TRUE(within.pass) << within.detail;
  EXPECT_EQ(within.measured, 3.0) << within.detail;
  EXPECT_EQ(within.bound, 5.0) << within.detail;
  // Of two rules the one nearest its tolerance is shown: 3 of 5 (60 %)
  // before 0 of 2 (a rule stated first, with nothing unaccounted), and a
  // rule of tolerance 0 with anything unaccounted before any other.
  auto two = e;
  two.accounting.insert(two.accounting.begin(), {parse_counter("sensor-bridge.samples_out"),
                                                 parse_counter("sensor-bridge.samples_out"), {}, 2.0});
  const auto nearest = check_accounting(sut, two);
  EXPECT_TRUE(nearest.pass) << nearest.detail;
  EXPECT_EQ(nearest.measured, 3.0) << nearest.detail;
  EXPECT_EQ(nearest.bound, 5.0) << nearest.detail;
  e.accounting[0].tolerance = 0.0;
  // A counter never reported is a failure, not a zero.
  sut.statuses[0].detail = "source=simulated";
  EXPECT_FALSE(check_accounting(sut, e).pass);
  // The recorder's count of EPL periods without a sample (T = 0.01): samples
  // at 0, 0.03 (2 missing), 0.04, 0.061 (1: a late one rounds to 2 periods),
  // 0.07, then a restarted writer from 1 at 0.5 (no gap), 0.51.
  Record seen;
  seen.period_s = kT;
  const std::vector<std::pair<std::uint64_t, double>> samples{{1, 0.0},  {2, 0.03}, {3, 0.04}, {4, 0.061},
                                                              {5, 0.07}, {1, 0.5},  {2, 0.51}};
  for (const auto& [seq, t] : samples) seen.epl.push_back({t, t, seq, {}});
  EXPECT_EQ(counter_value(seen, parse_counter("recorder.epl_gaps")), 3);
  EXPECT_THROW(parse_counter("recorder.samples_in"), std::invalid_argument);
  EXPECT_THROW(parse_counter("controller"), std::invalid_argument);
  EXPECT_THROW(parse_counter("controller.samples"), std::invalid_argument);
}

TEST(CampaignCheckers, AccountingTakesAKilledControllersLastHeartbeatAndItsDeadWindowFromTheRecord) {
  // The bridge publishes EPL samples 1..300 at t = seq x T. Controller
  // incarnation 1 (pid 200, killed by the runner at 1.505 s) accepted 1..150
  // (one telemetry and one command each) but last reported at 1.305 s:
  // samples_in = samples_out = 130. Its restart (incarnation 2, pid 201)
  // accepted 201..300 and reported 100. Samples 151..200 (50) came while no
  // controller ran. By hand: 300 = 130 + 20 (telemetry after 1.305 s) + 100 + 50.
  auto e = expectations();
  e.accounting.push_back({parse_counter("sensor-bridge.samples_out"), parse_counter("controller.samples_in"),
                          {parse_counter("recorder.epl_unheard")}, 0.0});
  e.accounting.push_back({parse_counter("controller.samples_out"), parse_counter("actuator.samples_in"), {}, 0.0});
  Record sut;
  sut.period_s = kT;
  for (std::uint64_t seq = 1; seq <= 300; ++seq) {
    const double t = static_cast<double>(seq) * kT;
    sut.epl.push_back({t + 0.001, t, seq, {}, 9});
    const std::uint64_t inc = seq <= 150 ? 1 : (seq > 200 ? 2 : 0);
    if (inc == 0) continue;
    sut.telemetry.push_back({t + 0.002, t, seq, inc, "CLOSED_LOOP", {0.0, 0.0}});
    sut.commands.push_back({t + 0.002, t, seq, seq, inc, {0.0, 0.0}});
  }
  auto bridge = status("sensor-bridge", 3.0, "ENABLED", false, "", 100, 9);
  bridge.samples_out = 300;
  auto c1 = status("controller", 1.305, "ENABLED", false, "", 200, 1);
  c1.samples_in = c1.samples_out = 130;
  auto c2 = status("controller", 3.0, "ENABLED", false, "", 201, 2);
  c2.samples_in = c2.samples_out = 100;
  auto actuator = status("actuator", 3.0, "ENABLED", false, "", 300, 5);
  actuator.samples_in = 250;
  sut.statuses = {bridge, c1, c2, actuator};
  // Not marked killed: the stale heartbeat is 20 unaccounted in each equation.
  EXPECT_EQ(counter_value(sut, parse_counter("recorder.epl_unheard")), 50);
  auto stale = check_accounting(sut, e);
  EXPECT_FALSE(stale.pass);
  EXPECT_EQ(stale.measured, 20.0) << stale.detail;
  ProcessEnd killed{"controller", "controller", 200};
  killed.killed_by_fault = true;
  sut.processes.push_back(killed);
  const auto pass = check_accounting(sut, e);
  EXPECT_TRUE(pass.pass) << pass.detail;
  EXPECT_EQ(pass.measured, 0.0) << pass.detail;
  // Without the dead window the equation misses exactly its 50 samples.
  auto no_window = e;
  no_window.accounting[0].counted.clear();
  EXPECT_EQ(check_accounting(sut, no_window).measured, 50.0);
  // A restarted EPL writer between the two incarnations (its sequence from
  // 1): the dead window is counted from the recorded samples' times.
  for (auto& t : sut.telemetry) {
    if (t.incarnation == 2) t.epl_sequence -= 200;
  }
  EXPECT_EQ(counter_value(sut, parse_counter("recorder.epl_unheard")), 50);
  EXPECT_THROW(parse_counter("recorder.epl_heard"), std::invalid_argument);
}

TEST(CampaignCheckers, AccountingCountsTheCommandsSentWhileNoActuatorRan) {
  // The controller (one incarnation, pid 200) sends commands 1..300 at
  // t = seq x T, recorded 2 ms later; it reports samples_out = 300. Actuator
  // incarnation 5 (pid 300, killed by the runner at 1.505 s) applied 1..150
  // (a state each) but last reported at 1.305 s: samples_in = 130. Its
  // restart (incarnation 6, pid 301) heard 201..300 but ignored 201..220
  // while it listened before enabling (no state for them): its first status
  // counting commands, at 2.505 s, says samples_in = 50 (201..250, the last
  // received by the recorder at 2.502 s), its last 100. Commands 151..200
  // (50) went to no actuator. By hand: 300 = 130 + 20 (applied after 1.305 s:
  // command_sequence 150 - 130) + 100 + 50.
  auto e = expectations();
  e.accounting.push_back({parse_counter("controller.samples_out"), parse_counter("actuator.samples_in"),
                          {parse_counter("recorder.command_unheard")}, 0.0});
  Record sut;
  sut.period_s = kT;
  for (std::uint64_t seq = 1; seq <= 300; ++seq) {
    const double t = static_cast<double>(seq) * kT;
    sut.commands.push_back({t + 0.002, t, seq, seq, 1, {0.0}});
    if (seq <= 150) sut.states.push_back({t + 0.003, t + 0.002, seq, 5, {0.0}, {0.0}, false});
    if (seq > 220) sut.states.push_back({t + 0.003, t + 0.002, seq, 6, {0.0}, {0.0}, false});
  }
  auto controller = status("controller", 3.05, "ENABLED", false, "", 200, 1);
  controller.samples_out = 300;
  auto a1 = status("actuator", 1.305, "ENABLED", false, "", 300, 5);
  a1.samples_in = 130;
  auto listening = status("actuator", 2.0, "STANDBY", false, "", 301, 6);  // before any command: not the first heard
  auto a2_first = status("actuator", 2.505, "STANDBY", false, "", 301, 6);
  a2_first.samples_in = 50;
  auto a2 = status("actuator", 3.05, "ENABLED", false, "", 301, 6);
  a2.samples_in = 100;
  sut.statuses = {controller, a1, listening, a2_first, a2};
  EXPECT_EQ(counter_value(sut, parse_counter("recorder.command_unheard")), 50);
  // Not marked killed: its stale heartbeat leaves the 20 commands it applied after it unaccounted.
  const auto stale = check_accounting(sut, e);
  EXPECT_FALSE(stale.pass);
  EXPECT_EQ(stale.measured, 20.0) << stale.detail;
  ProcessEnd killed{"actuator", "actuator", 300};
  killed.killed_by_fault = true;
  sut.processes.push_back(killed);
  const auto pass = check_accounting(sut, e);
  EXPECT_TRUE(pass.pass) << pass.detail;
  EXPECT_EQ(pass.measured, 0.0) << pass.detail;
  // Without the dead window the equation misses exactly its 50 commands.
  auto no_window = e;
  no_window.accounting[0].counted.clear();
  EXPECT_EQ(check_accounting(sut, no_window).measured, 50.0);
  // Counting the dead window from the restart's first state instead (221)
  // would count the 20 it ignored twice: the status says when it began hearing.
  sut.statuses[3].samples_in = 70;  // had it heard 181..250, 20 of the window were not unheard
  EXPECT_EQ(counter_value(sut, parse_counter("recorder.command_unheard")), 30);
  EXPECT_NO_THROW(parse_counter("recorder.command_unheard"));
}

TEST(CampaignCheckers, HonestyFailsOnAnOkStatusWhileTheFaultLasts) {
  auto e = expectations();
  e.honesty.push_back({"controller", "input_late=1|holding=1"});
  Record sut;
  sut.faults.push_back({"sensor-silent", "sensor-bridge", 1.0, 2.0, false});
  sut.statuses = {status("controller", 0.5, "ENABLED", false, "holding=0"),
                  status("controller", 1.05, "ENABLED", false, "holding=0"),  // within the grace: not judged
                  status("controller", 1.2, "ENABLED", true, "holding=1"),
                  status("controller", 1.6, "ENABLED", true, "holding=1")};
  const auto pass = check_honesty(sut, e);
  EXPECT_TRUE(pass.pass) << pass.detail;
  EXPECT_EQ(pass.measured, 0.0);
  sut.statuses.push_back(status("controller", 1.8, "ENABLED", false, "holding=0"));  // "ok" while blind
  const auto fail = check_honesty(sut, e);
  EXPECT_FALSE(fail.pass);
  EXPECT_EQ(fail.measured, 1.0);
  // No status at all in the window cannot be called honest.
  Record silent;
  silent.faults = sut.faults;
  silent.statuses = {status("controller", 0.5, "ENABLED", false)};
  EXPECT_FALSE(check_honesty(silent, e).pass);
}

TEST(CampaignCheckers, EndStateFailsOnACrashAndOnAnUnexpectedFault) {
  auto e = expectations();
  Record sut;
  sut.statuses = {status("controller", 1.0, "ENABLED", false, "", 100), status("controller", 2.0, "SHUTDOWN", false, "", 100),
                  status("controller", 1.5, "FAULT", false, "", 101), status("actuator", 1.0, "ENABLED", false, "", 102)};
  ProcessEnd controller{"controller", "controller", 100};
  controller.exit_code = 0;
  ProcessEnd second{"controller (second instance)", "controller", 101};
  second.second_instance = true;
  second.exit_code = 3;
  ProcessEnd actuator{"actuator", "actuator", 102};
  actuator.exit_code = 0;
  ProcessEnd player{"scenario-player", "scenario-player", 103};
  player.ends_by_itself = true;
  player.exited = true;
  player.exit_code = 0;
  ProcessEnd emulator{"correlator-emulator", "correlator-emulator", 104};  // no status: judged by its end
  emulator.reports_status = false;
  emulator.exit_code = 0;
  sut.processes = {controller, second, actuator, player, emulator};
  const auto pass = check_end_state(sut, e);
  EXPECT_TRUE(pass.pass) << pass.detail;
  // The actuator crashed (exited by itself with 1) and the controller ended in FAULT.
  sut.processes[2].exited = true;
  sut.processes[2].exit_code = 1;
  sut.statuses[0].state = "FAULT";
  const auto fail = check_end_state(sut, e);
  EXPECT_FALSE(fail.pass);
  EXPECT_EQ(fail.measured, 2.0);
  EXPECT_NE(fail.detail.find("actuator exited by itself with code 1"), std::string::npos) << fail.detail;
  // ... unless the expectation allows the controller's FAULT.
  e.end_states.push_back({"controller", {"ENABLED", "FAULT"}});
  EXPECT_EQ(check_end_state(sut, e).measured, 1.0);
}

TEST(CampaignRecord, ReadsMaoRecordsCsvsOntoTheScenarioClock) {
  const auto dir = std::filesystem::temp_directory_path() / "mao_campaign_record_test";
  std::filesystem::create_directories(dir);
  {
    std::ofstream d(dir / "mao_disturbance.csv");
    d << "receive_time_ns,telescope_id,sequence_number,source_time_ns,scenario_time_s,radiator_count,w_m1\n"
      << "1,nobeyama45m,1,5000000000,0,1,0\n"  // the lead-in: not used
      << "1,nobeyama45m,2,6000000000,1,1,0\n"
      << "1,nobeyama45m,3,7000000000,2,1,0\n";
    std::ofstream c(dir / "mao_command.csv");
    c << "receive_time_ns,telescope_id,sequence_number,source_time_ns,epl_sequence,axis_count,u_m1,u_m2,"
         "u_tilde_m1,u_tilde_m2,saturated1,saturated2,writer_incarnation\n"
      << "6501000000,nobeyama45m,4,6500000000,9,2,0.25,-1e-3,0.25,-1e-3,0,0,77\n"
      << "6501000000,other,4,6500000000,9,2,9,9,9,9,0,0,77\n";
    std::ofstream s(dir / "mao_status.csv");
    s << "receive_time_ns,telescope_id,service,sequence_number,source_time_ns,state,reason,input_late,"
         "deadline_misses,samples_in,samples_out,rejected,detail,host,pid,writer_incarnation\n"
      << "7000000000,nobeyama45m,controller,3,7000000000,ENABLED,\"late, very\",1,2,30,20,1,"
         "\"hold=\"\"x\"\" lost=3\",h,4242,5\n";
  }
  double offset = 0;
  const auto sut = read_record(dir, "nobeyama45m", offset);
  EXPECT_DOUBLE_EQ(offset, 5e9);
  ASSERT_EQ(sut.commands.size(), 1u);
  EXPECT_DOUBLE_EQ(sut.commands[0].t_src, 1.5);
  EXPECT_DOUBLE_EQ(sut.commands[0].t_rx, 1.501);
  EXPECT_EQ(sut.commands[0].u, (std::vector<double>{0.25, -1e-3}));
  EXPECT_EQ(sut.commands[0].incarnation, 77u);
  ASSERT_EQ(sut.statuses.size(), 1u);
  EXPECT_EQ(sut.statuses[0].reason, "late, very");
  EXPECT_EQ(sut.statuses[0].detail, "hold=\"x\" lost=3");
  EXPECT_EQ(sut.statuses[0].pid, 4242);
  EXPECT_EQ(detail_counter(sut.statuses[0].detail, "lost"), 3);
  EXPECT_EQ(detail_counter("epl_refused=4(future=1,old=3)", "old"), 3);
  EXPECT_EQ(detail_counter("xlost=4", "lost"), -1);
  std::filesystem::remove(dir / "mao_disturbance.csv");
  EXPECT_THROW(read_record(dir, "nobeyama45m", offset), std::runtime_error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace mao::campaign
