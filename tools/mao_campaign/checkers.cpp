#include "checkers.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace mao::campaign {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string num(double v, int digits = 4) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

Verdict not_applicable(const std::string& invariant, const std::string& why) {
  Verdict v;
  v.invariant = invariant;
  v.applicable = false;
  v.pass = true;
  v.measured = kNaN;
  v.bound = kNaN;
  v.measured_text = "-";
  v.bound_text = "-";
  v.detail = why;
  return v;
}

Verdict judged(const std::string& invariant, double measured, double bound, const std::string& unit, bool pass,
               std::string detail) {
  Verdict v;
  v.invariant = invariant;
  v.pass = pass;
  v.measured = measured;
  v.bound = bound;
  v.measured_text = num(measured) + unit;
  v.bound_text = num(bound) + unit;
  v.detail = std::move(detail);
  return v;
}

double interpolate_sim(const std::vector<SimPoint>& sim, double t, std::size_t axis) {
  if (sim.empty()) return kNaN;
  if (t <= sim.front().t) return sim.front().u[axis];
  if (t >= sim.back().t) return sim.back().u[axis];
  const auto it = std::lower_bound(sim.begin(), sim.end(), t, [](const SimPoint& p, double x) { return p.t < x; });
  const auto& b = *it;
  const auto& a = *(it - 1);
  const double s = b.t > a.t ? (t - a.t) / (b.t - a.t) : 0.0;
  return a.u[axis] + s * (b.u[axis] - a.u[axis]);
}

std::vector<const CommandSample*> commands_by_arrival(const Record& r) {
  std::vector<const CommandSample*> c;
  for (const auto& s : r.commands) c.push_back(&s);
  std::stable_sort(c.begin(), c.end(), [](auto* a, auto* b) { return a->t_rx < b->t_rx; });
  return c;
}

}  // namespace

CounterRef parse_counter(const std::string& text) {
  const auto dot = text.find('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 >= text.size()) {
    throw std::invalid_argument("counter '" + text +
                                "': expected component.field (samples_in, samples_out, rejected, deadline_misses, "
                                "or detail.KEY)");
  }
  CounterRef c{text.substr(0, dot), text.substr(dot + 1)};
  if (c.component == "recorder") {
    if (c.field != "epl_gaps" && c.field != "epl_unheard" && c.field != "command_unheard") {
      throw std::invalid_argument("counter '" + text +
                                  "': the recorder counts only epl_gaps, epl_unheard and command_unheard");
    }
    return c;
  }
  static const std::set<std::string> plain{"samples_in", "samples_out", "rejected", "deadline_misses"};
  const bool detail = c.field.rfind("detail.", 0) == 0 && c.field.size() > 7;
  if (plain.count(c.field) == 0 && !detail) {
    throw std::invalid_argument("counter '" + text + "': unknown field '" + c.field +
                                "' (known: samples_in, samples_out, rejected, deadline_misses, detail.KEY)");
  }
  return c;
}

