#pragma once
// Pinning a service to CPUs (--cpus): the loop's path (sensor bridge,
// controller, actuator) on one core crosses no CPU boundary per hop, which on
// this project's 2-core VM cut the EPL -> drive p50 by a third at 100 Hz and
// its p99.9 by three quarters at 1 kHz (README "Performance").

#include <string>
#include <string_view>
#include <vector>

namespace mao::service {

// "2", "0,2", "1-3", "0,2-3" -> the CPU numbers, ascending, each once.
// Throws std::invalid_argument naming `option` and the bad part (empty list,
// not a number, a range backwards, a number above 1023).
std::vector<int> parse_cpu_list(std::string_view text, const std::string& option = "--cpus");

// Restricts the calling thread, and the threads it starts afterwards, to
// `cpus`. Throws std::runtime_error naming `option` and the
// system's reason (e.g. a CPU this machine does not have).
void set_cpu_affinity(const std::vector<int>& cpus, const std::string& option = "--cpus");

// The calling thread's allowed CPUs, ascending.
std::vector<int> cpu_affinity();

}  // namespace mao::service
