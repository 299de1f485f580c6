#pragma once
// Writes a simulation run as CSV, one row per controller step, columns
//   t,w1..wm,y1..ym,g1..gm,q1..qm,xi1..xin,v1..vn,ut1..utn,u1..un,p1..pn
// (q = q_hat = y - g, ut = u_tilde). Numbers are written in the shortest form
// that reads back to the same double (std::to_chars).

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "sim/batch_simulator.hpp"

namespace mao::report {

std::string run_csv_header(Eigen::Index radiators, Eigen::Index axes);

class RunCsvWriter {
 public:
  // Throws std::runtime_error naming the path when it cannot be created.
  RunCsvWriter(const std::filesystem::path& path, Eigen::Index radiators, Eigen::Index axes);
  ~RunCsvWriter();
  RunCsvWriter(const RunCsvWriter&) = delete;
  RunCsvWriter& operator=(const RunCsvWriter&) = delete;

  void write(const sim::SimulationSample& sample);
  // Flushes and closes; throws std::runtime_error on a write error.
  void close();

 private:
  void put(double value);
  void flush_buffer();

  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
  Eigen::Index m_, n_;
  std::vector<char> buffer_;
  std::size_t used_ = 0;
  bool failed_ = false;
};

}  // namespace mao::report
