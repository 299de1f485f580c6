#pragma once
// mao-record's files, without DDS.
//
// - TopicCsv<T>: one CSV per topic, a header line then one row per sample:
//   receive_time_ns, then the fields of the IDL struct in order (see
//   recorded_fields below); arrays give
//   as many columns as the first sample's count (epl_m1..epl_mm, ...);
//   strings are quoted when they need it, enums by name. Lengths as on the
//   wire: SI metres. The writer's identity comes last where a judge of the
//   whole run needs it (mao-campaign: restarts, second instances): every
//   sample that carries writer_incarnation ends with it (a status with host,
//   pid, writer_incarnation).
// - RunJoiner: DIR/run.csv in mao-sim's column layout
//     t,w1..wm,y1..ym,g1..gm,q1..qm,xi1..xin,v1..vn,ut1..utn,u1..un,p1..pn
//   one row per EPL sample, written when the ControllerTelemetry with that
//   epl_sequence is there (in either arrival order):
//     t        = (EPL source_time_ns - the first EPL sample's) / 1e9, s
//     y        = EplMeasurement.epl_m
//     g, q     = ControllerTelemetry.g_m, q_hat_m (q = y - g - EPL offset)
//     xi, v, ut, u = ControllerTelemetry.xi_hat_m, v_m_times_s, u_tilde_m, u_m
//     w        = the latest Disturbance with source_time_ns <= the EPL time
//     p        = the latest SubreflectorState received
//   w and p are NaN ("nan") while none is known. An EPL sample (telemetry)
//   still unmatched after `max_pending` later ones is dropped and counted.
//   m and n are fixed by the first row; rows of another shape are dropped
//   and counted.
//   Numbers are written in the shortest form that reads back to the same double.
//
// Every file is written through common/report's CsvFile (report/csv_file.hpp).

#include <cstdint>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "mao.h"
#include "report/csv_file.hpp"
#include "report/csv_writer.hpp"

namespace mao::record {

// The fields of T that become columns, in column order, by column name (an
// array's name before its 1..count suffix): the IDL struct's fields in IDL
// order, writer_incarnation moved to the end, OperatorCommand.values and
// OperatorAck.values named "value". Written from idl/mao.idl at build time (record_fields_gen.cpp);
// tests/unit/record_fields_test.cpp reads the IDL on its own and checks.
template <class T>
std::vector<std::string> recorded_fields();

// The column header and row of one sample (receive_time_ns first). The header
// fixes the array column counts from `first`.
template <class T>
struct CsvColumns {
  std::vector<std::size_t> array_counts;
  std::string header(const T& first);
  void row(std::string& line, const T& sample, std::int64_t receive_ns) const;
};

// One topic's CSV, created on the first sample (so its header knows m / n).
template <class T>
class TopicCsv {
 public:
  explicit TopicCsv(std::filesystem::path path) : path_(std::move(path)) {}
  void write(const T& sample, std::int64_t receive_ns);
  void flush() {
    if (file_) file_->flush();
  }
  void close() {
    if (file_) file_->close();
  }
  std::uint64_t samples() const noexcept { return samples_; }
  const std::filesystem::path& path() const noexcept { return path_; }

 private:
  std::filesystem::path path_;
  std::optional<report::CsvFile> file_;
  CsvColumns<T> columns_;
  std::string line_;
  std::uint64_t samples_ = 0;
};

// One run.csv row (mao-sim's layout, report/csv_writer.hpp).
using RunRow = report::RunRow;

class RunJoiner {
 public:
  using RowSink = std::function<void(const RunRow&)>;

  // Only samples of `telescope_id` join. `sink` gets every row as it is made.
  RunJoiner(std::string telescope_id, RowSink sink, std::size_t max_pending = 8);

  void on_epl(const mao_msg_EplMeasurement& s);
  void on_telemetry(const mao_msg_ControllerTelemetry& s);
  void on_state(const mao_msg_SubreflectorState& s);
  void on_disturbance(const mao_msg_Disturbance& s);
  // Counts what is still waiting for its partner as unmatched.
  void finish();

  std::uint64_t rows() const noexcept { return rows_; }
  std::uint64_t unmatched_epl() const noexcept { return unmatched_epl_; }
  std::uint64_t unmatched_telemetry() const noexcept { return unmatched_telemetry_; }
  std::uint64_t shape_mismatches() const noexcept { return shape_mismatches_; }
  // m and n of the rows (0 before the first row).
  std::size_t radiators() const noexcept { return m_; }
  std::size_t axes() const noexcept { return n_; }

 private:
  bool mine(const char* telescope_id) const;
  void emit(const mao_msg_EplMeasurement& epl, const mao_msg_ControllerTelemetry& telemetry);

  std::string telescope_id_;
  RowSink sink_;
  std::size_t max_pending_;
  std::deque<mao_msg_EplMeasurement> pending_epl_;
  std::deque<mao_msg_ControllerTelemetry> pending_telemetry_;
  std::deque<mao_msg_Disturbance> disturbances_;  // the recent ones, by arrival
  std::optional<mao_msg_SubreflectorState> state_;
  std::optional<std::int64_t> first_epl_time_ns_;
  std::size_t m_ = 0, n_ = 0;
  RunRow row_;
  std::uint64_t rows_ = 0, unmatched_epl_ = 0, unmatched_telemetry_ = 0, shape_mismatches_ = 0;
};

// run.csv through report::RunCsvWriter, opened on the first row (header
// from its m and n).
class RunCsv {
 public:
  explicit RunCsv(std::filesystem::path path) : path_(std::move(path)) {}
  void write(const RunRow& row);
  void flush() {
    if (file_) file_->flush();
  }
  void close() {
    if (file_) file_->close();
  }
  bool opened() const noexcept { return file_.has_value(); }
  const std::filesystem::path& path() const noexcept { return path_; }

 private:
  std::filesystem::path path_;
  std::optional<report::RunCsvWriter> file_;
};

}  // namespace mao::record
