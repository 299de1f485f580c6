#include "correlator/record_file.hpp"

#include <algorithm>
#include <stdexcept>

namespace mao::correlator {

namespace {

void put_le(std::ostream& out, std::uint64_t v, int bytes) {
  char b[8];
  for (int i = 0; i < bytes; ++i) b[i] = static_cast<char>((v >> (8 * i)) & 0xff);
  out.write(b, bytes);
}

std::uint64_t get_le(const unsigned char* b, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= static_cast<std::uint64_t>(b[i]) << (8 * i);
  return v;
}

}  // namespace

void write_record_magic(std::ostream& out) { out.write(kRecordMagic.data(), kRecordMagic.size()); }

void write_record(std::ostream& out, std::int64_t receive_time_ns, const std::uint8_t* data, std::uint32_t length) {
  put_le(out, static_cast<std::uint64_t>(receive_time_ns), 8);
  put_le(out, length, 4);
  out.write(reinterpret_cast<const char*>(data), length);
}

RecordReader::RecordReader(std::istream& in) : in_(in) {
  std::array<char, 8> magic{};
  in_.read(magic.data(), magic.size());
  if (in_.gcount() != static_cast<std::streamsize>(magic.size()) || magic != kRecordMagic) {
    throw std::runtime_error("not a mao-vdif recording (the file does not start with \"MAOVDIF\\x01\")");
  }
}

RecordReader::Next RecordReader::next(Record& record) {
  unsigned char head[12];
  in_.read(reinterpret_cast<char*>(head), sizeof head);
  if (in_.gcount() == 0) return Next::kEnd;
  if (in_.gcount() != static_cast<std::streamsize>(sizeof head)) return Next::kTruncated;
  record.receive_time_ns = static_cast<std::int64_t>(get_le(head, 8));
  const auto length = static_cast<std::uint32_t>(get_le(head + 8, 4));
  if (length > kMaxRecordLength) return Next::kBadLength;
  record.bytes.resize(length);
  in_.read(reinterpret_cast<char*>(record.bytes.data()), length);
  if (in_.gcount() != static_cast<std::streamsize>(length)) return Next::kTruncated;
  return Next::kRecord;
}

}  // namespace mao::correlator
