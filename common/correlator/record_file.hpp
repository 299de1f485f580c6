#pragma once
// The raw datagram recording written by `mao-vdif record` and read by
// `mao-vdif replay`.
//
// Format (all integers little-endian):
//   file   = magic record*
//   magic  = the 8 bytes "MAOVDIF" 0x01   (0x01 = format version 1)
//   record = receive_time_ns : int64   UTC ns (system clock) when received
//            length          : uint32  datagram size in bytes, 0..65535
//            bytes           : length bytes, the datagram as received
// A file ends after its last complete record; a partial record at the end
// (recorder killed mid-write) is reported as kTruncated.

#include <array>
#include <cstdint>
#include <istream>
#include <ostream>
#include <vector>

namespace mao::correlator {

inline constexpr std::array<char, 8> kRecordMagic{'M', 'A', 'O', 'V', 'D', 'I', 'F', '\x01'};
inline constexpr std::uint32_t kMaxRecordLength = 65535;

void write_record_magic(std::ostream& out);
void write_record(std::ostream& out, std::int64_t receive_time_ns, const std::uint8_t* data, std::uint32_t length);

struct Record {
  std::int64_t receive_time_ns = 0;
  std::vector<std::uint8_t> bytes;  // capacity reused between records
};

class RecordReader {
 public:
  enum class Next { kRecord, kEnd, kTruncated, kBadLength };

  // Reads the magic; throws std::runtime_error if it is not there.
  explicit RecordReader(std::istream& in);
  Next next(Record& record);

 private:
  std::istream& in_;
};

}  // namespace mao::correlator
