#pragma once
// mao-sim: runs a telescope profile against a scenario in-process, faster
// than real time, and writes DIR/run.csv, DIR/run.png (+ DIR/run.gp) and a
// per-segment summary on stdout.

#include <iosfwd>

namespace mao::tools {

// Exit codes: 0 success, 2 bad arguments or configuration, 3 output failed.
int run_mao_sim(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace mao::tools
