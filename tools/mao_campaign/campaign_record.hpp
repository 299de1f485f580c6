#pragma once
// What one campaign scenario left behind, on the scenario's clock: the
// recorded topics (mao-record's CSVs), the batch simulator's run (mao-sim's
// run.csv), the fault windows and how every process ended. Standard library
// only: the checkers (checkers.hpp) judge this, and their unit tests build
// it by hand.
//
// Times are scenario seconds: t = (ns since epoch - offset_ns) / 1e9, with
// offset_ns = source_time_ns - scenario_time_s x 1e9 of the player's
// disturbance samples (their median; the player runs at speed 1). Lengths are
// SI metres, as on the wire.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace mao::campaign {

struct CommandSample {  // mao_command
  double t_rx = 0.0;    // received by the recorder
  double t_src = 0.0;   // the EPL sample it answers
  std::uint64_t sequence = 0, epl_sequence = 0, incarnation = 0;
  std::vector<double> u;
};

struct StateSample {  // mao_state
  double t_rx = 0.0, t_src = 0.0;
  std::uint64_t command_sequence = 0, incarnation = 0;
  std::vector<double> p, target;
  bool holding = false;
};

struct TelemetrySample {  // mao_telemetry
  double t_rx = 0.0, t_src = 0.0;
  std::uint64_t epl_sequence = 0, incarnation = 0;
  std::string mode;  // CLOSED_LOOP, HOLD, ...
  std::vector<double> u;
};

struct EplSample {  // mao_epl
  double t_rx = 0.0, t_src = 0.0;
  std::uint64_t sequence = 0;
  std::vector<bool> valid;
  std::uint64_t incarnation = 0;  // the writer's (the sensor bridge's); 0: not recorded
};

struct StatusSample {  // mao_status
  double t_rx = 0.0, t_src = 0.0;
  std::string component, state, reason, detail, host;
  bool input_late = false;
  std::uint64_t deadline_misses = 0, samples_in = 0, samples_out = 0, rejected = 0, incarnation = 0;
  std::int64_t pid = 0;
  // "state=ENABLED input_late=0 reason=\"...\" <detail>": what the honesty
  // rule reads.
  std::string text() const;
};

struct SimPoint {  // mao-sim's run.csv: one controller step
  double t = 0.0;
  std::vector<double> u;
};

// A fault's window on the scenario clock; end > start (a fault without an
// end lasts to the end of the scenario).
struct FaultWindow {
  std::string kind, target;
  double start_s = 0.0, end_s = 0.0;
  bool applied_by_runner = false;  // a process fault (kill, stop, second instance)
};

// One mao_fault sample as mao-record recorded it
// (record/mao_fault.csv): when the player announced a fault in which state.
struct FaultAnnouncement {
  double t_rx = 0.0;             // received, scenario clock
  double scenario_time_s = 0.0;  // the player's clock in the sample
  std::string id, kind, target, state;  // state: PENDING, ACTIVE, CLEARED
  double start_s = 0.0, end_s = 0.0;    // the published schedule
};

// How a process the runner started ended.
struct ProcessEnd {
  std::string label;      // "controller", "controller (restart 1)", "controller (second instance)"
  std::string component;  // the status component name
  std::int64_t pid = 0;
  bool killed_by_fault = false;  // the runner's kill -9: not a crash
  bool second_instance = false;
  bool ends_by_itself = false;  // the scenario player: exit 0 at the scenario's end is expected
  bool reports_status = true;   // a service (mao_status); the emulators are judged by how they ended only
  bool exited = false;   // it ended by itself before the runner stopped it
  int exit_code = -1;    // when it exited (-1: by a signal)
  int signal = 0;        // the signal that ended it (0: none)
};

struct Record {
  std::vector<CommandSample> commands;
  std::vector<StateSample> states;
  std::vector<TelemetrySample> telemetry;
  std::vector<EplSample> epl;
  std::vector<StatusSample> statuses;
  std::vector<SimPoint> sim;
  std::vector<FaultWindow> faults;
  std::vector<FaultAnnouncement> announcements;  // empty: no mao_fault.csv
  std::vector<ProcessEnd> processes;
  double duration_s = 0.0;  // the scenario's
  double period_s = 0.0;    // the loop's T
};

// Reads DIR/mao_command.csv, mao_state.csv, mao_telemetry.csv, mao_epl.csv,
// mao_status.csv and mao_disturbance.csv (mao-record's layout) and
// mao_fault.csv (mao-record's layout, all of them) onto the
// scenario clock, keeping the rows of `telescope_id`. A missing topic file
// gives no samples of it; a file without the columns needed, or no
// disturbance sample to fix the clock, throws std::runtime_error naming the
// file. Returns the offset in `offset_ns`.
Record read_record(const std::filesystem::path& dir, const std::string& telescope_id, double& offset_ns);

// mao-sim's run.csv (t, ..., u1..un, p1..pn); n from the header's u columns.
std::vector<SimPoint> read_sim_run(const std::filesystem::path& run_csv);

// One CSV line split into fields (quotes and "" honoured).
std::vector<std::string> split_csv_line(const std::string& line);

// The number after "key=" in a status detail ("lost=3 dropped=12"), or -1
// when the key is absent or not followed by an unsigned integer.
long long detail_counter(const std::string& detail, const std::string& key);

}  // namespace mao::campaign