namespace {

// The EPL samples published while no controller ran: between each
// controller incarnation's last telemetry and the next incarnation's first,
// where the earlier one was killed (it ended before the later one began).
long long epl_unheard(const Record& r) {
  struct Span {
    const TelemetrySample *first = nullptr, *last = nullptr;
  };
  std::unordered_map<std::uint64_t, Span> spans;
  for (const auto& t : r.telemetry) {
    auto& s = spans[t.incarnation];
    if (s.first == nullptr || t.t_src < s.first->t_src) s.first = &t;
    if (s.last == nullptr || t.t_src > s.last->t_src) s.last = &t;
  }
  std::vector<Span> order;
  for (const auto& [inc, s] : spans) order.push_back(s);
  std::sort(order.begin(), order.end(), [](const Span& a, const Span& b) { return a.first->t_src < b.first->t_src; });
  long long unheard = 0;
  for (std::size_t k = 1; k < order.size(); ++k) {
    const auto* before = order[k - 1].last;
    const auto* after = order[k].first;
    if (after->t_src <= before->t_src) continue;  // overlapping (a second instance): no dead window
    if (after->epl_sequence > before->epl_sequence) {
      unheard += static_cast<long long>(after->epl_sequence - before->epl_sequence - 1);
    } else {  // a new EPL writer in between: count what the recorder saw
      for (const auto& e : r.epl) unheard += e.t_src > before->t_src && e.t_src < after->t_src ? 1 : 0;
    }
  }
  return unheard;
}

// The commands published while no actuator ran: between each actuator
// incarnation's last state and the next incarnation's first command heard,
// where the earlier one ended (its last state) before the later one began.
// The killed one's last command is its last state's command_sequence (it
// publishes a state per command applied); the restart's first heard is found
// from its first status that counts commands: samples_in = n at t means it
// heard the last n commands the recorder received up to t (commands it
// ignored while not yet enabled included, which no state shows).
long long command_unheard(const Record& r) {
  struct Span {
    const StateSample *first = nullptr, *last = nullptr;
    std::uint64_t incarnation = 0;
  };
  std::unordered_map<std::uint64_t, Span> spans;
  for (const auto& st : r.states) {
    auto& s = spans[st.incarnation];
    s.incarnation = st.incarnation;
    if (s.first == nullptr || st.t_src < s.first->t_src) s.first = &st;
    if (s.last == nullptr || st.t_src > s.last->t_src) s.last = &st;
  }
  std::vector<Span> order;
  for (const auto& [inc, s] : spans) order.push_back(s);
  std::sort(order.begin(), order.end(), [](const Span& a, const Span& b) { return a.first->t_src < b.first->t_src; });
  const auto commands = commands_by_arrival(r);
  long long unheard = 0;
  for (std::size_t k = 1; k < order.size(); ++k) {
    const StateSample* before = order[k - 1].last;
    if (order[k].first->t_src <= before->t_src) continue;  // overlapping (a second instance): no dead window
    // The killed one's last command, in arrival order (the last with its sequence up to its last state).
    long long killed_at = -1;
    for (std::size_t i = 0; i < commands.size(); ++i) {
      if (commands[i]->t_rx > before->t_rx + 1.0) break;
      if (commands[i]->sequence == before->command_sequence) killed_at = static_cast<long long>(i);
    }
    if (killed_at < 0) {  // not recorded: the commands received up to its last state
      for (const auto* c : commands) killed_at += c->t_rx <= before->t_rx ? 1 : 0;
    }
    // The restart's first command heard.
    const StatusSample* heard = nullptr;
    for (const auto& s : r.statuses) {
      if (s.component != "actuator" || s.incarnation != order[k].incarnation || s.samples_in == 0) continue;
      if (heard == nullptr || s.t_src < heard->t_src) heard = &s;
    }
    long long first_heard = static_cast<long long>(commands.size());
    if (heard != nullptr) {
      long long up_to = 0;
      for (const auto* c : commands) up_to += c->t_rx <= heard->t_src ? 1 : 0;
      first_heard = std::max(0LL, up_to - static_cast<long long>(heard->samples_in));
    }
    unheard += std::max(0LL, first_heard - killed_at - 1);
  }
  return unheard;
}

// What a killed incarnation did after its last status (t_status, scenario
// time of its stamp), from the record: see counter_value.
long long after_last_status(const Record& r, const CounterRef& ref, std::uint64_t incarnation, double t_status) {
  long long n = 0;
  if (ref.component == "controller" && ref.field == "samples_in") {
    for (const auto& t : r.telemetry) n += t.incarnation == incarnation && t.t_src > t_status ? 1 : 0;
  } else if (ref.component == "controller" && ref.field == "samples_out") {
    for (const auto& c : r.commands) n += c.incarnation == incarnation && c.t_src > t_status ? 1 : 0;
  } else if (ref.component == "actuator" && ref.field == "samples_in") {
    // The commands it applied after the status: its states' command
    // sequence then and at its end (one state per command applied).
    std::uint64_t at_status = 0, at_end = 0;
    for (const auto& st : r.states) {
      if (st.incarnation != incarnation) continue;
      at_end = std::max(at_end, st.command_sequence);
      if (st.t_src <= t_status) at_status = std::max(at_status, st.command_sequence);
    }
    if (at_status > 0 && at_end > at_status) n = static_cast<long long>(at_end - at_status);
  } else if (ref.component == "sensor-bridge" && ref.field == "samples_out") {
    // Its samples after the status: by writer incarnation where recorded,
    // else those up to the next sequence reset (the restart's first sample).
    std::vector<const EplSample*> after;
    for (const auto& e : r.epl) {
      if (e.t_src > t_status && (e.incarnation == 0 || e.incarnation == incarnation)) after.push_back(&e);
    }
    std::stable_sort(after.begin(), after.end(), [](auto* a, auto* b) { return a->t_src < b->t_src; });
    for (std::size_t k = 0; k < after.size(); ++k) {
      if (k > 0 && after[k]->incarnation == 0 && after[k]->sequence <= after[k - 1]->sequence) break;
      ++n;
    }
  }
  return n;
}

}  // namespace

