#include "runner.hpp"

#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include "cli/number_option.hpp"
#include "config/config_error.hpp"
#include "config/loader.hpp"
#include "fault_listener.hpp"
#include "report/fault_figure.hpp"
#include "report/gnuplot.hpp"
#include "scenario/fault.hpp"
#include "site_hosts.hpp"
#include "supervisor.hpp"

namespace mao::campaign {

namespace fs = std::filesystem;
using Clock = std::chrono::system_clock;

std::atomic<bool> g_interrupted{false};
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

namespace {

void on_signal(int) { g_interrupted = true; }

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

std::string slug(const std::string& name) {
  std::string s;
  for (const char c : name) s += std::isalnum(static_cast<unsigned char>(c)) ? static_cast<char>(std::tolower(c)) : '-';
  return s;
}

// A free TCP or UDP port on 127.0.0.1 (bound, read, released).
int free_port(int type) {
  const int fd = ::socket(AF_INET, type, 0);
  if (fd < 0) return 0;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  int port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0) {
    port = ntohs(a.sin_port);
  }
  ::close(fd);
  return port;
}

// Sleeps in small steps, polling the children; false when interrupted.
bool wait_until(Supervisor& sup, std::chrono::steady_clock::time_point until) {
  while (std::chrono::steady_clock::now() < until) {
    if (g_interrupted) return false;
    sup.poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return !g_interrupted;
}

// A runner fault in progress.
struct RunnerAction {
  const scenario::Fault* fault = nullptr;
  std::string component;
  bool started = false, ended = false;
  std::int64_t start_ns = 0, end_ns = 0;
  std::size_t second = 0;  // the second instance's child index
};

std::string fault_list(const std::vector<scenario::Fault>& faults) {
  std::string s;
  for (const auto& f : faults) {
    if (!s.empty()) s += "; ";
    s += f.summary();
  }
  return s.empty() ? "none" : s;
}

bool is_network(scenario::FaultKind k) {
  return k == scenario::FaultKind::kNetworkPartition || k == scenario::FaultKind::kNetworkBandwidth;
}

std::string component_of(const scenario::Fault& f) {
  if (f.kind == scenario::FaultKind::kHomologySilent) return "homology";
  return f.target.name;
}

// The site instance a runner component is (mao-site's instance names).
std::string instance_of(const std::string& component) { return component == "recorder" ? "record" : component; }

// "64kbit" for tc's tbf from the fault's kbit/s.
std::string tbf_rate(const scenario::Fault& f) {
  char b[32];
  std::snprintf(b, sizeof b, "%.0fkbit", std::max(1.0, f.param(scenario::Param::kAmount)));
  return b;
}

// Writes figure.dat (t, u, u_sim, max |du|, in the profile's unit) and its script.
void draw_figure(const fs::path& dir, const Record& r, const control::TelescopeProfile& profile, double mpu,
                 double tolerance_m, const std::string& title, bool plot, std::ostream& log) {
  std::ofstream dat(dir / "figure.dat");
  std::vector<const CommandSample*> cmds;
  for (const auto& c : r.commands) cmds.push_back(&c);
  std::sort(cmds.begin(), cmds.end(), [](auto* a, auto* b) { return a->t_src < b->t_src; });
  const auto sim_at = [&](double t, std::size_t i) {
    if (r.sim.empty()) return std::nan("");
    auto it = std::lower_bound(r.sim.begin(), r.sim.end(), t, [](const SimPoint& p, double x) { return p.t < x; });
    if (it == r.sim.end()) return r.sim.back().u[i];
    return it->u[i];
  };
  for (const auto* c : cmds) {
    dat << c->t_src;
    double dev = 0.0;
    for (const double u : c->u) dat << ' ' << u / mpu;
    for (std::size_t i = 0; i < c->u.size(); ++i) {
      const double s = sim_at(c->t_src, i);
      dat << ' ' << s / mpu;
      dev = std::max(dev, std::abs(c->u[i] - s));
    }
    dat << ' ' << dev / mpu << '\n';
  }
  dat.close();
  report::FaultFigure f;
  f.title = title;
  f.length_unit = profile.length_unit;
  f.axis_names = profile.axis_names;
  f.tolerance = tolerance_m / mpu;
  f.t_min = 0.0;
  f.t_max = r.duration_s;
  for (const auto& w : r.faults) f.windows.push_back({w.start_s, w.end_s, w.kind + " " + w.target});
  report::write_fault_figure_script(dir / "figure.gp", "figure.dat", "figure.png", f);
  if (!plot) return;
  try {
    report::run_gnuplot(dir / "figure.gp");
  } catch (const std::exception& e) {
    log << "  figure: " << e.what() << "\n";
  }
}

ScenarioOutcome run_scenario(const Campaign& campaign, const CampaignScenario& sc, std::size_t index,
                             const RunnerOptions& o, std::ostream& log) {
  ScenarioOutcome outcome;
  outcome.name = sc.name;
  const auto wall_start = std::chrono::steady_clock::now();
  control::TelescopeProfile profile;
  scenario::Scenario scenario;
  try {
    profile = config::load_profile(sc.profile);
    profile.sample_interval_s = 1.0 / sc.rate_hz;
    scenario = config::load_scenario(sc.scenario_file.string(), profile);
  } catch (const std::exception& e) {
    outcome.error = e.what();
    return outcome;
  }
  outcome.faults = fault_list(scenario.faults());
  for (const auto& f : scenario.faults()) {
    if (is_network(f.kind) && sc.site.empty()) {
      outcome.error = f.summary() + ": a network fault needs the scenario to run on a site's hosts "
                                    "(site = \"../sites/netns-test.toml\" in the campaign file)";
      return outcome;
    }
    const auto applier = f.applied_by();
    if (applier == scenario::FaultApplier::kCorrelatorEmulator && sc.sensor != "correlator") {
      outcome.error = f.summary() + ": a correlator-path fault needs sensor = \"correlator\"";
      return outcome;
    }
    if (applier == scenario::FaultApplier::kCosmosEmulator && sc.drive != "cosmos") {
      outcome.error = f.summary() + ": a COSMOS fault needs drive = \"cosmos\"";
      return outcome;
    }
  }
  const double T = profile.sample_interval_s;
  const double duration = std::min(sc.duration_s.value_or(scenario.duration_s()), scenario.duration_s());
  const double mpu = config::metres_per_unit(profile.length_unit);
  const int domain = o.domain_first + static_cast<int>(index % static_cast<std::size_t>(o.domain_count));
  const fs::path dir = o.out_dir / (std::to_string(index + 1) + "-" + slug(sc.name));
  fs::remove_all(dir);
  fs::create_directories(dir / "logs");
  log << "[" << index + 1 << "/" << campaign.scenarios.size() << "] " << sc.name << ": " << outcome.faults
      << " (domain " << domain << ", T " << T << " s, " << duration << " s)\n";

  // On a site's hosts (network namespaces) when the scenario names a site.
  std::unique_ptr<SiteHosts> hosts;
  if (!sc.site.empty()) {
    try {
      hosts = std::make_unique<SiteHosts>(sc.site, dir, o.bin_dir, o.netns_script,
                                          "maoc" + std::to_string(::getpid() % 1000000) + "-" + std::to_string(index % 100));
    } catch (const std::exception& e) {
      outcome.error = e.what();
      return outcome;
    }
    if (!hosts->available()) {
      outcome.skipped = true;
      outcome.skip_reason = hosts->skip_reason();
      return outcome;
    }
    for (const auto& f : scenario.faults()) {
      if (is_network(f.kind) && !hosts->has_host(f.target.name)) {
        outcome.error = f.summary() + ": the site " + sc.site.string() + " has no host '" + f.target.name + "'";
        return outcome;
      }
    }
    log << "  on the hosts of " << sc.site.string() << " (network namespaces; mao-site's configurations in "
        << (dir / "site").string() << ")\n";
  }
  // A component's command line, in its site host when there is a site.
  const auto placed = [&](const std::string& component, const std::vector<std::string>& argv) {
    return hosts ? hosts->wrap(instance_of(component), argv) : argv;
  };

  const auto bin = [&](const char* name) { return (o.bin_dir / name).string(); };
  char interval[32];
  std::snprintf(interval, sizeof interval, "%.17g", T);
  char heartbeat[32];
  std::snprintf(heartbeat, sizeof heartbeat, "%g", o.heartbeat_s);
  const std::vector<std::string> common{"--domain", std::to_string(domain), "--profile", sc.profile,
                                        "--sample-interval", interval, "--telescope", o.telescope,
                                        "--enable", "--heartbeat", heartbeat};
  const auto with = [](std::vector<std::string> a, const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  };
  Supervisor sup;
  std::map<std::string, std::size_t> primary;  // component -> its current instance
  std::map<std::string, std::vector<std::string>> argv_of;
  const auto start = [&](const std::string& component, std::vector<std::string> argv, bool ends_by_itself = false) {
    argv_of[component] = argv;
    primary[component] = sup.start(component, component, placed(component, argv), dir / "logs" / (component + ".log"),
                                   ends_by_itself);
    // The emulators publish no mao_status: judged by how they ended only.
    sup.child(primary[component]).end.reports_status = component.find("emulator") == std::string::npos;
  };
  bool interrupted = false;
  std::vector<RunnerAction> actions;
  std::int64_t t0_ns = 0;
  std::unique_ptr<SiteHosts::Visit> visit;  // outlives the runner's participant (declared after it)
  try {
    const std::size_t recorder =
        sup.start("recorder", "recorder",
                  placed("recorder", {bin("mao-record"), "--domain", std::to_string(domain), "--telescope", o.telescope,
                                      "--out", (dir / "record").string()}),
                  dir / "logs" / "recorder.log");
    // The runner's own mao_fault reader: the player's clock for the runner's
    // faults (the announcements are mao-record's record/mao_fault.csv). On a
    // site, beside the recorder, in its host's namespace with its host's
    // configuration.
    fs::create_directories(dir / "record");
    fs::path listener_config = o.dds_config;
    if (hosts) {
      visit = std::make_unique<SiteHosts::Visit>(*hosts, hosts->host_of("record"));
      listener_config = hosts->config_of(hosts->host_of("record"));
    }
    FaultListener announced(domain, listener_config, o.telescope, profile);
    int cosmos_port = 0;
    if (sc.drive == "cosmos") {
      cosmos_port = free_port(SOCK_STREAM);
      start("cosmos-emulator", {bin("mao-cosmos-emulator"), "--port", std::to_string(cosmos_port), "--faults-domain",
                                std::to_string(domain), "--telescope", o.telescope});
    }
    start("homology", with({bin("mao-homology")}, common));
    if (sc.drive == "cosmos") {
      start("actuator", with(with({bin("mao-actuator")}, common),
                             {"--backend", "cosmos", "--cosmos-port", std::to_string(cosmos_port),
                              "--cosmos-assume-zero", "--cosmos-state-file", (dir / "cosmos-offsets").string()}));
    } else {
      // The simulated mechanics outlive a kill -9 of the actuator, as a real drive's do.
      start("actuator", with(with({bin("mao-actuator")}, common),
                             {"--sim-state-file", (dir / "sim-drive-state").string()}));
    }
    start("controller", with({bin("mao-controller")}, common));
    int vdif_port = 0;
    if (sc.sensor == "correlator") {
      vdif_port = free_port(SOCK_DGRAM);
      start("sensor-bridge", with(with({bin("mao-sensor-bridge")}, common),
                                  {"--source", "correlator", "--vdif-listen", "127.0.0.1:" + std::to_string(vdif_port)}));
      start("correlator-emulator",
            {bin("mao-correlator-emulator"), "--profile", sc.profile, "--domain", std::to_string(domain), "--telescope",
             o.telescope, "--to", "127.0.0.1:" + std::to_string(vdif_port), "--integration-ms", "5", "--snr", "30"});
    } else {
      start("sensor-bridge", with({bin("mao-sensor-bridge")}, common));
    }
    interrupted = !wait_until(sup, std::chrono::steady_clock::now() +
                                       std::chrono::milliseconds(static_cast<int>(o.settle_s * 1e3)));
    // The player: t = 0 after its start delay and lead-in (the correlator
    // path calibrates at w = 0 during a longer lead-in).
    const double start_delay = 0.5, lead_in = sc.sensor == "correlator" ? 4.0 : 0.5;
    std::vector<std::string> player = with({bin("mao-scenario-player")}, common);
    player = with(player, {"--scenario", sc.scenario_file.string(), "--start-delay", std::to_string(start_delay),
                           "--lead-in", std::to_string(lead_in)});
    if (sc.drive == "cosmos") player.push_back("--no-elevation");
    if (!interrupted) start("scenario-player", player, true);
    t0_ns = wall_ns() + static_cast<std::int64_t>((start_delay + lead_in) * 1e9);
    for (const auto& f : scenario.faults()) {
      if (f.is_runner_fault()) actions.push_back({&f, component_of(f)});
    }
    const auto steady_t0 = std::chrono::steady_clock::now() +
                           std::chrono::nanoseconds(t0_ns - wall_ns());
    const auto at = [&](double t_s) {
      return steady_t0 + std::chrono::nanoseconds(static_cast<std::int64_t>(t_s * 1e9));
    };
    // The scenario's clock, with the runner's faults at their times: the
    // player's clock from mao_fault (the simulated parts' clock), or, until
    // it is heard, the runner's estimate of the player's start.
    const auto end = at(duration + 0.3);
    bool by_player_clock = false;
    const auto clock_name = [&] { return by_player_clock ? "the player's clock" : "the runner's estimate (no mao_fault yet)"; };
    while (!interrupted && std::chrono::steady_clock::now() < end) {
      const auto now = std::chrono::steady_clock::now();
      announced.poll();
      const double by_player = announced.scenario_time(wall_ns());
      by_player_clock = !std::isnan(by_player);
      const double t_now = by_player_clock ? by_player : std::chrono::duration<double>(now - steady_t0).count();
      for (auto& a : actions) {
        const auto& f = *a.fault;
        const bool known = is_network(f.kind) ? hosts != nullptr && hosts->has_host(a.component)
                                              : primary.count(a.component) != 0;
        if (!a.started && t_now >= f.start_s) {
          a.started = true;
          a.start_ns = wall_ns();
          if (!known) {
            log << "  " << f.summary() << ": no " << a.component << " running in this scenario\n";
            a.ended = true;
            continue;
          }
          const std::size_t k = is_network(f.kind) ? 0 : primary[a.component];
          switch (f.kind) {
            // The window opens when the link is cut (the command returned), not before.
            case scenario::FaultKind::kNetworkPartition:
              hosts->net("partition", a.component);
              a.start_ns = wall_ns();
              break;
            case scenario::FaultKind::kNetworkBandwidth:
              hosts->net("limit", a.component, tbf_rate(f));
              a.start_ns = wall_ns();
              break;
            case scenario::FaultKind::kProcessKill: sup.kill_now(k); break;
            case scenario::FaultKind::kProcessStop:
            case scenario::FaultKind::kHomologySilent: sup.pause(k); break;
            case scenario::FaultKind::kSecondInstance:
            {
              // Its own simulated drive (the first one's file is the first one's mechanics).
              auto argv = argv_of[a.component];
              for (std::size_t i = 0; i + 1 < argv.size(); ++i) {
                if (argv[i] == "--sim-state-file") argv[i + 1] += "-second";
              }
              a.second = sup.start(a.component + " (second instance)", a.component, placed(a.component, argv),
                                   dir / "logs" / (a.component + "-second.log"));
            }
              sup.child(a.second).end.second_instance = true;
              break;
            default: break;
          }
          log << "  t = " << t_now << " s by " << clock_name() << ": " << f.summary() << " applied\n";
        }
        if (a.started && !a.ended && std::isfinite(f.end_s) && t_now >= f.end_s) {
          a.ended = true;
          a.end_ns = wall_ns();
          const std::size_t k = is_network(f.kind) ? 0 : primary[a.component];
          switch (f.kind) {
            case scenario::FaultKind::kNetworkPartition:
              hosts->net("rejoin", a.component);
              a.end_ns = wall_ns();
              break;
            case scenario::FaultKind::kNetworkBandwidth:
              hosts->net("unlimit", a.component);
              a.end_ns = wall_ns();
              break;
            case scenario::FaultKind::kProcessKill: {
              const std::string label = a.component + " (restart)";
              primary[a.component] = sup.start(label, a.component, placed(a.component, argv_of[a.component]),
                                               dir / "logs" / (a.component + "-restart.log"));
              break;
            }
            case scenario::FaultKind::kProcessStop:
            case scenario::FaultKind::kHomologySilent: sup.resume(k); break;
            case scenario::FaultKind::kSecondInstance: sup.stop(a.second); break;
            default: break;
          }
          log << "  t = " << t_now << " s by " << clock_name() << ": " << f.summary() << " cleared\n";
        }
      }
      sup.poll();
      if (g_interrupted) interrupted = true;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    // Stop in the loop's order; the recorder last, after the final statuses.
    for (const char* c : {"scenario-player", "correlator-emulator", "sensor-bridge", "homology", "controller",
                          "actuator", "cosmos-emulator"}) {
      if (primary.count(c)) sup.stop(primary[c]);
      for (std::size_t k = 0; k < sup.children().size(); ++k) {
        if (sup.children()[k].end.component == c && sup.children()[k].running) sup.stop(k);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    sup.stop(recorder);
  } catch (const std::exception& e) {
    outcome.error = e.what();
  }
  sup.stop_all();
  visit.reset();  // the runner back in its own namespace
  hosts.reset();  // every namespace and link of the site removed
  if (interrupted) {
    outcome.error = "interrupted (SIGINT / SIGTERM): every process stopped";
    return outcome;
  }
  if (!outcome.error.empty()) return outcome;

  // The reference: mao-sim on the same scenario at the same step.
  {
    Supervisor sim;
    const auto k = sim.start("mao-sim", "mao-sim",
                             {bin("mao-sim"), "--profile", sc.profile, "--scenario", sc.scenario_file.string(), "--dt",
                              interval, "--out", (dir / "sim").string(), "--no-plot"},
                             dir / "logs" / "mao-sim.log", true);
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (sim.children()[k].running && std::chrono::steady_clock::now() < until) {
      sim.poll();
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    sim.stop_all();
    if (sim.children()[k].end.exit_code != 0) {
      outcome.error = "mao-sim failed (exit " + std::to_string(sim.children()[k].end.exit_code) + "), see " +
                      (dir / "logs" / "mao-sim.log").string();
    }
  }

  Record record;
  double offset_ns = 0.0;
  try {
    record = read_record(dir / "record", o.telescope, offset_ns);
    if (outcome.error.empty()) {
      record.sim = read_sim_run(dir / "sim" / "run.csv");
      for (auto& p : record.sim) {
        for (auto& u : p.u) u *= mpu;  // mao-sim writes the profile's unit; the record is metres
      }
    }
  } catch (const std::exception& e) {
    outcome.error = e.what();
    return outcome;
  }
  record.duration_s = duration;
  record.period_s = T;
  const auto to_t = [&](std::int64_t ns) { return (static_cast<double>(ns) - offset_ns) * 1e-9; };
  // The windows the checkers judge: a runner's fault when the runner applied
  // it (on the recorder's clock); a simulated part's by the schedule the
  // player published on mao_fault (what the parts applied), which the record
  // must show announced.
  for (const auto& f : scenario.faults()) {
    FaultWindow w{scenario::to_string(f.kind), f.target.text(), f.start_s, std::min(f.end_s, duration), false};
    const FaultAnnouncement* published = nullptr;
    double active_at = kNaN, cleared_at = kNaN;
    for (const auto& a : record.announcements) {
      if (a.id != f.id) continue;
      published = &a;
      if (a.state == "ACTIVE" && std::isnan(active_at)) active_at = a.t_rx;
      if (a.state == "CLEARED" && std::isnan(cleared_at)) cleared_at = a.t_rx;
    }
    log << "  " << f.summary() << ": " << (published ? "announced" : "never announced on mao_fault")
        << (std::isnan(active_at) ? "" : ", active from t = " + std::to_string(active_at) + " s")
        << (std::isnan(cleared_at) ? "" : ", cleared from t = " + std::to_string(cleared_at) + " s") << " (receipt)\n";
    for (const auto& a : actions) {
      if (a.fault != &f) continue;
      w.applied_by_runner = true;
      if (a.start_ns) w.start_s = to_t(a.start_ns);
      if (a.end_ns) w.end_s = to_t(a.end_ns);
    }
    if (!w.applied_by_runner && published != nullptr) {
      w.start_s = published->start_s;
      w.end_s = std::min(published->end_s, duration);
    } else if (!w.applied_by_runner && f.start_s < duration && outcome.error.empty()) {
      outcome.error = f.summary() + ": never announced on mao_fault (record/mao_fault.csv): no simulated part applied it";
    }
    if (w.start_s < duration) record.faults.push_back(w);
  }
  record.processes = sup.ends();
  // The recorder is not a judged process; nor is anything that never started.
  record.processes.erase(std::remove_if(record.processes.begin(), record.processes.end(),
                                        [](const ProcessEnd& p) { return p.component == "recorder"; }),
                         record.processes.end());
  const auto expect = expectations_for(sc.expect, T, o.heartbeat_s, campaign.delivery_allowance_s);
  AxisLimits limits;
  for (Eigen::Index i = 0; i < profile.axis_count(); ++i) {
    limits.travel_m.push_back(profile.travel_limit(i) * mpu);
    limits.step_max_m.push_back(profile.step_max(i) * mpu);
    limits.slew_m_per_s.push_back(profile.slew_limit_per_s(i) * mpu);
  }
  outcome.verdicts = check_all(record, limits, expect, &outcome.recovery_times_s);
  if (!outcome.error.empty()) {
    // mao-sim failed: the recovery verdict has no reference; the error says why.
  }
  draw_figure(dir, record, profile, mpu, expect.recovery_tolerance_m, campaign.name + ": " + sc.name, o.plot, log);
  outcome.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  for (const auto& v : outcome.verdicts) {
    log << "  " << v.invariant << ": " << (v.applicable ? (v.pass ? "pass" : "FAIL") : "n/a") << " "
        << v.measured_text << " (bound " << v.bound_text << ")" << (v.applicable && !v.pass ? " - " + v.detail : "")
        << "\n";
  }
  return outcome;
}

}  // namespace

void install_signal_handlers() {
  struct sigaction sa{};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
  ::sigaction(SIGHUP, &sa, nullptr);
}

std::vector<ScenarioOutcome> run_campaign(const Campaign& campaign, const RunnerOptions& o, std::ostream& log) {
  fs::create_directories(o.out_dir);
  std::vector<ScenarioOutcome> out;
  for (std::size_t k = 0; k < campaign.scenarios.size(); ++k) {
    const auto& sc = campaign.scenarios[k];
    if (!o.only.empty() && std::find(o.only.begin(), o.only.end(), sc.name) == o.only.end()) continue;
    if (g_interrupted) break;
    out.push_back(run_scenario(campaign, sc, k, o, log));
    if (out.back().skipped) log << "  SKIPPED: " << out.back().skip_reason << "\n";
    if (!out.back().error.empty()) log << "  ERROR: " << out.back().error << "\n";
  }
  return out;
}

int run_mao_campaign(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CLI::App app{"mao-campaign: fault campaigns through the real services, judged over the whole record"};
  std::string campaign_file, out_dir, dds_config, bin_dir;
  RunnerOptions o;
  bool no_plot = false;
  app.add_option("campaign", campaign_file, "campaign file (deploy/campaigns/*.toml)")->required();
  app.add_option("--out", out_dir, "output folder (default: out/campaign-<name>)");
  cli::number_option(app, "--domain", o.domain_first, "first DDS domain id; scenario k uses domain + k % --domains",
                     {.min = 0, .max = cli::kMaxDomainId - 10})
      ->capture_default_str();
  cli::number_option(app, "--domains", o.domain_count, "how many domains to cycle through", {.min = 1, .max = 10})
      ->capture_default_str();
  app.add_option("--dds-config", dds_config, "Cyclone configuration for every process (default: deploy/cyclonedds-loopback.xml)");
  app.add_option("--bin", bin_dir, "folder of the mao binaries (default: this program's)");
  app.add_option("--only", o.only, "run only these scenarios (by name)");
  app.add_flag("--no-plot", no_plot, "write the figures' scripts and data but do not run gnuplot");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {
      out << app.help();
      return 0;
    }
    err << "mao-campaign: " << e.what() << "\n";
    return 2;
  }
  Campaign campaign;
  try {
    campaign = load_campaign(campaign_file);
  } catch (const config::ConfigError& e) {
    err << "mao-campaign: configuration error: " << e.what() << "\n";
    return 2;
  }
  const fs::path self = fs::read_symlink("/proc/self/exe");
  o.bin_dir = bin_dir.empty() ? self.parent_path() : fs::path(bin_dir);
  for (const char* b : {"mao-record", "mao-homology", "mao-actuator", "mao-controller", "mao-sensor-bridge",
                        "mao-scenario-player", "mao-sim"}) {
    if (!fs::exists(o.bin_dir / b)) {
      err << "mao-campaign: " << (o.bin_dir / b).string() << " not found (--bin)\n";
      return 2;
    }
  }
  // A file of the repository's deploy/ folder, found from the binaries'
  // folder upwards (a source tree) or through the build tree's CMakeCache.
  const auto deploy_file = [&](const std::string& name) -> std::string {
    for (fs::path p = o.bin_dir; !p.empty() && p != p.root_path(); p = p.parent_path()) {
      if (fs::exists(p / "deploy" / name)) return (p / "deploy" / name).string();
      if (fs::exists(p / "CMakeCache.txt")) {
        std::ifstream cache(p / "CMakeCache.txt");
        for (std::string line; std::getline(cache, line);) {
          if (line.rfind("mao_SOURCE_DIR:STATIC=", 0) == 0) {
            const fs::path src = line.substr(22);
            if (fs::exists(src / "deploy" / name)) return (src / "deploy" / name).string();
          }
        }
      }
    }
    return {};
  };
  // Every process on loopback: the given configuration, else the repository's.
  if (dds_config.empty()) dds_config = deploy_file("cyclonedds-loopback.xml");
  // The site harness for network faults (deploy/hosts-netns.sh).
  o.netns_script = deploy_file("hosts-netns.sh");
  if (dds_config.empty() || !fs::is_regular_file(dds_config)) {
    err << "mao-campaign: no loopback Cyclone configuration found: give --dds-config\n";
    return 2;
  }
  o.dds_config = fs::absolute(dds_config);
  ::setenv("CYCLONEDDS_URI", ("file://" + o.dds_config.string()).c_str(), 1);
  o.out_dir = out_dir.empty() ? fs::path("out") / ("campaign-" + slug(campaign.name)) : fs::path(out_dir);
  o.plot = !no_plot;
  install_signal_handlers();
  std::vector<ScenarioOutcome> outcomes;
  try {
    out << "campaign " << campaign.name << ": " << campaign.scenarios.size() << " scenarios, out " << o.out_dir.string()
        << ", CYCLONEDDS_URI " << ::getenv("CYCLONEDDS_URI") << "\n";
    outcomes = run_campaign(campaign, o, out);
    std::ofstream(o.out_dir / "report.md") << markdown_report(campaign.name, campaign.description, outcomes);
    std::ofstream(o.out_dir / "report.csv") << csv_report(outcomes);
  } catch (const std::exception& e) {
    err << "mao-campaign: " << e.what() << "\n";
    return 3;
  }
  const bool passed = campaign_passed(outcomes);
  out << "campaign " << campaign.name << ": " << (passed ? "PASS" : "FAIL") << " (" << (o.out_dir / "report.md").string()
      << ")\n";
  if (g_interrupted) return 130;
  return passed ? 0 : 1;
}

}  // namespace mao::campaign
