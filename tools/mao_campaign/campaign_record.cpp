#include "campaign_record.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace mao::campaign {

namespace fs = std::filesystem;

std::string StatusSample::text() const {
  std::string s = "state=" + state + " input_late=" + (input_late ? "1" : "0");
  if (!reason.empty()) s += " reason=\"" + reason + "\"";
  if (!detail.empty()) s += " " + detail;
  return s;
}

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        field.push_back('"');
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field.push_back(c);
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(std::move(field));
      field.clear();
    } else if (c != '\r') {
      field.push_back(c);
    }
  }
  out.push_back(std::move(field));
  return out;
}

long long detail_counter(const std::string& detail, const std::string& key) {
  const std::string needle = key + "=";
  for (std::size_t at = detail.find(needle); at != std::string::npos; at = detail.find(needle, at + 1)) {
    if (at > 0 && !std::isspace(static_cast<unsigned char>(detail[at - 1])) && detail[at - 1] != '(' &&
        detail[at - 1] != ',') {
      continue;  // "xdropped=" is not "dropped="
    }
    const char* first = detail.data() + at + needle.size();
    const char* last = detail.data() + detail.size();
    unsigned long long value = 0;
    const auto [end, ec] = std::from_chars(first, last, value);
    if (ec == std::errc{} && end != first) return static_cast<long long>(value);
    return -1;
  }
  return -1;
}