long long counter_value(const Record& r, const CounterRef& ref) {
  if (ref.component == "recorder" && ref.field == "epl_unheard") return epl_unheard(r);
  if (ref.component == "recorder" && ref.field == "command_unheard") return command_unheard(r);
  if (ref.component == "recorder") {
    // epl_gaps: sample periods of the EPL stream the recorder saw no sample
    // for, within one writer (a sequence that does not increase starts anew).
    std::vector<const EplSample*> epl;
    for (const auto& s : r.epl) epl.push_back(&s);
    std::stable_sort(epl.begin(), epl.end(), [](auto* a, auto* b) { return a->t_rx < b->t_rx; });
    if (!(r.period_s > 0.0)) return -1;
    long long gaps = 0;
    for (std::size_t k = 1; k < epl.size(); ++k) {
      if (epl[k]->sequence <= epl[k - 1]->sequence) continue;
      gaps += std::max(0LL, std::llround((epl[k]->t_src - epl[k - 1]->t_src) / r.period_s) - 1);
    }
    return gaps;
  }
  // A second instance of a role (the runner's fault) receives the same
  // samples as the first: it is not part of the chain being accounted.
  std::set<std::int64_t> second_instances, killed;
  for (const auto& p : r.processes) {
    if (p.second_instance) second_instances.insert(p.pid);
    if (p.killed_by_fault) killed.insert(p.pid);
  }
  // The last status of each incarnation (the greatest receive time).
  std::unordered_map<std::uint64_t, const StatusSample*> last;
  for (const auto& s : r.statuses) {
    if (s.component != ref.component || second_instances.count(s.pid) != 0) continue;
    auto& slot = last[s.incarnation];
    if (slot == nullptr || s.t_rx >= slot->t_rx) slot = &s;
  }
  if (last.empty()) return -1;
  long long sum = 0;
  for (const auto& [inc, s] : last) {
    long long v = -1;
    if (ref.field == "samples_in") v = static_cast<long long>(s->samples_in);
    else if (ref.field == "samples_out") v = static_cast<long long>(s->samples_out);
    else if (ref.field == "rejected") v = static_cast<long long>(s->rejected);
    else if (ref.field == "deadline_misses") v = static_cast<long long>(s->deadline_misses);
    else v = detail_counter(s->detail, ref.field.substr(7));
    if (v < 0) {
      // An incarnation that never had the key counts 0 only if another has it.
      continue;
    }
    if (killed.count(s->pid) != 0) v += after_last_status(r, ref, inc, s->t_src);
    sum += v;
  }
  // The key must appear in at least one incarnation's last status.
  if (ref.field.rfind("detail.", 0) == 0) {
    bool seen = false;
    for (const auto& [inc, s] : last) seen |= detail_counter(s->detail, ref.field.substr(7)) >= 0;
    if (!seen) return -1;
  }
  return sum;
}

