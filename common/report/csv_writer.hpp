#pragma once
// run.csv: one row per controller step (mao-sim) or per joined EPL sample
// (mao-record), columns
//   t,w1..wm,y1..ym,g1..gm,q1..qm,xi1..xin,v1..vn,ut1..utn,u1..un,p1..pn
// (q = q_hat = y - g, ut = u_tilde), written through CsvFile (csv_file.hpp):
// numbers in the shortest form that reads back to the same double.

#include <filesystem>
#include <string>
#include <vector>

#include "report/csv_file.hpp"
#include "sim/batch_simulator.hpp"

namespace mao::report {

std::string run_csv_header(Eigen::Index radiators, Eigen::Index axes);

// One run.csv row; vectors of m (w, y, g, q) and n (xi .. p) entries.
struct RunRow {
  double t_s = 0.0;
  std::vector<double> w, y, g, q, xi, v, ut, u, p;
};

class RunCsvWriter {
 public:
  // Creates the file and writes the header. Throws std::runtime_error naming
  // the path when it cannot be created.
  RunCsvWriter(const std::filesystem::path& path, Eigen::Index radiators, Eigen::Index axes);

  void write(const sim::SimulationSample& sample);
  void write(const RunRow& row);  // its vectors have this writer's m and n entries
  void flush() { file_.flush(); }
  // Flushes and closes; throws std::runtime_error on a write error.
  void close() { file_.close(); }

 private:
  CsvFile file_;
  Eigen::Index m_, n_;
  std::string line_;
};

}  // namespace mao::report
