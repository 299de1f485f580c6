#pragma once
// mao-record: writes every mao topic to DIR/<topic>.csv and the joined
// DIR/run.csv in mao-sim's layout (record_core.hpp), until --duration ends or
// SIGINT / SIGTERM; then flushes, closes and prints the counts. Lengths are
// written as received: SI metres. --plot draws run.csv with mao-sim's
// gnuplot script (run.gp -> run.png).
//
// Exit codes: 0 success, 2 bad argument, 3 output could not be written
// (or gnuplot failed), 5 DDS could not be set up.

#include <dds/dds.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>

namespace mao::record {

inline constexpr std::size_t kTopicCount = 12;

struct RecordOptions {
  dds_domainid_t domain_id = 0;
  std::string telescope_id = "nobeyama45m";  // run.csv joins this telescope only
  std::filesystem::path out_dir;
  std::optional<double> duration_s;  // none: until stop() / a signal
  bool handle_signals = false;       // stop on SIGINT / SIGTERM
};

struct RecordCounts {
  std::array<const char*, kTopicCount> topics{};  // topic names
  std::array<std::uint64_t, kTopicCount> samples{};
  std::uint64_t rows = 0;                 // run.csv rows
  std::uint64_t unmatched_epl = 0;        // EPL samples without telemetry
  std::uint64_t unmatched_telemetry = 0;  // telemetry without its EPL sample
  std::uint64_t shape_mismatches = 0;     // rows of another m / n than the first
  std::size_t radiators = 0, axes = 0;    // m, n of run.csv (0: no rows)
};

class Recorder {
 public:
  // Creates DIR, the participant and the readers (on an already configured
  // domain). Throws std::runtime_error (DIR) or dds_layer::DdsError.
  Recorder(const RecordOptions& options, std::ostream& log);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // Records until the duration ends or stop(); files are flushed every second.
  void run();
  // Safe from any thread.
  void stop();
  // After run(): takes what is still queued, deletes the readers, counts the
  // unmatched samples, flushes and closes every file. Throws
  // std::runtime_error naming the file on a write error.
  RecordCounts finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

void print_counts(std::ostream& out, const RecordCounts& counts);

int run_mao_record(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace mao::record