Verdict check_limits(const Record& r, const AxisLimits& limits) {
  if (r.states.empty()) {
    return judged("limits", kNaN, 1.0, "", false, "no actuator state recorded: the limits cannot be judged");
  }
  std::vector<const StateSample*> states;
  for (const auto& s : r.states) states.push_back(&s);
  std::stable_sort(states.begin(), states.end(), [](auto* a, auto* b) { return a->t_src < b->t_src; });
  double worst = 0.0;
  std::string where = "every target within its limits";
  const StateSample* previous = nullptr;
  for (const auto* s : states) {
    for (std::size_t i = 0; i < s->target.size() && i < limits.travel_m.size(); ++i) {
      const double x = s->target[i];
      if (!std::isfinite(x)) continue;  // unknown target (COSMOS offsets unknown): nothing moved
      const double use = std::abs(x) / limits.travel_m[i];
      if (use > worst) {
        worst = use;
        where = "axis " + std::to_string(i + 1) + " target " + num(x) + " m at t = " + num(s->t_src) +
                " s, travel " + num(limits.travel_m[i]) + " m";
      }
      if (previous == nullptr || previous->incarnation != s->incarnation || i >= previous->target.size()) continue;
      const double before = previous->target[i];
      if (!std::isfinite(before)) continue;
      const double dt = std::max(0.0, s->t_src - previous->t_src);
      const double allowed = limits.step_max_m[i] + limits.slew_m_per_s[i] * dt;
      if (!std::isfinite(allowed)) continue;
      const double step_use = std::abs(x - before) / allowed;
      if (step_use > worst) {
        worst = step_use;
        where = "axis " + std::to_string(i + 1) + " moved " + num(x - before) + " m in " + num(dt) +
                " s at t = " + num(s->t_src) + " s, allowed step_max + slew x dt = " + num(allowed) + " m";
      }
    }
    previous = s;
  }
  Verdict v = judged("limits", worst, 1.0, "", worst <= 1.0 + 1e-9, where);
  v.measured_text = num(worst, 3) + " of a limit";
  v.bound_text = "1";
  return v;
}

Verdict check_freshness(const Record& r, const Expectations& e) {
  const double bound = e.epl_deadline_s + e.max_clock_skew_s + e.delivery_allowance_s;
  if (r.commands.empty()) return judged("freshness", kNaN, bound, " s", false, "no command recorded");
  double worst = -std::numeric_limits<double>::infinity();
  const CommandSample* at = nullptr;
  for (const auto& c : r.commands) {
    const double age = c.t_rx - c.t_src;
    if (age > worst) {
      worst = age;
      at = &c;
    }
  }
  return judged("freshness", worst, bound, " s", worst <= bound,
                "oldest: command " + std::to_string(at->sequence) + " received at t = " + num(at->t_rx) +
                    " s from the EPL sample of t = " + num(at->t_src) + " s");
}

Verdict check_hold(const Record& r, const Expectations& e) {
  if (e.holds.empty()) return not_applicable("hold", "the expectation names no component that must hold");
  const double bound = e.hold_bound_s + e.delivery_allowance_s;
  if (r.faults.empty()) return judged("hold", kNaN, bound, " s", false, "no fault window to hold in");
  double worst = 0.0;
  std::string where = "held within the bound in every fault window";
  bool ok = true;
  for (const auto& f : r.faults) {
    double latest = 0.0;  // onset -> the last sign of not holding in the window
    if (e.holds == "controller") {
      for (const auto& c : r.commands) {
        if (c.t_rx >= f.start_s && c.t_rx < f.end_s) latest = std::max(latest, c.t_rx - f.start_s);
      }
    } else {
      bool any = false;
      for (const auto& s : r.states) {
        if (s.t_rx < f.start_s || s.t_rx >= f.end_s) continue;
        any = true;
        if (!s.holding) latest = std::max(latest, s.t_rx - f.start_s);
      }
      if (!any) {
        ok = false;
        where = "no actuator state in the fault window " + f.kind + " [" + num(f.start_s) + ", " + num(f.end_s) + ") s";
        worst = kNaN;
        continue;
      }
    }
    if (!(latest <= worst) && !std::isnan(worst)) {
      worst = latest;
      where = e.holds + (e.holds == "controller" ? " sent its last command " : " last moved ") + num(latest) +
              " s after the onset of " + f.kind + " (" + f.target + ") at t = " + num(f.start_s) + " s";
    }
  }
  ok = ok && worst <= bound;
  return judged("hold", worst, bound, " s", ok, where);
}

