#include "correlator/vdif.hpp"

#include "correlator/utc_time.hpp"

namespace mao::correlator {

namespace {

std::uint32_t load_le32(const std::uint8_t* p) noexcept {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

void store_le32(std::uint8_t* p, std::uint32_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
  p[2] = static_cast<std::uint8_t>(v >> 16);
  p[3] = static_cast<std::uint8_t>(v >> 24);
}

// Bits [start, stop) of w.
constexpr std::uint32_t bits(std::uint32_t w, unsigned start, unsigned stop) noexcept {
  return (w >> start) & ((1u << (stop - start)) - 1u);
}
constexpr std::uint32_t field(std::uint32_t v, unsigned start, unsigned stop) noexcept {
  return (v & ((1u << (stop - start)) - 1u)) << start;
}

}  // namespace

const char* to_string(DecodeError e) noexcept {
  switch (e) {
    case DecodeError::kNone: return "ok";
    case DecodeError::kWrongSize: return "datagram is not 1312 bytes";
    case DecodeError::kInvalidFlag: return "VDIF invalid flag set";
    case DecodeError::kLegacyHeader: return "VDIF legacy (16-byte) header";
    case DecodeError::kBadIntegration: return "integration length not 5 or 10 ms";
    case DecodeError::kBadChannelBlock: return "channel block outside 1..64";
    case DecodeError::kFrameBlockMismatch: return "frame number inconsistent with channel block";
    case DecodeError::kSampleBeyondSecond: return "sample number beyond the second";
  }
  return "unknown decode error";
}

std::int64_t FrameHeader::sample_time_ns() const noexcept {
  return epoch_start_ns(static_cast<int>(ref_epoch)) + static_cast<std::int64_t>(seconds) * kNsPerSecond +
         static_cast<std::int64_t>(sample_number()) * integration_ms * 1'000'000;
}

DecodeResult decode_frame(const std::uint8_t* data, std::size_t size) noexcept {
  DecodeResult r;
  r.size = size;
  if (size < kVdifHeaderBytes) {
    r.error = DecodeError::kWrongSize;
    return r;
  }
  const std::uint32_t w0 = load_le32(data);
  const std::uint32_t w1 = load_le32(data + 4);
  const std::uint32_t w2 = load_le32(data + 8);
  const std::uint32_t w3 = load_le32(data + 12);
  const std::uint32_t w4 = load_le32(data + 16);
  FrameHeader& h = r.header;
  h.seconds = bits(w0, 0, 30);
  h.legacy = bits(w0, 30, 31) != 0;
  h.invalid = bits(w0, 31, 32) != 0;
  h.frame_number = bits(w1, 0, 24);
  h.ref_epoch = bits(w1, 24, 30);
  h.frame_length8 = bits(w2, 0, 24);
  h.thread_id = bits(w3, 16, 26);
  h.integration_ms = bits(w4, 0, 8);
  h.channel_block = bits(w4, 16, 24);
  if (size != kFrameBytes) r.error = DecodeError::kWrongSize;
  else if (h.invalid) r.error = DecodeError::kInvalidFlag;
  else if (h.legacy) r.error = DecodeError::kLegacyHeader;
  else if (h.integration_ms != 5 && h.integration_ms != 10) r.error = DecodeError::kBadIntegration;
  else if (h.channel_block < 1 || h.channel_block > kBlocksPerSpectrum) r.error = DecodeError::kBadChannelBlock;
  else if (h.frame_number % kBlocksPerSpectrum != h.channel_block - 1) r.error = DecodeError::kFrameBlockMismatch;
  else if (h.sample_number() * h.integration_ms >= 1000) r.error = DecodeError::kSampleBeyondSecond;
  return r;
}

void read_frame_value(const std::uint8_t* frame, std::size_t i, std::int16_t& re, std::int16_t& im) noexcept {
  const std::uint8_t* p = frame + kDataOffset + 4 * i;
  re = static_cast<std::int16_t>(static_cast<std::uint16_t>(p[0] | (p[1] << 8)));
  im = static_cast<std::int16_t>(static_cast<std::uint16_t>(p[2] | (p[3] << 8)));
}

void encode_frame(const FrameHeader& h, const std::int16_t* iq, std::uint8_t* out) noexcept {
  for (std::size_t i = 0; i < kDataOffset; ++i) out[i] = 0;
  store_le32(out, field(h.seconds, 0, 30) | (h.legacy ? 1u << 30 : 0u) | (h.invalid ? 1u << 31 : 0u));
  store_le32(out + 4, field(h.frame_number, 0, 24) | field(h.ref_epoch, 24, 30));
  store_le32(out + 8, field(h.frame_length8 != 0 ? h.frame_length8 : kFrameLength8, 0, 24));
  store_le32(out + 12, field(h.thread_id, 16, 26));
  store_le32(out + 16, field(h.integration_ms, 0, 8) | field(h.channel_block, 16, 24));
  std::uint8_t* p = out + kDataOffset;
  for (std::size_t i = 0; i < 2 * kChannelsPerFrame; ++i) {
    const auto v = static_cast<std::uint16_t>(iq[i]);
    p[2 * i] = static_cast<std::uint8_t>(v);
    p[2 * i + 1] = static_cast<std::uint8_t>(v >> 8);
  }
}

SampleTime sample_time_fields(std::int64_t t_ns, std::uint32_t integration_ms) noexcept {
  SampleTime s;
  if (integration_ms == 0) return s;
  const int epoch = epoch_containing(t_ns);
  if (epoch < 0 || epoch > 63) return s;
  const std::int64_t since = t_ns - epoch_start_ns(epoch);
  const std::int64_t in_second = floor_mod(since, kNsPerSecond);
  const std::int64_t integration_ns = static_cast<std::int64_t>(integration_ms) * 1'000'000;
  if (in_second % integration_ns != 0) return s;
  s.ref_epoch = static_cast<std::uint32_t>(epoch);
  s.seconds = static_cast<std::uint32_t>(floor_div(since, kNsPerSecond));
  s.sample_number = static_cast<std::uint32_t>(in_second / integration_ns);
  s.ok = s.seconds < (1u << 30);
  return s;
}

}  // namespace mao::correlator
