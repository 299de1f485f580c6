#pragma once
// mao-vdif: the correlator's VDIF stream on the command line.
//   record   --listen ADDR:PORT [--group G [--interface I]] --out FILE [--duration S]
//            raw datagrams to FILE (format: correlator/record_file.hpp); port 0
//            binds an ephemeral port; prints "listening on ADDR:PORT" first.
//   replay   FILE --to ADDR:PORT [--speed X]
//            sends the recorded datagrams at the recorded pace (X times faster).
//   emulate  --to ADDR:PORT [--pattern "c t r b l"] [--feeds c,t,r,b,l]
//            [--integration-ms 10] (--epl c=0.001,t=... | --epl-csv FILE)
//            [--snr 100] [--seed 1] [--duration 10] [--thread-id 0] [--feed-origin-ns 0]
//            the correlator emulator: spectra of the given EPLs in real time,
//            the spectrum of sample time t sent when its integration ends.
// Destinations must be loopback unless --allow-remote. Exit codes: 0 done,
// 1 runtime failure (socket, file I/O), 2 bad input (named in the message).

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace mao::vdif_tool {

int run_mao_vdif(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

// "c=0.001,t=-0.002" -> one EPL per feed (metres; feeds not named are 0).
// Throws std::invalid_argument naming the bad entry.
std::vector<double> parse_epl_list(const std::string& text, const std::vector<std::string>& feeds);

// EPL time series from CSV text: a header "time_s,<feed>,<feed>..." (feeds in
// any order, each known, missing ones 0), then rows of numbers with strictly
// increasing time_s (seconds from the start of the emulation). Between rows
// linear, before the first and after the last row held.
class EplSeries {
 public:
  EplSeries() = default;
  static EplSeries constant(std::vector<double> epl);
  // Throws std::invalid_argument with "<source>:<line>: ..." messages.
  static EplSeries parse_csv(const std::string& text, const std::vector<std::string>& feeds, const std::string& source);
  void at(double t_s, std::vector<double>& epl) const;
  std::size_t rows() const noexcept { return times_.size(); }

 private:
  std::vector<double> times_;
  std::vector<std::vector<double>> values_;
};

}  // namespace mao::vdif_tool