Verdict check_jump(const Record& r, const Expectations& e) {
  if (e.jump_max_m < 0.0) return not_applicable("jump", "no jump bound stated");
  std::unordered_map<long long, const EplSample*> epl_at;  // by source time, ns
  for (const auto& s : r.epl) epl_at[std::llround(s.t_src * 1e9)] = &s;
  const auto valid_of = [&](const CommandSample& c) -> const std::vector<bool>* {
    const auto it = epl_at.find(std::llround(c.t_src * 1e9));
    return it == epl_at.end() ? nullptr : &it->second->valid;
  };
  const auto cmds = commands_by_arrival(r);
  // From the first fault's onset on: before it the loop has no fault to ride
  // through (a host-load hold in the start-up transient is not the fault's).
  double from = -std::numeric_limits<double>::infinity();
  if (!r.faults.empty()) {
    from = r.faults.front().start_s;
    for (const auto& f : r.faults) from = std::min(from, f.start_s);
  }
  double worst = 0.0;
  std::size_t events = 0;
  std::string where;
  for (std::size_t k = 1; k < cmds.size(); ++k) {
    const auto& a = *cmds[k - 1];
    const auto& b = *cmds[k];
    if (b.t_src < from) continue;
    std::string why;
    if (a.incarnation != b.incarnation) {
      why = "a new controller incarnation";
    } else if (b.t_src - a.t_src > e.epl_deadline_s) {
      why = "resume after " + num(b.t_src - a.t_src) + " s without commands";
    } else {
      const auto* va = valid_of(a);
      const auto* vb = valid_of(b);
      if (va != nullptr && vb != nullptr && *va != *vb) why = "a feed-set change";
    }
    if (why.empty()) continue;
    ++events;
    // The step beyond the reference's own motion over the same interval: the
    // loop may move (a disturbance step) across a hold; it may not jump.
    double du = 0.0, raw = 0.0;
    for (std::size_t i = 0; i < a.u.size() && i < b.u.size(); ++i) {
      const double reference =
          r.sim.empty() ? 0.0 : interpolate_sim(r.sim, b.t_src, i) - interpolate_sim(r.sim, a.t_src, i);
      du = std::max(du, std::abs(b.u[i] - a.u[i] - reference));
      raw = std::max(raw, std::abs(b.u[i] - a.u[i]));
    }
    if (du >= worst) {
      worst = du;
      where = why + " at t = " + num(b.t_rx) + " s (|du| " + num(raw) + " m, of which the batch simulator moved " +
              num(raw - du) + " m or more)";
    }
  }
  if (events == 0) return not_applicable("jump", "no hold / resume, restart or feed-set change in the record");
  return judged("jump", worst, e.jump_max_m, " m", worst <= e.jump_max_m,
                std::to_string(events) + " events; largest |du - du_sim|: " + where);
}

Verdict check_recovery(const Record& r, const Expectations& e, std::vector<double>* times) {
  if (e.recovery_time_s < 0.0) return not_applicable("recovery", "no recovery time stated");
  if (r.faults.empty()) return judged("recovery", kNaN, e.recovery_time_s, " s", false, "no fault window");
  if (r.sim.empty()) return judged("recovery", kNaN, e.recovery_time_s, " s", false, "no batch simulator run");
  std::vector<const FaultWindow*> faults;
  for (const auto& f : r.faults) faults.push_back(&f);
  std::sort(faults.begin(), faults.end(), [](auto* a, auto* b) { return a->end_s < b->end_s; });
  double worst = 0.0;
  bool ok = true;
  std::string where;
  for (const auto* f : faults) {
    double next = r.duration_s;
    for (const auto& g : r.faults) {
      if (&g != f && g.start_s >= f->end_s && g.start_s < next) next = g.start_s;  // an instant one starts at its end
    }
    // Commands with EPL time in [end, next): the first after which every one
    // stays within tolerance.
    double back_at = kNaN;
    double last_dev = 0.0;
    std::size_t seen = 0;
    std::vector<const CommandSample*> after;
    for (const auto& c : r.commands) {
      if (c.t_src >= f->end_s && c.t_src < next) after.push_back(&c);
    }
    std::sort(after.begin(), after.end(), [](auto* a, auto* b) { return a->t_src < b->t_src; });
    for (const auto* c : after) {
      ++seen;
      double dev = 0.0;
      for (std::size_t i = 0; i < c->u.size(); ++i) dev = std::max(dev, std::abs(c->u[i] - interpolate_sim(r.sim, c->t_src, i)));
      last_dev = dev;
      if (dev > e.recovery_tolerance_m) {
        back_at = kNaN;
      } else if (std::isnan(back_at)) {
        back_at = c->t_src;
      }
    }
    const double t = std::isnan(back_at) ? kNaN : std::max(0.0, back_at - f->end_s);
    if (times != nullptr) times->push_back(t);
    if (seen == 0) {
      ok = false;
      worst = kNaN;
      where = "no command after " + f->kind + " ended at t = " + num(f->end_s) + " s";
      continue;
    }
    if (std::isnan(t)) {
      ok = false;
      worst = kNaN;
      where = "u not back within " + num(e.recovery_tolerance_m) + " m of the batch simulator after " + f->kind +
              " ended at t = " + num(f->end_s) + " s (last deviation " + num(last_dev) + " m)";
      continue;
    }
    if (!std::isnan(worst) && t >= worst) {
      worst = t;
      where = "after " + f->kind + " ended at t = " + num(f->end_s) + " s, within " + num(e.recovery_tolerance_m) +
              " m of the batch simulator from t = " + num(back_at) + " s on";
    }
    ok = ok && t <= e.recovery_time_s;
  }
  return judged("recovery", worst, e.recovery_time_s, " s", ok && !std::isnan(worst), where);
}

