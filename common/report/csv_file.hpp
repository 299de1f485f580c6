#pragma once
// The one CSV writer: a file written through a 64 KiB buffer, lines built
// with append_number / append_text. mao-sim's run.csv (csv_writer.hpp) and
// every file of mao-record (tools/mao_record/record_core.hpp) go through it.
//
// Numbers are written in the shortest form that reads back to the same double
// (std::to_chars), -0 as 0 and every NaN as "nan".

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

namespace mao::report {

// Appends `value` to `line` in the shortest round-trip form ("nan" for NaN).
void append_number(std::string& line, double value);
// Appends a decimal integer.
void append_integer(std::string& line, std::int64_t value);
void append_unsigned(std::string& line, std::uint64_t value);
// `text` as one CSV field: quoted (with "" for ") when it holds , " or a newline.
void append_text(std::string& line, std::string_view text);

class CsvFile {
 public:
  // Throws std::runtime_error naming the path when it cannot be created.
  explicit CsvFile(const std::filesystem::path& path);
  ~CsvFile();
  CsvFile(const CsvFile&) = delete;
  CsvFile& operator=(const CsvFile&) = delete;

  void write_line(std::string_view line);  // appends '\n'
  void flush();
  // Flushes and closes; throws std::runtime_error on a write error.
  void close();
  const std::filesystem::path& path() const noexcept { return path_; }

 private:
  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
  bool failed_ = false;
};

}  // namespace mao::report
