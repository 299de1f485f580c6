#include "campaign_record.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <functional>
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

// One row of a Table, its fields by column name; times onto the scenario clock.
class Row {
 public:
  Row(const Table& t, const std::vector<std::string>& row, double offset_ns) : t_(t), row_(row), offset_ns_(offset_ns) {}
  const std::string& text(const std::string& column) const { return at(row_, t_.column(column), t_); }
  bool has(const std::string& column) const { return t_.has(column); }
  std::uint64_t u64(const std::string& column) const { return unsigned_integer(text(column)); }
  std::int64_t i64(const std::string& column) const { return integer(text(column)); }
  double time(const std::string& column) const { return (static_cast<double>(i64(column)) - offset_ns_) * 1e-9; }
  std::vector<double> numbers(const std::string& array) const { return campaign::numbers(row_, t_.array(array), t_); }

 private:
  const Table& t_;
  const std::vector<std::string>& row_;
  double offset_ns_;
};

// Calls `each` for every row of `file` of telescope `telescope_id`; a file
// that is absent or empty (a topic never published) has none.
void each_row(const fs::path& file, const std::string& telescope_id, double offset_ns,
              const std::function<void(const Row&)>& each) {
  const Table t(file);
  if (!t.present() || t.rows().empty()) return;
  const auto tel = t.column("telescope_id");
  for (const auto& row : t.rows()) {
    if (at(row, tel, t) == telescope_id) each(Row(t, row, offset_ns));
  }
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

  each_row(dir / "mao_command.csv", telescope_id, off, [&](const Row& x) {
    r.commands.push_back({x.time("receive_time_ns"), x.time("source_time_ns"), x.u64("sequence_number"),
                          x.u64("epl_sequence"), x.u64("writer_incarnation"), x.numbers("u_m")});
  });
  each_row(dir / "mao_state.csv", telescope_id, off, [&](const Row& x) {
    r.states.push_back({x.time("receive_time_ns"), x.time("source_time_ns"), x.u64("command_sequence"),
                        x.u64("writer_incarnation"), x.numbers("p_m"), x.numbers("target_m"), x.text("holding") == "1"});
  });
  each_row(dir / "mao_telemetry.csv", telescope_id, off, [&](const Row& x) {
    r.telemetry.push_back({x.time("receive_time_ns"), x.time("source_time_ns"), x.u64("epl_sequence"),
                           x.u64("writer_incarnation"), x.text("mode"), x.numbers("u_m")});
  });
  each_row(dir / "mao_epl.csv", telescope_id, off, [&](const Row& x) {
    // mao-record's EPL columns have no writer incarnation (0: not known).
    EplSample e{x.time("receive_time_ns"), x.time("source_time_ns"), x.u64("sequence_number"), {},
                x.has("writer_incarnation") ? x.u64("writer_incarnation") : 0};
    for (const double v : x.numbers("valid")) e.valid.push_back(v == 1.0);
    r.epl.push_back(std::move(e));
  });
  each_row(dir / "mao_fault.csv", telescope_id, off, [&](const Row& x) {
    FaultAnnouncement a;
    a.t_rx = x.time("receive_time_ns");
    a.scenario_time_s = number(x.text("scenario_time_s"));
    a.id = x.text("fault_id");
    a.kind = x.text("kind");
    a.target = x.text("target");
    a.state = x.text("fault_state");
    a.start_s = number(x.text("start_s"));
    a.end_s = number(x.text("end_s"));
    r.announcements.push_back(std::move(a));
  });
  each_row(dir / "mao_status.csv", telescope_id, off, [&](const Row& x) {
    StatusSample s;
    s.t_rx = x.time("receive_time_ns");
    s.t_src = x.time("source_time_ns");
    s.component = x.text("service");
    s.state = x.text("state");
    s.reason = x.text("reason");
    s.input_late = x.text("input_late") == "1";
    s.deadline_misses = x.u64("deadline_misses");
    s.samples_in = x.u64("samples_in");
    s.samples_out = x.u64("samples_out");
    s.rejected = x.u64("rejected");
    s.detail = x.text("detail");
    s.host = x.text("host");
    s.pid = x.i64("pid");
    s.incarnation = x.u64("writer_incarnation");
    r.statuses.push_back(std::move(s));
  });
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
