#include "record_core.hpp"

#include "dds_layer/names.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <type_traits>


namespace mao::record {

namespace {

using dds_layer::name;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kDisturbanceHistory = 1024;

template <std::size_t N>
std::string_view text(const char (&field)[N]) {
  return std::string_view(field, strnlen(field, N));
}

using report::append_number;
using report::append_text;

template <class I>
void append_integer(std::string& line, I value) {
  if constexpr (std::is_signed_v<I>) {
    report::append_integer(line, static_cast<std::int64_t>(value));
  } else {
    report::append_unsigned(line, static_cast<std::uint64_t>(value));
  }
}

void append_value(std::string& line, double v) { append_number(line, v); }
void append_value(std::string& line, bool v) { line.push_back(v ? '1' : '0'); }
// Saturation as its number (0 none, 1 at +u_bar, 2 at -u_bar): a numeric column.
void append_value(std::string& line, mao_msg_Saturation v) { append_integer(line, static_cast<int>(v)); }
template <class I, std::enable_if_t<std::is_integral_v<I>, int> = 0>
void append_value(std::string& line, I v) {
  append_integer(line, v);
}

// Visitors over a sample's fields, in IDL order (fields() below).
class FieldNameVisitor {
 public:
  template <class V>
  void scalar(const char* field, const V&) {
    names.emplace_back(field);
  }
  void label(const char* field, std::string_view) { names.emplace_back(field); }
  template <class E, std::size_t N>
  void array(const char* field, const E (&)[N], std::size_t) {
    names.emplace_back(field);
  }
  std::vector<std::string> names;
};

class HeaderVisitor {
 public:
  explicit HeaderVisitor(std::vector<std::size_t>& counts) : counts_(counts) {}
  template <class V>
  void scalar(const char* field, const V&) {
    add(field);
  }
  void label(const char* field, std::string_view) { add(field); }
  template <class E, std::size_t N>
  void array(const char* field, const E (&)[N], std::size_t count) {
    count = std::min(count, N);
    counts_.push_back(count);
    for (std::size_t i = 1; i <= count; ++i) add(std::string(field) + std::to_string(i));
  }
  std::string line = "receive_time_ns";

 private:
  void add(const std::string& field) { line.append(",").append(field); }
  std::vector<std::size_t>& counts_;
};

class RowVisitor {
 public:
  RowVisitor(std::string& line, const std::vector<std::size_t>& counts) : line_(line), counts_(counts) {}
  template <class V>
  void scalar(const char*, const V& v) {
    line_.push_back(',');
    append_value(line_, v);
  }
  void label(const char*, std::string_view t) {
    line_.push_back(',');
    append_text(line_, t);
  }
  template <class E, std::size_t N>
  void array(const char*, const E (&a)[N], std::size_t) {
    const std::size_t count = next_ < counts_.size() ? counts_[next_] : 0;
    ++next_;
    for (std::size_t i = 0; i < count; ++i) {
      line_.push_back(',');
      append_value(line_, a[i]);
    }
  }

