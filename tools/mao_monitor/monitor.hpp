#pragma once
// mao-monitor: subscribes to every mao topic and prints, every --interval
// seconds, per topic the rate, the sample count, the latest values and (with
// --deadline-ms) the deadline misses its own readers saw; the end-to-end
// latencies (monitor_core.hpp); and every component's state.
//
// Exit codes: 0 success, 2 bad argument, 5 DDS could not be set up.

#include <dds/dds.h>

#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace mao::monitor {

struct MonitorOptions {
  dds_domainid_t domain_id = 0;
  std::string telescope_id = "nobeyama45m";
  double interval_s = 1.0;
  // Requested on the periodic topics (sensor streams and commands); must not
  // be shorter than the writers' offered deadline, or they do not match.
  std::optional<double> deadline_ms;
  std::optional<double> duration_s;  // none: until stop() / SIGINT / SIGTERM
  bool once = false;                 // one report, then return
  bool handle_signals = false;       // stop on SIGINT / SIGTERM
  std::vector<std::string> expected; // reported MISSING while not heard (service/expected.hpp)
};

// The DDS shell around MonitorState; everything runs on run()'s thread.
class Monitor {
 public:
  // Creates the participant and readers on an already configured domain.
  // Throws dds_layer::DdsError.
  Monitor(const MonitorOptions& options, std::ostream& out);
  ~Monitor();
  Monitor(const Monitor&) = delete;
  Monitor& operator=(const Monitor&) = delete;

  // Prints a report every interval until the duration ends, after one
  // report with `once`, or until stop().
  void run();
  // Safe from any thread (and from a signal handler's io_context callback).
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

int run_mao_monitor(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace mao::monitor