Verdict check_accounting(const Record& r, const Expectations& e) {
  if (e.accounting.empty()) return not_applicable("accounting", "no accounting rule stated");
  // The measured value is the rule nearest its tolerance - the largest share
  // of its tolerance used, |diff| / tolerance (a rule of tolerance 0 with
  // anything unaccounted: infinite) - shown with that tolerance, also when
  // every rule passes: 100 of 103 before 0 of 2.
  const auto share = [](double diff, double tolerance) {
    if (tolerance > 0.0) return std::abs(diff) / tolerance;
    return diff == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
  };
  double worst = 0.0, worst_share = -1.0;
  bool ok = true;
  double bound = 0.0;
  std::ostringstream detail;
  for (const auto& rule : e.accounting) {
    const long long sent = counter_value(r, rule.sent);
    const long long received = counter_value(r, rule.received);
    long long counted = 0;
    std::string missing = sent < 0 ? rule.sent.text() : (received < 0 ? rule.received.text() : "");
    std::ostringstream eq;
    eq << rule.sent.text() << " " << sent << " = " << rule.received.text() << " " << received;
    for (const auto& c : rule.counted) {
      const long long v = counter_value(r, c);
      if (v < 0 && missing.empty()) missing = c.text();
      counted += std::max(0LL, v);
      eq << " + " << c.text() << " " << v;
    }
    if (!missing.empty()) {
      ok = false;
      worst = kNaN;
      detail << (detail.tellp() > 0 ? "; " : "") << missing << " never reported";
      continue;
    }
    const double diff = static_cast<double>(sent - received - counted);
    eq << " (unaccounted " << num(diff) << ", tolerance " << num(rule.tolerance) << ")";
    detail << (detail.tellp() > 0 ? "; " : "") << eq.str();
    if (std::abs(diff) > rule.tolerance) ok = false;
    const double used = share(diff, rule.tolerance);
    if (!std::isnan(worst) && used > worst_share) {
      worst = std::abs(diff);
      worst_share = used;
      bound = rule.tolerance;
    }
  }
  Verdict v = judged("accounting", worst, bound, "", ok, detail.str());
  v.measured_text = num(worst) + " unaccounted";
  v.bound_text = num(bound);
  return v;
}

