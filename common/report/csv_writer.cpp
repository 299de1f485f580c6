#include "report/csv_writer.hpp"

#include <charconv>
#include <stdexcept>

namespace mao::report {

namespace {
constexpr std::size_t kBufferBytes = 1 << 16;
constexpr std::size_t kMaxNumberChars = 32;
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

RunCsvWriter::RunCsvWriter(const std::filesystem::path& path, Eigen::Index radiators,
                           Eigen::Index axes)
    : path_(path), m_(radiators), n_(axes), buffer_(kBufferBytes) {
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) throw std::runtime_error("cannot create " + path.string());
  const std::string header = run_csv_header(radiators, axes) + "\n";
  if (std::fwrite(header.data(), 1, header.size(), file_) != header.size()) failed_ = true;
}

RunCsvWriter::~RunCsvWriter() {
  if (file_ != nullptr) {
    flush_buffer();
    std::fclose(file_);
  }
}

void RunCsvWriter::flush_buffer() {
  if (used_ == 0 || file_ == nullptr) return;
  if (std::fwrite(buffer_.data(), 1, used_, file_) != used_) failed_ = true;
  used_ = 0;
}

void RunCsvWriter::put(double value) {
  if (used_ + kMaxNumberChars + 1 > buffer_.size()) flush_buffer();
  char* begin = buffer_.data() + used_;
  // + 0.0 writes -0 as 0.
  const auto result = std::to_chars(begin, begin + kMaxNumberChars, value + 0.0);
  used_ += static_cast<std::size_t>(result.ptr - begin);
  buffer_[used_++] = ',';
}

void RunCsvWriter::write(const sim::SimulationSample& s) {
  const auto& c = *s.control;
  put(s.t_s);
  for (Eigen::Index i = 0; i < m_; ++i) put(s.w(i));
  for (Eigen::Index i = 0; i < m_; ++i) put(s.y(i));
  for (Eigen::Index i = 0; i < m_; ++i) put(s.g(i));
  for (Eigen::Index i = 0; i < m_; ++i) put(c.q_hat(i));
  for (Eigen::Index i = 0; i < n_; ++i) put(c.xi_hat(i));
  for (Eigen::Index i = 0; i < n_; ++i) put(c.v(i));
  for (Eigen::Index i = 0; i < n_; ++i) put(c.u_tilde(i));
  for (Eigen::Index i = 0; i < n_; ++i) put(c.u(i));
  for (Eigen::Index i = 0; i < n_; ++i) put(s.p(i));
  buffer_[used_ - 1] = '\n';  // the last separator ends the row
}

void RunCsvWriter::close() {
  if (file_ == nullptr) return;
  flush_buffer();
  const bool close_failed = std::fclose(file_) != 0;
  file_ = nullptr;
  if (failed_ || close_failed) throw std::runtime_error("error writing " + path_.string());
}

}  // namespace mao::report
