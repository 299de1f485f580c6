#include "report/csv_file.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>

namespace mao::report {

namespace {
constexpr std::size_t kBufferBytes = 1 << 16;

template <class I>
void append_decimal(std::string& line, I value) {
  char buffer[24];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, value);
  line.append(buffer, r.ptr);
}
}  // namespace

void append_number(std::string& line, double value) {
  if (std::isnan(value)) {
    line.append("nan");
    return;
  }
  char buffer[32];
  // + 0.0 writes -0 as 0.
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, value + 0.0);
  line.append(buffer, r.ptr);
}

void append_integer(std::string& line, std::int64_t value) { append_decimal(line, value); }
void append_unsigned(std::string& line, std::uint64_t value) { append_decimal(line, value); }

void append_text(std::string& line, std::string_view t) {
  if (t.find_first_of(",\"\n\r") == std::string_view::npos) {
    line.append(t);
    return;
  }
  line.push_back('"');
  for (char c : t) {
    if (c == '"') line.push_back('"');
    line.push_back(c);
  }
  line.push_back('"');
}

CsvFile::CsvFile(const std::filesystem::path& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) throw std::runtime_error("cannot create " + path.string());
  std::setvbuf(file_, nullptr, _IOFBF, kBufferBytes);
}

CsvFile::~CsvFile() {
  if (file_ != nullptr) std::fclose(file_);
}

void CsvFile::write_line(std::string_view line) {
  if (file_ == nullptr) return;
  if (std::fwrite(line.data(), 1, line.size(), file_) != line.size() || std::fputc('\n', file_) == EOF) {
    failed_ = true;
  }
}

void CsvFile::flush() {
  if (file_ != nullptr && std::fflush(file_) != 0) failed_ = true;
}

void CsvFile::close() {
  if (file_ == nullptr) return;
  if (std::fflush(file_) != 0 || std::ferror(file_) != 0) failed_ = true;
  if (std::fclose(file_) != 0) failed_ = true;
  file_ = nullptr;
  if (failed_) throw std::runtime_error("error writing " + path_.string());
}

}  // namespace mao::report
