#pragma once
// The correlator's VDIF frame: codec for one UDP datagram (FACTS.md section 2).
//
// Frame = 1312 bytes: 32-byte VDIF header, 256-byte correlator header
// (opaque here; written as zeros), 1024 bytes of data = 256 complex values,
// each little-endian int16 real then int16 imaginary.
// Header words are little-endian uint32; bit ranges are half-open [start, stop):
//   word 0 [0,30)  seconds since the reference epoch; bit 30 legacy; bit 31 invalid
//   word 1 [0,24)  frame number within the second; [24,30) reference epoch
//                  (half-years since 2000-01, see utc_time.hpp)
//   word 2 [0,24)  frame length in 8-byte units (164); reported, not required
//   word 3 [16,26) thread id
//   word 4 [0,8)   integration length, ms (5 or 10); [16,24) channel block 1..64
// Block b holds channels 256 (b-1) .. 256 b - 1; 64 frames make one spectrum of
// 16384 channels. Frame number = 64 x sample number + (block - 1) (the decoder
// rejects any other pairing); sample time = epoch start + seconds +
// sample number x integration length. Channel k is at 16384 MHz + k MHz, valid
// for k < 8192 (below 24576 MHz).
//
// decode_frame never throws or allocates: it returns a DecodeResult with a
// named error.

#include <cstddef>
#include <cstdint>
#include <span>

namespace mao::correlator {

inline constexpr std::size_t kVdifHeaderBytes = 32;
inline constexpr std::size_t kCorrelatorHeaderBytes = 256;
inline constexpr std::size_t kDataOffset = kVdifHeaderBytes + kCorrelatorHeaderBytes;  // 288
inline constexpr std::size_t kChannelsPerFrame = 256;
inline constexpr std::size_t kDataBytes = kChannelsPerFrame * 4;  // 1024
inline constexpr std::size_t kFrameBytes = kDataOffset + kDataBytes;  // 1312
inline constexpr std::uint32_t kFrameLength8 = kFrameBytes / 8;     // 164
inline constexpr int kBlocksPerSpectrum = 64;
inline constexpr int kSpectrumChannels = kBlocksPerSpectrum * static_cast<int>(kChannelsPerFrame);  // 16384
inline constexpr double kChannel0Hz = 16384e6;
inline constexpr double kChannelWidthHz = 1e6;
inline constexpr int kValidChannels = 8192;  // channels below 24576 MHz
inline constexpr double kSpeedOfLight = 299792458.0;  // m/s

constexpr double channel_frequency_hz(int k) noexcept { return kChannel0Hz + k * kChannelWidthHz; }

enum class DecodeError : std::uint8_t {
  kNone = 0,
  kWrongSize,            // datagram is not 1312 bytes (size in DecodeResult::size)
  kInvalidFlag,          // word 0 bit 31 set: the correlator marked the frame invalid
  kLegacyHeader,         // word 0 bit 30 set: 16-byte legacy header, not this layout
  kBadIntegration,       // integration length not 5 or 10 ms
  kBadChannelBlock,      // channel block outside 1..64
  kFrameBlockMismatch,   // frame number mod 64 != block - 1
  kSampleBeyondSecond,   // sample number x integration >= 1 s
};
const char* to_string(DecodeError e) noexcept;

struct FrameHeader {
  std::uint32_t seconds = 0;         // since the reference epoch
  std::uint32_t frame_number = 0;    // within the second
  std::uint32_t ref_epoch = 0;       // 0..63
  std::uint32_t frame_length8 = 0;   // as written (164 expected)
  std::uint32_t thread_id = 0;       // 0..1023
  std::uint32_t integration_ms = 0;  // 5 or 10
  std::uint32_t channel_block = 0;   // 1..64
  bool invalid = false;
  bool legacy = false;

  std::uint32_t sample_number() const noexcept { return frame_number / kBlocksPerSpectrum; }
  // UTC ns of the sample (start of the integration).
  std::int64_t sample_time_ns() const noexcept;
};

struct DecodeResult {
  DecodeError error = DecodeError::kNone;
  std::size_t size = 0;  // the datagram's size
  FrameHeader header;    // fields as read (also on error, when the size allowed reading)
  bool ok() const noexcept { return error == DecodeError::kNone; }
};

// Reads and checks the header of one datagram. The data are not touched.
DecodeResult decode_frame(const std::uint8_t* data, std::size_t size) noexcept;
inline DecodeResult decode_frame(std::span<const std::uint8_t> bytes) noexcept {
  return decode_frame(bytes.data(), bytes.size());
}

// Reads channel i (0..255) of a frame of kFrameBytes: little-endian int16 pair.
void read_frame_value(const std::uint8_t* frame, std::size_t i, std::int16_t& re, std::int16_t& im) noexcept;

// Writes a complete frame: header words (frame length 164, bits outside the
// fields zero), zero correlator header, and 256 values from `iq` (re, im
// interleaved, 512 int16). `out` must hold kFrameBytes. The header is written as
// given (the encoder can produce bad frames for tests).
void encode_frame(const FrameHeader& header, const std::int16_t* iq, std::uint8_t* out) noexcept;

// VDIF time fields of a sample time: epoch, seconds, sample number.
struct SampleTime {
  std::uint32_t ref_epoch = 0;
  std::uint32_t seconds = 0;
  std::uint32_t sample_number = 0;
  bool ok = false;  // false: before 2000, past epoch 63, or not on an integration boundary
};
SampleTime sample_time_fields(std::int64_t t_ns, std::uint32_t integration_ms) noexcept;

}  // namespace mao::correlator
