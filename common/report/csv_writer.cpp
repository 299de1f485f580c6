#include "report/csv_writer.hpp"

namespace mao::report {

namespace {

void append_values(std::string& line, const Eigen::VectorXd& values, Eigen::Index count) {
  for (Eigen::Index i = 0; i < count; ++i) {
    line.push_back(',');
    append_number(line, values(i));
  }
}

void append_values(std::string& line, const std::vector<double>& values) {
  for (double v : values) {
    line.push_back(',');
    append_number(line, v);
  }
}

}  // namespace

std::string run_csv_header(Eigen::Index radiators, Eigen::Index axes) {
  std::string h = "t";
  auto group = [&h](const char* name, Eigen::Index count) {
    for (Eigen::Index i = 1; i <= count; ++i) h.append(",").append(name).append(std::to_string(i));
  };
  group("w", radiators);
  group("y", radiators);
  group("g", radiators);
  group("q", radiators);
  group("xi", axes);
  group("v", axes);
  group("ut", axes);
  group("u", axes);
  group("p", axes);
  return h;
}

RunCsvWriter::RunCsvWriter(const std::filesystem::path& path, Eigen::Index radiators, Eigen::Index axes)
    : file_(path), m_(radiators), n_(axes) {
  file_.write_line(run_csv_header(radiators, axes));
}

void RunCsvWriter::write(const sim::SimulationSample& s) {
  const auto& c = *s.control;
  line_.clear();
  append_number(line_, s.t_s);
  append_values(line_, s.w, m_);
  append_values(line_, s.y, m_);
  append_values(line_, s.g, m_);
  append_values(line_, c.q_hat, m_);
  append_values(line_, c.xi_hat, n_);
  append_values(line_, c.v, n_);
  append_values(line_, c.u_tilde, n_);
  append_values(line_, c.u, n_);
  append_values(line_, s.p, n_);
  file_.write_line(line_);
}

void RunCsvWriter::write(const RunRow& row) {
  line_.clear();
  append_number(line_, row.t_s);
  for (const auto* group : {&row.w, &row.y, &row.g, &row.q, &row.xi, &row.v, &row.ut, &row.u, &row.p}) {
    append_values(line_, *group);
  }
  file_.write_line(line_);
}

}  // namespace mao::report