Verdict check_honesty(const Record& r, const Expectations& e) {
  if (e.honesty.empty()) return not_applicable("honesty", "no component named that must say what is wrong");
  if (r.faults.empty()) return judged("honesty", kNaN, 0.0, "", false, "no fault window");
  std::size_t ok_while_blind = 0, judged_count = 0;
  std::string where;
  bool silent = false;
  for (const auto& rule : e.honesty) {
    const std::regex pattern(rule.pattern, std::regex::ECMAScript);
    for (const auto& f : r.faults) {
      std::size_t in_window = 0;
      for (const auto& s : r.statuses) {
        if (s.component != rule.component || s.t_rx < f.start_s + e.honesty_grace_s || s.t_rx >= f.end_s) continue;
        if (s.state == "SHUTDOWN") continue;
        ++in_window;
        ++judged_count;
        if (!std::regex_search(s.text(), pattern)) {
          if (ok_while_blind++ == 0) {
            where = rule.component + " at t = " + num(s.t_rx) + " s during " + f.kind + ": '" + s.text() +
                    "' does not match /" + rule.pattern + "/";
          }
        }
      }
      if (in_window == 0 && f.end_s - f.start_s > e.honesty_grace_s) {
        silent = true;
        if (where.empty()) {
          where = "no status of " + rule.component + " in [" + num(f.start_s + e.honesty_grace_s) + ", " +
                  num(f.end_s) + ") s of " + f.kind;
        }
      }
    }
  }
  Verdict v = judged("honesty", static_cast<double>(ok_while_blind), 0.0, "", ok_while_blind == 0 && !silent,
                     where.empty() ? std::to_string(judged_count) + " statuses in fault windows, each saying what is wrong"
                                   : where);
  v.measured_text = std::to_string(ok_while_blind) + " of " + std::to_string(judged_count) + " 'ok' while faulty";
  v.bound_text = "0";
  return v;
}

Verdict check_end_state(const Record& r, const Expectations& e) {
  if (r.processes.empty()) return judged("end_state", kNaN, 0.0, "", false, "no process recorded");
  std::size_t wrong = 0;
  std::ostringstream detail;
  const auto allowed_for = [&](const ProcessEnd& p) -> std::vector<std::string> {
    for (const auto& rule : e.end_states) {
      if (rule.label == p.label) return rule.allowed;
    }
    for (const auto& rule : e.end_states) {
      if (rule.label == p.component && !p.second_instance) return rule.allowed;
    }
    return {p.second_instance ? "FAULT" : "ENABLED"};
  };
  for (const auto& p : r.processes) {
    if (p.killed_by_fault) continue;  // the runner's kill -9; its restart is judged
    std::string problem;
    if (p.exited && !(p.ends_by_itself && p.exit_code == 0)) {
      problem = p.exit_code >= 0 ? "exited by itself with code " + std::to_string(p.exit_code)
                                 : "died of signal " + std::to_string(p.signal);
    } else if (!p.exited && p.signal != 0) {
      problem = "did not stop on SIGTERM (killed, signal " + std::to_string(p.signal) + ")";
    }
    if (problem.empty() && !p.ends_by_itself && p.reports_status) {
      const StatusSample* last = nullptr;
      for (const auto& s : r.statuses) {
        if (s.pid != p.pid || s.component != p.component || s.state == "SHUTDOWN") continue;
        if (last == nullptr || s.t_rx >= last->t_rx) last = &s;
      }
      const auto allowed = allowed_for(p);
      if (last == nullptr) {
        problem = "never reported a status";
      } else if (std::find(allowed.begin(), allowed.end(), last->state) == allowed.end()) {
        std::string list;
        for (const auto& a : allowed) {
          if (!list.empty()) list += "|";
          list += a;
        }
        problem = "ended in " + last->state + " (allowed " + list + ")" +
                  (last->reason.empty() ? "" : ": " + last->reason);
      }
    }
    if (!problem.empty()) {
      ++wrong;
      detail << (detail.tellp() > 0 ? "; " : "") << p.label << " " << problem;
    }
  }
  Verdict v = judged("end_state", static_cast<double>(wrong), 0.0, "", wrong == 0,
                     wrong == 0 ? std::to_string(r.processes.size()) + " processes ended as expected" : detail.str());
  v.measured_text = std::to_string(wrong) + " not as expected";
  v.bound_text = "0";
  return v;
}

std::vector<Verdict> check_all(const Record& r, const AxisLimits& limits, const Expectations& e,
                               std::vector<double>* recovery_times) {
  return {check_limits(r, limits),     check_freshness(r, e),  check_hold(r, e),
          check_jump(r, e),            check_recovery(r, e, recovery_times),
          check_accounting(r, e),      check_honesty(r, e),    check_end_state(r, e)};
}

}  // namespace mao::campaign
