#pragma once
// Draws figures with gnuplot (Debian package gnuplot-nox): the caller writes
// a gnuplot script next to its data, run_gnuplot() runs it.

#include <filesystem>

namespace mao::report {

// Runs `gnuplot <script>` in the script's folder. Throws std::runtime_error
// with gnuplot's exit status when gnuplot is missing or fails.
void run_gnuplot(const std::filesystem::path& script);

// True when a gnuplot executable is on PATH.
bool gnuplot_available();

}  // namespace mao::report