namespace {

// A CSV file read by column name.
class Table {
 public:
  explicit Table(const fs::path& path) : path_(path) {
    std::ifstream in(path);
    if (!in) return;
    present_ = true;
    std::string line;
    if (!std::getline(in, line)) return;
    const auto names = split_csv_line(line);
    for (std::size_t i = 0; i < names.size(); ++i) columns_[names[i]] = i;
    while (std::getline(in, line)) {
      if (!line.empty()) rows_.push_back(split_csv_line(line));
    }
  }
  bool present() const { return present_; }
  const std::vector<std::vector<std::string>>& rows() const { return rows_; }
  std::size_t column(const std::string& name) const {
    const auto it = columns_.find(name);
    if (it == columns_.end()) throw std::runtime_error(path_.string() + ": no column '" + name + "'");
    return it->second;
  }
  bool has(const std::string& name) const { return columns_.count(name) != 0; }
  // name1..nameN present, in order.
  std::vector<std::size_t> array(const std::string& name) const {
    std::vector<std::size_t> out;
    for (int i = 1; has(name + std::to_string(i)); ++i) out.push_back(column(name + std::to_string(i)));
    return out;
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
  bool present_ = false;
  std::map<std::string, std::size_t> columns_;
  std::vector<std::vector<std::string>> rows_;
};

const std::string& at(const std::vector<std::string>& row, std::size_t i, const Table& t) {
  if (i >= row.size()) throw std::runtime_error(t.path().string() + ": a row with " + std::to_string(row.size()) + " fields");
  return row[i];
}

double number(const std::string& s) {
  if (s == "nan") return std::nan("");
  try {
    return std::stod(s);
  } catch (const std::exception&) {
    return std::nan("");
  }
}

std::int64_t integer(const std::string& s) {
  std::int64_t v = 0;
  std::from_chars(s.data(), s.data() + s.size(), v);
  return v;
}

std::uint64_t unsigned_integer(const std::string& s) {
  std::uint64_t v = 0;
  std::from_chars(s.data(), s.data() + s.size(), v);
  return v;
}

std::vector<double> numbers(const std::vector<std::string>& row, const std::vector<std::size_t>& cols, const Table& t) {
  std::vector<double> out;
  out.reserve(cols.size());
  for (const auto c : cols) out.push_back(number(at(row, c, t)));
  return out;
}

}  // namespace

Record read_record(const fs::path& dir, const std::string& telescope_id, double& offset_ns) {
  Record r;
  // The scenario clock from the player's own samples (lead-in, t = 0, left out).
  const Table dist(dir / "mao_disturbance.csv");
  std::vector<double> offsets;
  if (dist.present()) {
    const auto src = dist.column("source_time_ns"), st = dist.column("scenario_time_s"), tel = dist.column("telescope_id");
    for (const auto& row : dist.rows()) {
      if (at(row, tel, dist) != telescope_id) continue;
      const double ts = number(at(row, st, dist));
      if (ts > 0.0) offsets.push_back(number(at(row, src, dist)) - ts * 1e9);
    }
  }
  if (offsets.empty()) {
    throw std::runtime_error((dir / "mao_disturbance.csv").string() +
                             ": no disturbance sample of the scenario player: the scenario clock is unknown");
  }
  std::nth_element(offsets.begin(), offsets.begin() + static_cast<long>(offsets.size() / 2), offsets.end());
  offset_ns = offsets[offsets.size() / 2];
  const double off = offset_ns;
  const auto t_of = [off](const std::string& ns) { return (static_cast<double>(integer(ns)) - off) * 1e-9; };

  if (const Table t(dir / "mao_command.csv"); t.present() && !t.rows().empty()) {
    const auto rx = t.column("receive_time_ns"), src = t.column("source_time_ns"), seq = t.column("sequence_number"),
               eseq = t.column("epl_sequence"), inc = t.column("writer_incarnation"), tel = t.column("telescope_id");
    const auto u = t.array("u_m");
    for (const auto& row : t.rows()) {
      if (at(row, tel, t) != telescope_id) continue;
      r.commands.push_back({t_of(at(row, rx, t)), t_of(at(row, src, t)), unsigned_integer(at(row, seq, t)),
                            unsigned_integer(at(row, eseq, t)), unsigned_integer(at(row, inc, t)), numbers(row, u, t)});
    }
  }
  if (const Table t(dir / "mao_state.csv"); t.present() && !t.rows().empty()) {
    const auto rx = t.column("receive_time_ns"), src = t.column("source_time_ns"), cseq = t.column("command_sequence"),
               inc = t.column("writer_incarnation"), hold = t.column("holding"), tel = t.column("telescope_id");
    const auto p = t.array("p_m"), target = t.array("target_m");
    for (const auto& row : t.rows()) {
      if (at(row, tel, t) != telescope_id) continue;
      StateSample s;
      s.t_rx = t_of(at(row, rx, t));
      s.t_src = t_of(at(row, src, t));
      s.command_sequence = unsigned_integer(at(row, cseq, t));
      s.incarnation = unsigned_integer(at(row, inc, t));
      s.p = numbers(row, p, t);
      s.target = numbers(row, target, t);
      s.holding = at(row, hold, t) == "1";
      r.states.push_back(std::move(s));
    }
  }
  if (const Table t(dir / "mao_telemetry.csv"); t.present() && !t.rows().empty()) {
    const auto rx = t.column("receive_time_ns"), src = t.column("source_time_ns"), eseq = t.column("epl_sequence"),
               inc = t.column("writer_incarnation"), mode = t.column("mode"), tel = t.column("telescope_id");
    const auto u = t.array("u_m");
    for (const auto& row : t.rows()) {
      if (at(row, tel, t) != telescope_id) continue;
      r.telemetry.push_back({t_of(at(row, rx, t)), t_of(at(row, src, t)), unsigned_integer(at(row, eseq, t)),
                             unsigned_integer(at(row, inc, t)), at(row, mode, t), numbers(row, u, t)});
    }
  }
  if (const Table t(dir / "mao_epl.csv"); t.present() && !t.rows().empty()) {
    const auto rx = t.column("receive_time_ns"), src = t.column("source_time_ns"), seq = t.column("sequence_number"),
               tel = t.column("telescope_id");
    const auto valid = t.array("valid");
    for (const auto& row : t.rows()) {
      if (at(row, tel, t) != telescope_id) continue;
      EplSample e{t_of(at(row, rx, t)), t_of(at(row, src, t)), unsigned_integer(at(row, seq, t)), {}};
      for (const auto c : valid) e.valid.push_back(at(row, c, t) == "1");
      r.epl.push_back(std::move(e));
    }
  }
  if (const Table t(dir / "mao_status.csv"); t.present() && !t.rows().empty()) {
    const auto rx = t.column("receive_time_ns"), src = t.column("source_time_ns"), comp = t.column("component"),
               state = t.column("state"), reason = t.column("reason"), late = t.column("input_late"),
               misses = t.column("deadline_misses"), in = t.column("samples_in"), out = t.column("samples_out"),
               rej = t.column("rejected"), detail = t.column("detail"), host = t.column("host"), pid = t.column("pid"),
               inc = t.column("writer_incarnation"), tel = t.column("telescope_id");
    for (const auto& row : t.rows()) {
      if (at(row, tel, t) != telescope_id) continue;
      StatusSample s;
      s.t_rx = t_of(at(row, rx, t));
      s.t_src = t_of(at(row, src, t));
      s.component = at(row, comp, t);
      s.state = at(row, state, t);
      s.reason = at(row, reason, t);
      s.input_late = at(row, late, t) == "1";
      s.deadline_misses = unsigned_integer(at(row, misses, t));
      s.samples_in = unsigned_integer(at(row, in, t));
      s.samples_out = unsigned_integer(at(row, out, t));
      s.rejected = unsigned_integer(at(row, rej, t));
      s.detail = at(row, detail, t);
      s.host = at(row, host, t);
      s.pid = integer(at(row, pid, t));
      s.incarnation = unsigned_integer(at(row, inc, t));
      r.statuses.push_back(std::move(s));
    }
  }
  return r;
}

std::vector<SimPoint> read_sim_run(const fs::path& run_csv) {
  const Table t(run_csv);
  if (!t.present()) throw std::runtime_error(run_csv.string() + ": cannot be read (mao-sim's run.csv)");
  const auto time = t.column("t");
  const auto u = t.array("u");
  if (u.empty()) throw std::runtime_error(run_csv.string() + ": no u1.. columns");
  std::vector<SimPoint> out;
  out.reserve(t.rows().size());
  for (const auto& row : t.rows()) out.push_back({number(at(row, time, t)), numbers(row, u, t)});
  return out;
}

}  // namespace mao::campaign