 private:
  std::string& line_;
  const std::vector<std::size_t>& counts_;
  std::size_t next_ = 0;
};

// fields(v, sample) for every IDL struct: its members in IDL order, each
// as v.scalar / v.label / v.array, written from idl/mao.idl at build time by
// record_fields_gen.cpp (the rules: record_core.hpp).
#include "record_fields.inc"

// Emits `sample` with its partner among `partners` (the first that `is_partner`
// accepts, taken out), or queues it in `waiting`; beyond `max_pending` the
// oldest waiting one is dropped and counted in `dropped`.
template <class Sample, class Partner, class IsPartner, class Emit>
void join_or_wait(const Sample& sample, std::deque<Partner>& partners, std::deque<Sample>& waiting,
                  IsPartner is_partner, Emit emit, std::size_t max_pending, std::uint64_t& dropped) {
  const auto it = std::find_if(partners.begin(), partners.end(), is_partner);
  if (it != partners.end()) {
    const Partner partner = *it;
    partners.erase(it);
    emit(partner);
    return;
  }
  waiting.push_back(sample);
  if (waiting.size() > max_pending) {
    waiting.pop_front();
    ++dropped;
  }
}

template <std::size_t N>
void assign(std::vector<double>& out, const double (&values)[N], std::size_t count) {
  out.assign(values, values + std::min(count, N));
}

}  // namespace

template <class T>
std::string CsvColumns<T>::header(const T& first) {
  array_counts.clear();
  HeaderVisitor v(array_counts);
  fields(v, first);
  return v.line;
}

template <class T>
std::vector<std::string> recorded_fields() {
  FieldNameVisitor v;
  fields(v, T{});
  return v.names;
}

template <class T>
void CsvColumns<T>::row(std::string& line, const T& sample, std::int64_t receive_ns) const {
  line.clear();
  append_integer(line, receive_ns);
  RowVisitor v(line, array_counts);
  fields(v, sample);
}

template <class T>
void TopicCsv<T>::write(const T& sample, std::int64_t receive_ns) {
  if (!file_) {
    file_.emplace(path_);
    file_->write_line(columns_.header(sample));
  }
  columns_.row(line_, sample, receive_ns);
  file_->write_line(line_);
  ++samples_;
}

#define MAO_RECORD_INSTANTIATE(T)                      \
  template std::vector<std::string> recorded_fields<T>(); \
  template struct CsvColumns<T>;                       \
  template class TopicCsv<T>;
MAO_RECORD_INSTANTIATE(mao_msg_EplMeasurement)
MAO_RECORD_INSTANTIATE(mao_msg_Fault)
MAO_RECORD_INSTANTIATE(mao_msg_Elevation)
MAO_RECORD_INSTANTIATE(mao_msg_HomologyCorrection)
MAO_RECORD_INSTANTIATE(mao_msg_Disturbance)
MAO_RECORD_INSTANTIATE(mao_msg_SubreflectorCommand)
MAO_RECORD_INSTANTIATE(mao_msg_SubreflectorState)
MAO_RECORD_INSTANTIATE(mao_msg_ControllerTelemetry)
MAO_RECORD_INSTANTIATE(mao_msg_ComponentStatus)
MAO_RECORD_INSTANTIATE(mao_msg_OperatorCommand)
MAO_RECORD_INSTANTIATE(mao_msg_OperatorAck)
MAO_RECORD_INSTANTIATE(mao_msg_Weather)
#undef MAO_RECORD_INSTANTIATE

RunJoiner::RunJoiner(std::string telescope_id, RowSink sink, std::size_t max_pending)
    : telescope_id_(std::move(telescope_id)), sink_(std::move(sink)), max_pending_(std::max<std::size_t>(1, max_pending)) {}

bool RunJoiner::mine(const char* telescope_id) const {
  return std::strncmp(telescope_id, telescope_id_.c_str(), sizeof(mao_msg_Name)) == 0;
}

void RunJoiner::on_epl(const mao_msg_EplMeasurement& s) {
  if (!mine(s.telescope_id)) return;
  if (!first_epl_time_ns_) first_epl_time_ns_ = s.source_time_ns;
  join_or_wait(
      s, pending_telemetry_, pending_epl_, [&](const auto& t) { return t.epl_sequence == s.sequence_number; },
      [&](const auto& t) { emit(s, t); }, max_pending_, unmatched_epl_);
}

void RunJoiner::on_telemetry(const mao_msg_ControllerTelemetry& s) {
  if (!mine(s.telescope_id)) return;
  join_or_wait(
      s, pending_epl_, pending_telemetry_, [&](const auto& e) { return e.sequence_number == s.epl_sequence; },
      [&](const auto& e) { emit(e, s); }, max_pending_, unmatched_telemetry_);
}

void RunJoiner::on_state(const mao_msg_SubreflectorState& s) {
  if (mine(s.telescope_id)) state_ = s;
}

void RunJoiner::on_disturbance(const mao_msg_Disturbance& s) {
  if (!mine(s.telescope_id)) return;
  disturbances_.push_back(s);
  if (disturbances_.size() > kDisturbanceHistory) disturbances_.pop_front();
}

void RunJoiner::finish() {
  unmatched_epl_ += pending_epl_.size();
  unmatched_telemetry_ += pending_telemetry_.size();
  pending_epl_.clear();
  pending_telemetry_.clear();
}

void RunJoiner::emit(const mao_msg_EplMeasurement& epl, const mao_msg_ControllerTelemetry& tm) {
  const std::size_t m = std::min<std::size_t>(epl.radiator_count, mao_msg_kMaxRadiators);
  const std::size_t n = std::min<std::size_t>(tm.axis_count, mao_msg_kMaxAxes);
  if (m == 0 || n == 0 || tm.radiator_count != epl.radiator_count ||
      (m_ != 0 && (m != m_ || n != n_))) {
    ++shape_mismatches_;
    return;
  }
  m_ = m;
  n_ = n;
  row_.t_s = static_cast<double>(epl.source_time_ns - *first_epl_time_ns_) * 1e-9;
  // The latest disturbance at or before the EPL time (they arrive in time order).
  const mao_msg_Disturbance* w = nullptr;
  for (auto it = disturbances_.rbegin(); it != disturbances_.rend(); ++it) {
    if (it->source_time_ns <= epl.source_time_ns) {
      w = &*it;
      break;
    }
  }
  if (w != nullptr && w->radiator_count == epl.radiator_count) {
    assign(row_.w, w->w_m, m);
  } else {
    row_.w.assign(m, kNaN);
  }
  assign(row_.y, epl.epl_m, m);
  assign(row_.g, tm.g_m, m);
  assign(row_.q, tm.q_hat_m, m);
  assign(row_.xi, tm.xi_hat_m, n);
  assign(row_.v, tm.v_m_times_s, n);
  assign(row_.ut, tm.u_tilde_m, n);
  assign(row_.u, tm.u_m, n);
  if (state_ && state_->axis_count == tm.axis_count) {
    assign(row_.p, state_->p_m, n);
  } else {
    row_.p.assign(n, kNaN);
  }
  ++rows_;
  if (sink_) sink_(row_);
}

void RunCsv::write(const RunRow& row) {
  if (!file_) file_.emplace(path_, static_cast<Eigen::Index>(row.y.size()), static_cast<Eigen::Index>(row.u.size()));
  file_->write(row);
}

}  // namespace mao::record
