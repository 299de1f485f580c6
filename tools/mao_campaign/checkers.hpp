#pragma once
// The invariants a fault campaign judges, each a pure function of a whole
// Record (campaign_record.hpp) and the scenario's expectations: no DDS, no
// processes, no clock. Each returns a Verdict with the measured value and
// the bound it was held to, so the report says by how much a rule held or
// failed. A checker with nothing to judge (no fault of its kind, no bound
// stated) says so (applicable = false) instead of passing.
//
// The rules (README, "Fault campaigns"):
//   limits      the actuator's target never beyond travel, and between two
//               states dt apart it moves at most step_max + slew x dt per axis
//               (CommandLimiter's promise, judged on the published states)
//   freshness   every command is received within the EPL deadline + clock
//               skew of the EPL sample it was computed from
//   hold        while a fault blinds the loop, the component named holds
//               within its bound of the onset: the controller sends no
//               command received later than onset + bound until the fault
//               ends; the actuator publishes holding states from onset +
//               bound until the fault ends
//   jump        |du - du_sim| between consecutive commands across every hold /
//               resume (a gap over the EPL deadline), restart (a new controller
//               incarnation) and feed-set change (the valid flags of their EPL
//               samples differ) stays within the bound; du_sim is the batch
//               simulator's change over the same interval (a loop resuming in
//               a transient moves as the reference does; 0 without a reference);
//               events from the first fault's onset on (before it a hold is
//               the host's, not the fault's)
//   recovery    after each fault ends, u (commands, on their EPL time) is back
//               within tolerance of the batch simulator's u within the stated
//               time, and stays there until the next fault or the end
//   accounting  for each stated equation: sent = received + sum(counted),
//               within the tolerance, from each component's last status per
//               incarnation (summed over incarnations; a second instance of a
//               role is not in the chain; recorder.epl_gaps counts the EPL
//               periods without a sample). A process killed by kill -9 last
//               reported up to one heartbeat before: what it did after that
//               status is taken from the record (its telemetry, commands or
//               EPL samples stamped after it; a killed actuator's commands
//               applied, from its states); recorder.epl_unheard counts
//               the EPL samples published while no controller ran,
//               recorder.command_unheard the commands while no actuator ran
//   honesty     every status of each named component received in [onset +
//               grace, end) matches its pattern ("says what is wrong")
//   end_state   every process ended as expected: none exited or died by
//               itself (a crash), the runner's kill -9 excepted; the last
//               status of each process (by pid) is in its allowed states

#include <map>
#include <regex>
#include <string>
#include <vector>

#include "campaign_record.hpp"

namespace mao::campaign {

struct Verdict {
  std::string invariant;
  bool applicable = true;
  bool pass = false;
  double measured = 0.0;  // NaN where the value is text only
  double bound = 0.0;
  std::string measured_text, bound_text;  // for the table, with units
  std::string detail;                     // where, what: for a failure, the worst case
};

// The actuator's limits per axis, metres (+inf: none).
struct AxisLimits {
  std::vector<double> travel_m, step_max_m, slew_m_per_s;
};

// A counter: "component.samples_out" (samples_in, samples_out, rejected,
// deadline_misses), "component.detail.KEY" (a key=N in the status detail),
// or "recorder.epl_gaps": the sample periods T of the EPL stream for which
// the recorder saw no sample (between consecutive samples of one writer:
// round(dt / T) - 1; a sequence that does not increase starts anew), or
// "recorder.epl_unheard": the EPL samples published while no controller
// incarnation ran, between a killed incarnation's last telemetry and the
// next one's first (by EPL sequence; by the recorded samples' times when
// the sequence does not increase across the two), or
// "recorder.command_unheard": the commands published while no actuator
// incarnation ran, between a killed incarnation's last state (its
// command_sequence: the last command it applied) and the next one's first
// command heard (from its first status counting commands: samples_in = n at
// t is the last n commands the recorder received up to t).
//
// For an incarnation the runner killed (ProcessEnd::killed_by_fault, by pid)
// the last status is up to a heartbeat old; the record adds what it did
// after it: controller.samples_in + its telemetry (one per sample accepted),
// controller.samples_out + its commands, sensor-bridge.samples_out + its EPL
// samples, each stamped after that status, actuator.samples_in + the
// commands it applied after it (its states' command_sequence then and last).
struct CounterRef {
  std::string component, field;
  std::string text() const { return component + "." + field; }
};
// Throws std::invalid_argument naming `text` when it is not of that form.
CounterRef parse_counter(const std::string& text);

struct AccountingRule {
  CounterRef sent, received;
  std::vector<CounterRef> counted;
  double tolerance = 0.0;  // samples
};

struct HonestyRule {
  std::string component;
  std::string pattern;  // ECMAScript regex over StatusSample::text()
};

struct EndStateRule {
  std::string label;  // a ProcessEnd label, or a component for all its processes
  std::vector<std::string> allowed;
};

struct Expectations {
  double period_s = 0.0;                // T
  double epl_deadline_s = 0.0;          // the controller's (1.5 T by default)
  double max_clock_skew_s = 0.05;
  double delivery_allowance_s = 0.0;    // added to time bounds measured at the recorder
  std::string holds;                    // "", "controller" or "actuator"
  double hold_bound_s = 0.0;            // controller 1.5 T, actuator 2 T by default
  double jump_max_m = -1.0;             // < 0: not judged
  double recovery_time_s = -1.0;        // < 0: not judged
  double recovery_tolerance_m = 0.0;
  double honesty_grace_s = 0.0;
  std::vector<AccountingRule> accounting;
  std::vector<HonestyRule> honesty;
  std::vector<EndStateRule> end_states;  // not named: ENABLED (a second instance: FAULT)
};

Verdict check_limits(const Record& r, const AxisLimits& limits);
Verdict check_freshness(const Record& r, const Expectations& e);
Verdict check_hold(const Record& r, const Expectations& e);
Verdict check_jump(const Record& r, const Expectations& e);
// Also returns the recovery time per fault (NaN: never back) in `times`.
Verdict check_recovery(const Record& r, const Expectations& e, std::vector<double>* times = nullptr);
Verdict check_accounting(const Record& r, const Expectations& e);
Verdict check_honesty(const Record& r, const Expectations& e);
Verdict check_end_state(const Record& r, const Expectations& e);

// Every checker in the order above.
std::vector<Verdict> check_all(const Record& r, const AxisLimits& limits, const Expectations& e,
                               std::vector<double>* recovery_times = nullptr);

// The counter's value summed over the component's incarnations (each one's
// last status), second instances (ProcessEnd::second_instance) left out; -1
// when the component never reported or the key is absent.
long long counter_value(const Record& r, const CounterRef& ref);

}  // namespace mao::campaign
