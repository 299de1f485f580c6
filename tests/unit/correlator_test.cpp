// mao_correlator without any network: the VDIF header against FACTS.md bit by
// bit on hand-written frames, the UTC epoch arithmetic against dates worked out
// by hand (and checked with Python's datetime), the assembler's handling of
// lost / duplicated / reordered / truncated / foreign datagrams, the feed
// pattern, and the EPL estimator on synthetic spectra of known EPL.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <iostream>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "correlator/backlog_gate.hpp"
#include "correlator/epl_estimator.hpp"
#include "correlator/feed_pattern.hpp"
#include "correlator/record_file.hpp"
#include "correlator/spectrum_assembler.hpp"
#include "correlator/stream_time_gate.hpp"
#include "correlator/synthesizer.hpp"
#include "correlator/utc_time.hpp"
#include "correlator/vdif.hpp"

namespace mao::correlator {
namespace {

constexpr std::int64_t kS = kNsPerSecond;
constexpr std::int64_t kMs = 1'000'000;

// ---------------------------------------------------------------- VDIF header

// A 1312-byte frame whose first 20 bytes are the given header bytes (words 0..4
// as little-endian byte sequences written out by hand), the rest zero.
std::vector<std::uint8_t> frame_from_hex(const std::array<std::uint8_t, 20>& header) {
  std::vector<std::uint8_t> f(kFrameBytes, 0);
  std::copy(header.begin(), header.end(), f.begin());
  return f;
}

// seconds 0x01234567, frame 321 (= 5 x 64 + 1: sample 5, block 2), epoch 48
// (2024-01-01), length 164 (0xA4), thread 677 (0x2A5), integration 10, block 2.
const std::array<std::uint8_t, 20> kGoodHeader{
    0x67, 0x45, 0x23, 0x01,   // word 0: seconds 0x01234567
    0x41, 0x01, 0x00, 0x30,   // word 1: frame 0x000141, epoch 0x30 in bits 24..29
    0xA4, 0x00, 0x00, 0x00,   // word 2: 164
    0x00, 0x00, 0xA5, 0x02,   // word 3: thread 0x2A5 << 16
    0x0A, 0x00, 0x02, 0x00};  // word 4: integration 10, block 2 << 16

TEST(VdifHeader, DecodesEveryFieldOfAHandWrittenFrame) {
  const auto frame = frame_from_hex(kGoodHeader);
  const DecodeResult sut = decode_frame(frame.data(), frame.size());
  ASSERT_TRUE(sut.ok()) << to_string(sut.error);
  EXPECT_EQ(sut.header.seconds, 0x01234567u);
  EXPECT_EQ(sut.header.frame_number, 321u);
  EXPECT_EQ(sut.header.ref_epoch, 48u);
  EXPECT_EQ(sut.header.frame_length8, 164u);
  EXPECT_EQ(sut.header.thread_id, 677u);
  EXPECT_EQ(sut.header.integration_ms, 10u);
  EXPECT_EQ(sut.header.channel_block, 2u);
  EXPECT_EQ(sut.header.sample_number(), 5u);
  // 2024-01-01T00:00:00Z = 1704067200 s; + 0x01234567 s = 1723155943 s; + 5 x 10 ms.
  EXPECT_EQ(sut.header.sample_time_ns(), 1723155943 * kS + 50 * kMs);
}

TEST(VdifHeader, NeighbouringBitsDoNotLeakIntoFields) {
  // Word 0: seconds all ones in [0,30) -> 2^30 - 1; bits 30/31 are flags.
  auto h = kGoodHeader;
  h[0] = 0xFF; h[1] = 0xFF; h[2] = 0xFF; h[3] = 0x3F;
  EXPECT_EQ(decode_frame(frame_from_hex(h)).header.seconds, (1u << 30) - 1);
  h[3] = 0x40;  // bits 0..23 and bit 30 (legacy) set
  {
    const auto r = decode_frame(frame_from_hex(h));
    EXPECT_EQ(r.header.seconds, 0xFFFFFFu);
    EXPECT_EQ(r.error, DecodeError::kLegacyHeader);
  }
  h[3] = 0x80;  // bits 0..23 and bit 31 (invalid) set
  {
    const auto r = decode_frame(frame_from_hex(h));
    EXPECT_EQ(r.header.seconds, 0xFFFFFFu);
    EXPECT_EQ(r.error, DecodeError::kInvalidFlag);
  }
  // Word 1: 0xC0FFFFFF: frame number all ones, bits 30/31 set (outside the epoch).
  h = kGoodHeader;
  h[4] = 0xFF; h[5] = 0xFF; h[6] = 0xFF; h[7] = 0xC0;
  EXPECT_EQ(decode_frame(frame_from_hex(h)).header.frame_number, 0xFFFFFFu);
  EXPECT_EQ(decode_frame(frame_from_hex(h)).header.ref_epoch, 0u);
  // 0x3F000000: epoch all ones (63), frame number 0.
  h[4] = 0x00; h[5] = 0x00; h[6] = 0x00; h[7] = 0x3F;
  EXPECT_EQ(decode_frame(frame_from_hex(h)).header.ref_epoch, 63u);
  EXPECT_EQ(decode_frame(frame_from_hex(h)).header.frame_number, 0u);
  // Word 2: bits above 24 (VDIF version, channels) are not the frame length.
  h = kGoodHeader;
  h[11] = 0xFF;
  EXPECT_EQ(decode_frame(frame_from_hex(h)).header.frame_length8, 164u);
  EXPECT_TRUE(decode_frame(frame_from_hex(h)).ok());
  // Word 3: bits 15 and 26 set around thread 0 -> 0: 0x04008000.
  h = kGoodHeader;
  h[12] = 0x00; h[13] = 0x80; h[14] = 0x00; h[15] = 0x04;
  EXPECT_EQ(decode_frame(frame_from_hex(h)).header.thread_id, 0u);
  // 0x03FF0000 -> thread 1023.
  h[13] = 0x00; h[14] = 0xFF; h[15] = 0x03;
  EXPECT_EQ(decode_frame(frame_from_hex(h)).header.thread_id, 1023u);
  // Word 4: 0x0102800A: integration 10 with bit 8 set is still 10; block 2 with
  // bits 15 and 24 set is still 2.
  h = kGoodHeader;
  h[16] = 0x0A; h[17] = 0x81; h[18] = 0x02; h[19] = 0x01;
  {
    const auto r = decode_frame(frame_from_hex(h));
    EXPECT_EQ(r.header.integration_ms, 10u);
    EXPECT_EQ(r.header.channel_block, 2u);
    EXPECT_TRUE(r.ok()) << to_string(r.error);
  }
}

TEST(VdifHeader, NamedErrors) {
  auto frame = frame_from_hex(kGoodHeader);
  {
    const auto r = decode_frame(frame.data(), 1311);
    EXPECT_EQ(r.error, DecodeError::kWrongSize);
    EXPECT_EQ(r.size, 1311u);
  }
  EXPECT_EQ(decode_frame(frame.data(), 7).error, DecodeError::kWrongSize);
  auto h = kGoodHeader;
  h[16] = 7;  // integration 7 ms
  EXPECT_EQ(decode_frame(frame_from_hex(h)).error, DecodeError::kBadIntegration);
  h[16] = 5;
  EXPECT_TRUE(decode_frame(frame_from_hex(h)).ok());
  h = kGoodHeader;
  h[18] = 0;  // block 0
  EXPECT_EQ(decode_frame(frame_from_hex(h)).error, DecodeError::kBadChannelBlock);
  h[18] = 65;
  EXPECT_EQ(decode_frame(frame_from_hex(h)).error, DecodeError::kBadChannelBlock);
  h[18] = 3;  // frame 321 is block 2, not 3
  EXPECT_EQ(decode_frame(frame_from_hex(h)).error, DecodeError::kFrameBlockMismatch);
  // Frame 6400 + 1 = sample 100, 100 x 10 ms = 1 s: beyond the second. 6401 = 0x1901.
  h = kGoodHeader;
  h[4] = 0x01; h[5] = 0x19;
  EXPECT_EQ(decode_frame(frame_from_hex(h)).error, DecodeError::kSampleBeyondSecond);
  h[16] = 5;  // at 5 ms, sample 100 is 0.5 s: fine
  EXPECT_TRUE(decode_frame(frame_from_hex(h)).ok());
}

TEST(VdifHeader, DataValuesAreLittleEndianInt16RealThenImaginary) {
  auto frame = frame_from_hex(kGoodHeader);
  // Value 0: re = 0x0102 = 258, im = 0xFFFE = -2; value 255 at the very end: re = -32768, im = 32767.
  frame[288] = 0x02; frame[289] = 0x01; frame[290] = 0xFE; frame[291] = 0xFF;
  frame[1308] = 0x00; frame[1309] = 0x80; frame[1310] = 0xFF; frame[1311] = 0x7F;
  std::int16_t re = 0, im = 0;
  read_frame_value(frame.data(), 0, re, im);
  EXPECT_EQ(re, 258);
  EXPECT_EQ(im, -2);
  read_frame_value(frame.data(), 255, re, im);
  EXPECT_EQ(re, -32768);
  EXPECT_EQ(im, 32767);
}

TEST(VdifHeader, EncoderWritesTheHandWrittenBytes) {
  FrameHeader h;
  h.seconds = 0x01234567;
  h.frame_number = 321;
  h.ref_epoch = 48;
  h.thread_id = 677;
  h.integration_ms = 10;
  h.channel_block = 2;
  std::vector<std::int16_t> iq(512, 0);
  iq[0] = 258;
  iq[1] = -2;
  std::vector<std::uint8_t> out(kFrameBytes, 0xEE);
  encode_frame(h, iq.data(), out.data());
  for (std::size_t i = 0; i < kGoodHeader.size(); ++i) EXPECT_EQ(out[i], kGoodHeader[i]) << "byte " << i;
  for (std::size_t i = 20; i < kDataOffset; ++i) ASSERT_EQ(out[i], 0) << "byte " << i;
  EXPECT_EQ(out[288], 0x02);
  EXPECT_EQ(out[289], 0x01);
  EXPECT_EQ(out[290], 0xFE);
  EXPECT_EQ(out[291], 0xFF);
}

// ------------------------------------------------------------------ UTC time

TEST(UtcTime, DaysFromCivilAgainstHandCountedDates) {
  EXPECT_EQ(days_from_civil(1970, 1, 1), 0);
  EXPECT_EQ(days_from_civil(1969, 12, 31), -1);
  EXPECT_EQ(days_from_civil(2000, 3, 1), 11017);   // 30 years incl. 7 leap days: 10957, + 31 + 29
  EXPECT_EQ(days_from_civil(1600, 2, 29), -135081);
  EXPECT_EQ(days_from_civil(2100, 3, 1), 47541);   // 2100 is not a leap year
  for (std::int64_t d : {-135081, -1, 0, 11017, 19723, 47541}) {
    const CivilDate c = civil_from_days(d);
    EXPECT_EQ(days_from_civil(c.year, c.month, c.day), d);
  }
  const CivilDate leap = civil_from_days(days_from_civil(2024, 2, 29));
  EXPECT_EQ(leap.year, 2024);
  EXPECT_EQ(leap.month, 2);
  EXPECT_EQ(leap.day, 29);
}

TEST(UtcTime, ReferenceEpochsAreHalfYearsFrom2000) {
  EXPECT_EQ(epoch_start_ns(0), 946684800 * kS);    // 2000-01-01
  EXPECT_EQ(epoch_start_ns(1), 962409600 * kS);    // 2000-07-01: + 182 days (leap year)
  EXPECT_EQ(epoch_start_ns(48), 1704067200 * kS);  // 2024-01-01
  EXPECT_EQ(epoch_start_ns(49), 1719792000 * kS);  // 2024-07-01
  EXPECT_EQ(epoch_start_ns(51), 1751328000 * kS);  // 2025-07-01: 2025-01-01 + 181 days
  EXPECT_EQ(epoch_start_ns(63), 1940630400 * kS);  // 2031-07-01
  EXPECT_EQ(epoch_containing(1719792000 * kS - 1), 48);
  EXPECT_EQ(epoch_containing(1719792000 * kS), 49);
}

TEST(UtcTime, FormatsIsoToTheMillisecondAndParsesBack) {
  // 2024-01-01 (1704067200 s) + 59 days is 29 February (31 in January, then 28).
  const std::int64_t t = (1704067200 + 59 * 86400 + 13 * 3600 + 7 * 60 + 9) * kS + 250 * kMs + 999;
  EXPECT_EQ(format_utc_ms(t), "2024-02-29T13:07:09.250Z");
  EXPECT_EQ(parse_utc_ns(format_utc_ms(t)), t - 999);
  EXPECT_EQ(format_utc_ms(0), "1970-01-01T00:00:00.000Z");
  EXPECT_EQ(format_utc_ms(-1), "1969-12-31T23:59:59.999Z");  // floors, as the VDIF times do
}

TEST(UtcTime, SampleTimeFieldsInvertTheHeaderTime) {
  const std::int64_t t = 1723155943 * kS + 50 * kMs;
  const SampleTime st = sample_time_fields(t, 10);
  ASSERT_TRUE(st.ok);
  EXPECT_EQ(st.ref_epoch, 49u);  // 2024-08: second half of 2024
  EXPECT_EQ(st.seconds, 1723155943u - 1719792000u);
  EXPECT_EQ(st.sample_number, 5u);
  EXPECT_FALSE(sample_time_fields(t + 1, 10).ok);  // not on an integration boundary
  EXPECT_FALSE(sample_time_fields(946684800 * kS - kS, 10).ok);  // 1999
}

// ----------------------------------------------------------------- assembler

// Frames of spectra whose value at channel k is re = k mod 30000 - 15000 +
// tag, im = -(k mod 977) - tag: every block distinct, and spectra told apart by tag.
struct TestStream {
  std::uint32_t integration_ms = 10;
  std::uint32_t thread_id = 0;
  std::int64_t t0 = 1709251200 * kS;  // 2024-03-01

  std::vector<std::uint8_t> frame(int spectrum, int block, std::int16_t tag = 0) const {
    const std::int64_t t = t0 + spectrum * static_cast<std::int64_t>(integration_ms) * kMs;
    const SampleTime st = sample_time_fields(t, integration_ms);
    FrameHeader h;
    h.seconds = st.seconds;
    h.ref_epoch = st.ref_epoch;
    h.frame_number = st.sample_number * 64 + static_cast<std::uint32_t>(block - 1);
    h.thread_id = thread_id;
    h.integration_ms = integration_ms;
    h.channel_block = static_cast<std::uint32_t>(block);
    std::vector<std::int16_t> iq(512);
    for (int i = 0; i < 256; ++i) {
      const int k = 256 * (block - 1) + i;
      iq[2 * i] = static_cast<std::int16_t>(k % 30000 - 15000 + tag);
      iq[2 * i + 1] = static_cast<std::int16_t>(-(k % 977) - tag);
    }
    std::vector<std::uint8_t> out(kFrameBytes);
    encode_frame(h, iq.data(), out.data());
    return out;
  }
  std::int64_t time(int spectrum) const { return t0 + spectrum * static_cast<std::int64_t>(integration_ms) * kMs; }
};

void expect_spectrum(const SpectrumView& s, std::int64_t time, std::int16_t tag) {
  EXPECT_EQ(s.time_ns, time);
  for (int k : {0, 1, 255, 256, 8191, 12345, 16383}) {
    EXPECT_EQ(s.iq[2 * k], static_cast<std::int16_t>(k % 30000 - 15000 + tag)) << "channel " << k;
    EXPECT_EQ(s.iq[2 * k + 1], static_cast<std::int16_t>(-(k % 977) - tag)) << "channel " << k;
  }
}

std::uint64_t outcomes(const AssemblerCounters& c) {
  return c.frames_accepted + c.duplicates + c.late + c.truncated + c.oversized + c.undecodable + c.foreign_thread +
         c.wrong_integration;
}

TEST(SpectrumAssembler, InOrderFramesMakeOneSpectrumOnTheLastBlock) {
  const TestStream stream;
  SpectrumAssembler sut;
  for (int b = 1; b <= 63; ++b) {
    const auto f = stream.frame(0, b);
    EXPECT_EQ(sut.push(f.data(), f.size()).status, PushStatus::kAccepted);
  }
  const auto last = stream.frame(0, 64);
  const PushResult r = sut.push(last.data(), last.size());
  ASSERT_EQ(r.status, PushStatus::kCompleted);
  ASSERT_NE(r.spectrum, nullptr);
  expect_spectrum(*r.spectrum, stream.time(0), 0);
  EXPECT_EQ(r.spectrum->integration_ms, 10u);
  EXPECT_EQ(sut.counters().spectra_completed, 1u);
  EXPECT_EQ(sut.in_flight(), 0u);
}

TEST(SpectrumAssembler, ReorderedInterleavedSpectraBothComplete) {
  const TestStream stream;
  std::vector<std::vector<std::uint8_t>> frames;
  for (int s = 0; s < 3; ++s)
    for (int b = 1; b <= 64; ++b) frames.push_back(stream.frame(s, b, static_cast<std::int16_t>(7 * s)));
  std::mt19937 rng(42);
  std::shuffle(frames.begin(), frames.end(), rng);
  SpectrumAssembler sut;
  std::vector<std::int64_t> delivered;
  for (const auto& f : frames) {
    const PushResult r = sut.push(f.data(), f.size());
    if (r.spectrum) {
      const int s = static_cast<int>((r.spectrum->time_ns - stream.t0) / (10 * kMs));
      expect_spectrum(*r.spectrum, stream.time(s), static_cast<std::int16_t>(7 * s));
      delivered.push_back(r.spectrum->time_ns);
    }
  }
  std::sort(delivered.begin(), delivered.end());
  EXPECT_EQ(delivered, (std::vector<std::int64_t>{stream.time(0), stream.time(1), stream.time(2)}));
  EXPECT_EQ(sut.counters().spectra_dropped, 0u);
}

TEST(SpectrumAssembler, DuplicatesAreCountedAndIgnored) {
  const TestStream stream;
  SpectrumAssembler sut;
  const auto b5 = stream.frame(0, 5);
  for (int b = 1; b <= 10; ++b) {
    const auto f = stream.frame(0, b);
    sut.push(f.data(), f.size());
  }
  EXPECT_EQ(sut.push(b5.data(), b5.size()).status, PushStatus::kDuplicate);
  int completed = 0;
  for (int b = 11; b <= 64; ++b) {
    const auto f = stream.frame(0, b);
    completed += sut.push(f.data(), f.size()).spectrum ? 1 : 0;
  }
  EXPECT_EQ(completed, 1);
  // The same block again after delivery: a duplicate, not a new spectrum.
  EXPECT_EQ(sut.push(b5.data(), b5.size()).status, PushStatus::kDuplicate);
  EXPECT_EQ(sut.counters().duplicates, 2u);
  EXPECT_EQ(sut.counters().spectra_completed, 1u);
  EXPECT_EQ(sut.in_flight(), 0u);
}

TEST(SpectrumAssembler, LostFrameDropsItsSpectrumWhenItLeavesTheWindow) {
  const TestStream stream;
  SpectrumAssembler sut(AssemblerConfig{.slots = 4});
  std::vector<std::int64_t> delivered;
  for (int s = 0; s < 10; ++s) {
    for (int b = 1; b <= 64; ++b) {
      if (s == 2 && b == 17) continue;  // lost
      const auto f = stream.frame(s, b);
      const PushResult r = sut.push(f.data(), f.size());
      if (r.spectrum) delivered.push_back(r.spectrum->time_ns);
    }
  }
  EXPECT_EQ(delivered.size(), 9u);
  EXPECT_EQ(std::count(delivered.begin(), delivered.end(), stream.time(2)), 0);
  // Spectrum 2 fell out when the 4th newer spectrum opened (window of 4 slots).
  EXPECT_EQ(sut.counters().spectra_dropped, 1u);
  // Its block arriving now is late.
  const auto late = stream.frame(2, 17);
  EXPECT_EQ(sut.push(late.data(), late.size()).status, PushStatus::kLate);
  EXPECT_EQ(sut.counters().late, 1u);
}

// Issue 24 item 14: a spectrum that arrives in two parts was counted lost
// in full (192 lost, none missing): its first half left the window as a
// partial spectrum (32 blocks counted lost), then the second half came late.
// Lost is the blocks never received: the late ones are late, not lost too,
// and a late block that comes again is a duplicate.
TEST(SpectrumAssembler, ABlockThatComesLateIsLateNotLost) {
  const TestStream stream;
  SpectrumAssembler sut(AssemblerConfig{.slots = 4, .deliver_partial = true});
  for (int b = 1; b <= 32; ++b) {
    const auto f = stream.frame(0, b);
    sut.push(f.data(), f.size());
  }
  for (int s = 1; s <= 4; ++s) {  // the 4th newer spectrum evicts spectrum 0, half received
    for (int b = 1; b <= 64; ++b) {
      const auto f = stream.frame(s, b);
      sut.push(f.data(), f.size());
    }
  }
  EXPECT_EQ(sut.counters().spectra_partial, 1u);
  EXPECT_EQ(sut.counters().frames_lost, 32u);  // as far as known when it left
  for (int b = 33; b <= 64; ++b) {
    const auto f = stream.frame(0, b);
    EXPECT_EQ(sut.push(f.data(), f.size()).status, PushStatus::kLate) << "block " << b;
  }
  EXPECT_EQ(sut.counters().late, 32u);
  EXPECT_EQ(sut.counters().frames_lost, 0u) << "every block of spectrum 0 did arrive";
  const auto again = stream.frame(0, 40);
  EXPECT_EQ(sut.push(again.data(), again.size()).status, PushStatus::kDuplicate);
  const auto held = stream.frame(0, 3);  // held when it left: a duplicate too
  EXPECT_EQ(sut.push(held.data(), held.size()).status, PushStatus::kDuplicate);
  EXPECT_EQ(sut.counters().late, 32u);
  EXPECT_EQ(sut.counters().frames_lost, 0u);
  EXPECT_EQ(sut.counters().duplicates, 2u);
}

TEST(SpectrumAssembler, WithDeliverPartialALostFrameGivesAPartialSpectrumThatSurvivesItsEviction) {
  // As above, but the spectrum with block 17 lost comes out incomplete when
  // the 4th newer spectrum opens, i.e. on the first frame of spectrum 6,
  // with its mask missing bit 16 and its data intact (that frame went into
  // the slot spectrum 2 left: the spare buffer holds spectrum 2's data).
  const TestStream stream;
  SpectrumAssembler sut(AssemblerConfig{.slots = 4, .deliver_partial = true});
  int partials = 0;
  for (int s = 0; s < 10; ++s) {
    for (int b = 1; b <= 64; ++b) {
      if (s == 2 && b == 17) continue;  // lost
      const auto f = stream.frame(s, b, static_cast<std::int16_t>(s));
      const PushResult r = sut.push(f.data(), f.size());
      if (r.partial) {
        ++partials;
        EXPECT_EQ(s, 6);
        EXPECT_EQ(b, 1);
        EXPECT_EQ(r.spectrum, nullptr);
        EXPECT_FALSE(r.partial->complete());
        EXPECT_EQ(r.partial->blocks, ~(std::uint64_t{1} << 16));
        expect_spectrum(*r.partial, stream.time(2), 2);  // channels 0, 1, 255, 256, ...: none in block 17
      }
      if (r.spectrum) {
        EXPECT_TRUE(r.spectrum->complete());
      }
    }
  }
  EXPECT_EQ(partials, 1);
  EXPECT_EQ(sut.counters().spectra_partial, 1u);
  EXPECT_EQ(sut.counters().spectra_dropped, 0u);
  EXPECT_EQ(sut.counters().frames_lost, 1u);
  EXPECT_EQ(sut.counters().spectra_completed, 9u);
  const auto late = stream.frame(2, 17);
  EXPECT_EQ(sut.push(late.data(), late.size()).status, PushStatus::kLate);
  // deliver_oldest() hands out what is in flight, oldest first: spectra 10 and 11, half sent.
  for (int s : {11, 10}) {
    for (int b = 1; b <= 32; ++b) {
      const auto f = stream.frame(s, b);
      sut.push(f.data(), f.size());
    }
  }
  EXPECT_TRUE(sut.in_flight_between(stream.time(10), stream.time(11)));
  EXPECT_FALSE(sut.in_flight_between(stream.time(0), stream.time(10)));
  const SpectrumView* first = sut.deliver_oldest();
  ASSERT_NE(first, nullptr);
  EXPECT_EQ(first->time_ns, stream.time(10));
  EXPECT_EQ(first->blocks, (std::uint64_t{1} << 32) - 1);
  const SpectrumView* second = sut.deliver_oldest();
  ASSERT_NE(second, nullptr);
  EXPECT_EQ(second->time_ns, stream.time(11));
  EXPECT_EQ(sut.deliver_oldest(), nullptr);
  EXPECT_EQ(sut.counters().spectra_partial, 3u);
}

TEST(SpectrumAssembler, OneFrameFromTheFarFutureDoesNotMakeEveryLaterFrameReordered) {
  // A frame 1000 s ahead, then the stream goes on in order: the reorder
  // reference re-anchors on the next frame (1000 s older: beyond the window
  // of 8 x 10 ms), so nothing is counted reordered; a frame older by less
  // than the window still is.
  const TestStream stream;
  SpectrumAssembler sut;
  TestStream future = stream;
  future.t0 += 1000 * kS;
  for (int b = 1; b <= 64; ++b) {
    const auto f = stream.frame(0, b);
    sut.push(f.data(), f.size());
  }
  const auto glitch = future.frame(0, 1);
  sut.push(glitch.data(), glitch.size());
  for (int b = 1; b <= 64; ++b) {
    const auto f = stream.frame(1, b);
    sut.push(f.data(), f.size());
  }
  EXPECT_EQ(sut.counters().reordered, 0u);
  const auto old = stream.frame(0, 5, 1);  // a duplicate: not stored, not counted reordered
  sut.push(old.data(), old.size());
  const auto f = stream.frame(2, 9);
  sut.push(f.data(), f.size());
  const auto g = stream.frame(2, 3);  // older than block 9 of the same spectrum: reordered
  sut.push(g.data(), g.size());
  EXPECT_EQ(sut.counters().reordered, 1u);
}

TEST(SpectrumAssembler, TruncatedOversizedGarbageAndForeignAreCountedAndSurvived) {
  const TestStream stream;
  SpectrumAssembler sut(AssemblerConfig{.thread_id = 3, .integration_ms = 10});
  TestStream ours = stream;
  ours.thread_id = 3;
  TestStream other_thread = stream;
  other_thread.thread_id = 4;
  TestStream five_ms = stream;
  five_ms.integration_ms = 5;
  five_ms.thread_id = 3;
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> byte(0, 255);
  std::vector<std::int64_t> delivered;
  int garbage = 0;
  for (int b = 1; b <= 64; ++b) {
    const auto f = ours.frame(0, b, 5);
    // Before every good frame, some rubbish.
    auto truncated = f;
    truncated.resize(1000);
    EXPECT_EQ(sut.push(truncated.data(), truncated.size()).status, PushStatus::kTruncated);
    auto oversized = f;
    oversized.resize(1400, 0);
    EXPECT_EQ(sut.push(oversized.data(), oversized.size()).status, PushStatus::kOversized);
    EXPECT_EQ(sut.push(f.data(), 0).status, PushStatus::kTruncated);
    std::vector<std::uint8_t> junk(kFrameBytes);
    for (auto& x : junk) x = static_cast<std::uint8_t>(byte(rng));
    const PushResult j = sut.push(junk.data(), junk.size());
    garbage += j.status == PushStatus::kUndecodable ? 1 : 0;
    const auto foreign = other_thread.frame(0, b);
    EXPECT_EQ(sut.push(foreign.data(), foreign.size()).status, PushStatus::kForeignThread);
    const auto wrong = five_ms.frame(1, b);
    EXPECT_EQ(sut.push(wrong.data(), wrong.size()).status, PushStatus::kWrongIntegration);
    const PushResult r = sut.push(f.data(), f.size());
    if (r.spectrum) {
      expect_spectrum(*r.spectrum, ours.time(0), 5);
      delivered.push_back(r.spectrum->time_ns);
    }
  }
  const AssemblerCounters& c = sut.counters();
  EXPECT_EQ(delivered.size(), 1u);
  EXPECT_EQ(c.truncated, 128u);
  EXPECT_EQ(c.oversized, 64u);
  EXPECT_GE(garbage, 60);  // random headers: almost surely undecodable (a valid one would need 5/10 ms and a matching block)
  EXPECT_EQ(c.undecodable, static_cast<std::uint64_t>(garbage));
  EXPECT_EQ(c.foreign_thread, 64u);
  EXPECT_EQ(c.wrong_integration, 64u);
  EXPECT_EQ(c.datagrams, 64u * 7u);
  EXPECT_EQ(outcomes(c), c.datagrams);  // every datagram has exactly one outcome
}

TEST(SpectrumAssembler, LocksToTheFirstIntegrationWhenNoneConfigured) {
  TestStream five;
  five.integration_ms = 5;
  TestStream ten;
  SpectrumAssembler sut;
  const auto a = five.frame(0, 1);
  const auto b = ten.frame(0, 2);
  sut.push(a.data(), a.size());
  EXPECT_EQ(sut.integration_ms(), 5u);
  EXPECT_EQ(sut.push(b.data(), b.size()).status, PushStatus::kWrongIntegration);
}

TEST(SpectrumAssembler, RejectsBadConfiguration) {
  EXPECT_THROW(SpectrumAssembler(AssemblerConfig{.slots = 1}), std::invalid_argument);
  EXPECT_THROW(SpectrumAssembler(AssemblerConfig{.integration_ms = 7}), std::invalid_argument);
}

// -------------------------------------------------------------- feed pattern

TEST(FeedPattern, StepsOncePerIntegrationFromTheOrigin) {
  const FeedPattern sut("c t x r  b l", {"c", "t", "r", "b", "l"});
  ASSERT_EQ(sut.length(), 6u);
  const std::int64_t origin = 1709251200 * kS + 3 * kMs;
  const std::int64_t T = 10 * kMs;
  EXPECT_EQ(sut.feed_at(origin, origin, T), 0);              // c
  EXPECT_EQ(sut.feed_at(origin + T - 1, origin, T), 0);      // still c
  EXPECT_EQ(sut.feed_at(origin + T, origin, T), 1);          // t
  EXPECT_EQ(sut.feed_at(origin + 2 * T, origin, T), FeedPattern::kSkip);
  EXPECT_EQ(sut.feed_at(origin + 3 * T, origin, T), 2);      // r
  EXPECT_EQ(sut.feed_at(origin + 5 * T + 9 * kMs, origin, T), 4);  // l
  EXPECT_EQ(sut.feed_at(origin + 6 * T, origin, T), 0);      // c again
  EXPECT_EQ(sut.feed_at(origin - 1, origin, T), 4);          // before the origin: the step before c is l
  EXPECT_EQ(sut.feed_at(origin - 6 * T, origin, T), 0);
  EXPECT_EQ(sut.occurrences(0), 1);
}

TEST(FeedPattern, ClearParseErrors) {
  const std::vector<std::string> names{"c", "t", "r", "b", "l"};
  try {
    FeedPattern("c t q b", names);
    FAIL() << "no error for an unknown feed";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'q'"), std::string::npos) << m;
    EXPECT_NE(m.find("position 3"), std::string::npos) << m;
    EXPECT_NE(m.find("c, t, r, b, l"), std::string::npos) << m;
  }
  EXPECT_THROW(FeedPattern("   ", names), std::invalid_argument);
  EXPECT_THROW(FeedPattern("x x", names), std::invalid_argument);
  EXPECT_THROW(FeedPattern("c", {"c", "x"}), std::invalid_argument);
  EXPECT_THROW(FeedPattern("c", {"c", "c"}), std::invalid_argument);
}

// ------------------------------------------------------------- EPL estimation

constexpr double kTwoPi = 2.0 * std::numbers::pi;

TEST(FitEpl, NoiselessPhasesPastHalfAWavelength) {
  // Bins 8 MHz apart over 19.5-22.5 GHz; phase 2 pi EPL f / c computed here.
  std::vector<double> f;
  for (int b = 0; b < 375; ++b) f.push_back(19.5e9 + 3.5e6 + 8e6 * b);
  for (double epl : {0.0, 0.001, -0.003, 0.0074, 0.012, 0.025, -0.025, 0.1, -0.35}) {
    std::vector<std::complex<double>> z;
    for (double fi : f) z.push_back(std::polar(3.0, kTwoPi * epl * fi / 299792458.0));
    const PhaseFit sut = fit_epl(z.data(), f.data(), f.size());
    EXPECT_NEAR(sut.epl_m, epl, 1e-9) << "EPL " << epl;
    EXPECT_LT(sut.residual_m, 1e-9);
  }
}

struct EplRun {
  std::vector<EplPeriod> periods;
};

// Spectra from t0 for `periods` EPL periods through the estimator; the
// synthesizer gets epl(t) per feed.
EplRun run_estimator(Synthesizer& synth, EplEstimator& sut, std::int64_t t0, int periods,
                     const std::function<std::array<double, 5>(std::int64_t)>& epl) {
  EplRun run;
  std::vector<std::int16_t> iq(2 * kSpectrumChannels);
  const std::int64_t T = synth.integration_ns();
  const std::int64_t n = periods * sut.config().period_ns / T;
  for (std::int64_t j = 0; j < n; ++j) {
    const std::int64_t t = t0 + j * T;
    const auto e = epl(t);
    synth.spectrum_iq(t, e, iq.data());
    SpectrumView view{t, 0, synth.config().integration_ms, iq.data()};
    if (sut.add(view)) run.periods.push_back(sut.result());
  }
  if (sut.flush()) run.periods.push_back(sut.result());
  return run;
}

const std::int64_t kT0 = 1709251200 * kS;  // 2024-03-01, on a 0.5 s boundary

TEST(EplEstimator, HighSnrRecoversKnownEplFarBelowEightMicrometres) {
  // Calibration period at EPL_cal, then the feeds jump to EPL_cal + d.
  const std::array<double, 5> cal{0.002, -0.001, 0.0, 0.004, 0.0005};
  const std::array<double, 5> d{0.001, -0.002, 0.012, 0.025, -0.0075};
  Synthesizer synth(SynthesizerConfig{.snr = 30.0, .seed = 11});
  EplEstimator sut(EplEstimatorConfig{});
  const auto run = run_estimator(synth, sut, kT0, 3, [&](std::int64_t t) {
    std::array<double, 5> e = cal;
    if (t >= kT0 + 500 * kMs)
      for (int i = 0; i < 5; ++i) e[static_cast<std::size_t>(i)] += d[static_cast<std::size_t>(i)];
    return e;
  });
  ASSERT_EQ(run.periods.size(), 3u);
  for (const FeedEpl& f : run.periods[0].feeds) {
    EXPECT_FALSE(f.valid);
    EXPECT_EQ(f.status, EplStatus::kNoCalibration);
    EXPECT_TRUE(f.bandpass_taken);
    EXPECT_EQ(f.spectra, 10);
  }
  // Tolerance 2.5 um: the expected standard error is ~0.45 um (per channel
  // phase noise 1/(30 sqrt 2) rad, 80 samples per bin, sqrt 2 for the
  // calibration, 375 bins at ~21 GHz: c/(2 pi) 0.0037 / 4.1e11 Hz), so 2.5 um
  // is > 5 sigma, and still a third of the prototype's 8 um.
  for (std::size_t p = 1; p < 3; ++p) {
    for (std::size_t i = 0; i < 5; ++i) {
      const FeedEpl& f = run.periods[p].feeds[i];
      EXPECT_TRUE(f.valid) << "period " << p << " feed " << i << ": " << to_string(f.status);
      EXPECT_NEAR(f.epl_m, d[i], 2.5e-6) << "period " << p << " feed " << i;
      EXPECT_LT(f.sigma_m, 1.0e-6);
      EXPECT_EQ(f.reference_ns, kT0 + 250 * kMs);
    }
  }
}

TEST(EplEstimator, ThroughFramesAndAssembler) {
  const std::array<double, 5> epl{0.0, 0.0, 0.0, 0.0, 0.0};
  Synthesizer synth(SynthesizerConfig{.integration_ms = 5, .snr = 50.0, .seed = 3});
  SpectrumAssembler assembler;
  EplEstimator sut(EplEstimatorConfig{});
  std::vector<std::uint8_t> frames(kSpectrumFrameBytes);
  std::vector<EplPeriod> periods;
  for (int j = 0; j < 200; ++j) {  // 1 s at 5 ms
    const std::int64_t t = kT0 + j * 5 * kMs;
    auto e = epl;
    if (t >= kT0 + 500 * kMs) e = {0.003, 0.009, -0.011, 0.0, 0.02};
    ASSERT_TRUE(synth.spectrum_frames(t, e, frames.data()));
    for (int b = 63; b >= 0; --b) {  // reversed order on the wire
      const PushResult r = assembler.push(frames.data() + b * kFrameBytes, kFrameBytes);
      if (r.spectrum && sut.add(*r.spectrum)) periods.push_back(sut.result());
    }
  }
  ASSERT_TRUE(sut.flush());
  periods.push_back(sut.result());
  ASSERT_EQ(periods.size(), 2u);
  EXPECT_EQ(assembler.counters().spectra_completed, 200u);
  const std::array<double, 5> expected{0.003, 0.009, -0.011, 0.0, 0.02};
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_TRUE(periods[1].feeds[i].valid);
    EXPECT_EQ(periods[1].feeds[i].spectra, 20);
    EXPECT_NEAR(periods[1].feeds[i].epl_m, expected[i], 2.5e-6);  // SNR 50, 20 spectra: sigma ~0.2 um
  }
}

TEST(EplEstimator, LowSnrDegradesGracefullyAndIsFlagged) {
  const std::array<double, 5> d{0.001, -0.002, 0.003, 0.012, 0.0};
  // SNR 1 per channel per spectrum: per-bin phase noise ~0.11 rad, standard
  // error ~13 um: still valid, error within 5 reported sigmas.
  {
    Synthesizer synth(SynthesizerConfig{.snr = 1.0, .seed = 5});
    EplEstimator sut(EplEstimatorConfig{});
    const auto run = run_estimator(synth, sut, kT0, 2, [&](std::int64_t t) {
      return t >= kT0 + 500 * kMs ? d : std::array<double, 5>{};
    });
    ASSERT_EQ(run.periods.size(), 2u);
    for (std::size_t i = 0; i < 5; ++i) {
      const FeedEpl& f = run.periods[1].feeds[i];
      EXPECT_TRUE(f.valid) << i << ": " << to_string(f.status) << " residual " << f.residual_m;
      EXPECT_GT(f.sigma_m, 3e-6);
      EXPECT_LT(f.sigma_m, 40e-6);
      EXPECT_NEAR(f.epl_m, d[i], 5 * f.sigma_m);
    }
  }
  // SNR 0.02: phases are nearly random; every feed flagged, values finite.
  {
    Synthesizer synth(SynthesizerConfig{.snr = 0.02, .seed = 6});
    EplEstimator sut(EplEstimatorConfig{});
    const auto run = run_estimator(synth, sut, kT0, 2, [&](std::int64_t t) {
      return t >= kT0 + 500 * kMs ? d : std::array<double, 5>{};
    });
    ASSERT_EQ(run.periods.size(), 2u);
    for (const FeedEpl& f : run.periods[1].feeds) {
      EXPECT_FALSE(f.valid);
      EXPECT_EQ(f.status, EplStatus::kResidualTooHigh);
      EXPECT_GT(f.residual_m, 1.0e-3);
      EXPECT_TRUE(std::isfinite(f.epl_m));
    }
  }
}

TEST(EplEstimator, TooFewSpectraAndSkippedSteps) {
  // Pattern "c x x x x t r b l" at 10 ms: c gets 0.5 s / 90 ms = 5 or 6 spectra.
  Synthesizer synth(SynthesizerConfig{.pattern = "c x x x x t r b l", .snr = 30.0});
  EplEstimator sut(EplEstimatorConfig{.pattern = "c x x x x t r b l", .min_spectra = 6});
  const auto run = run_estimator(synth, sut, kT0, 1, [](std::int64_t) { return std::array<double, 5>{}; });
  ASSERT_EQ(run.periods.size(), 1u);
  const EplPeriod& p = run.periods[0];
  // Steps 0..49 of the pattern from origin 0: kT0 / 10 ms = 170925120000 = 0 mod 9, so steps 0..49 mod 9.
  // c at 0,9,18,27,36,45 -> 6; t at 5,14,23,32,41 -> 5; skips: 4 x 5 + 4 (1..4 of the 6th cycle 46..49) = 24.
  EXPECT_EQ(p.feeds[0].spectra, 6);
  EXPECT_EQ(p.feeds[1].spectra, 5);
  EXPECT_EQ(p.skipped_spectra, 24);
  EXPECT_EQ(p.feeds[0].status, EplStatus::kNoCalibration);
  EXPECT_EQ(p.feeds[1].status, EplStatus::kTooFewSpectra);
  EXPECT_FALSE(p.feeds[1].valid);
}

TEST(EplEstimator, CalibrationRetakeChainedKeepsTheFirstReference) {
  // EPL ramps 2 mm/s on every feed; retake every 1 s, 0.5 s periods. The
  // average over period P of the ramp is at its middle, so the expected value is
  // 2 mm/s x (middle of P - middle of the calibration period), independent of the feed's offset.
  const double rate = 0.002;
  Synthesizer synth(SynthesizerConfig{.snr = 30.0, .seed = 9});
  EplEstimator sut(EplEstimatorConfig{.calibration_interval_ns = 1 * kS});
  const auto run = run_estimator(synth, sut, kT0, 8, [&](std::int64_t t) {
    const double x = rate * static_cast<double>(t - kT0) / kS;
    return std::array<double, 5>{x, x + 0.001, x - 0.01, x, x + 0.02};
  });
  ASSERT_EQ(run.periods.size(), 8u);
  for (std::size_t p = 1; p < 8; ++p) {
    for (std::size_t i = 0; i < 5; ++i) {
      const FeedEpl& f = run.periods[p].feeds[i];
      ASSERT_TRUE(f.valid);
      EXPECT_NEAR(f.epl_m, rate * 0.5 * static_cast<double>(p), 5e-6) << "period " << p << " feed " << i;
      EXPECT_EQ(f.reference_ns, kT0 + 250 * kMs);
      // Bandpass from periods 0, 2, 4, 6 (ends 0.5, 1.5, 2.5, 3.5 s: 1 s apart).
      EXPECT_EQ(f.bandpass_taken, p % 2 == 0) << "period " << p;
    }
  }
}

TEST(EplEstimator, CalibrationRetakeUnchainedMovesTheReference) {
  const double rate = 0.002;
  Synthesizer synth(SynthesizerConfig{.snr = 30.0, .seed = 10});
  EplEstimator sut(EplEstimatorConfig{.calibration_interval_ns = 1 * kS, .chain_calibrations = false});
  const auto run = run_estimator(synth, sut, kT0, 5, [&](std::int64_t t) {
    const double x = rate * static_cast<double>(t - kT0) / kS;
    return std::array<double, 5>{x, x, x, x, x};
  });
  ASSERT_EQ(run.periods.size(), 5u);
  // Period 1 and 2 against period 0; period 2 retakes; periods 3, 4 against period 2.
  const FeedEpl& p2 = run.periods[2].feeds[0];
  EXPECT_NEAR(p2.epl_m, 0.002, 5e-6);
  EXPECT_EQ(p2.reference_ns, kT0 + 250 * kMs);
  EXPECT_TRUE(p2.bandpass_taken);
  const FeedEpl& p3 = run.periods[3].feeds[0];
  EXPECT_NEAR(p3.epl_m, 0.001, 5e-6);
  EXPECT_EQ(p3.reference_ns, kT0 + 1250 * kMs);
  EXPECT_NEAR(run.periods[4].feeds[0].epl_m, 0.002, 5e-6);
}

TEST(EplEstimator, RejectsBadConfiguration) {
  EXPECT_THROW(EplEstimator(EplEstimatorConfig{.period_ns = 0}), std::invalid_argument);
  EXPECT_THROW(EplEstimator(EplEstimatorConfig{.bin_channels = 0}), std::invalid_argument);
  EXPECT_THROW(EplEstimator(EplEstimatorConfig{.min_frequency_hz = 22e9, .max_frequency_hz = 21e9}), std::invalid_argument);
  EXPECT_THROW(EplEstimator(EplEstimatorConfig{.max_frequency_hz = 25e9}), std::invalid_argument);
  EXPECT_THROW(EplEstimator(EplEstimatorConfig{.pattern = "c t z"}), std::invalid_argument);
  const EplEstimator sut(EplEstimatorConfig{});
  EXPECT_EQ(sut.first_channel(), 3116);  // 19.5 GHz - 16.384 GHz = 3116 MHz
  EXPECT_EQ(sut.bins(), 375u);           // 3000 channels / 8
  EXPECT_DOUBLE_EQ(sut.bin_frequency_hz()[0], 19.5035e9);
}

TEST(EplEstimator, PartialSpectraAreFittedOnTheBinsThatArrivedWithACoverageThreshold) {
  // Period 0 whole (the calibration); in periods 1 and 2 every spectrum of
  // feed r lacks channel block 18 (channels 4352..4607, inside the band's
  // 3116..6115 at 1 MHz per channel from 16384 MHz), and in period 2 every
  // spectrum of feed b lacks blocks 14..23 (channels 3328..5887: most of the band). Expected: r valid in both, within 2.5 um
  // of its EPL (the whole-spectrum tolerance of the test above: the missing
  // block costs 8.5 % of the bins), its coverage the share of bins clear of
  // block 31, computed here from the bin layout; b invalid in period 2 for
  // coverage, valid in period 1.
  const std::array<double, 5> d{0.001, -0.002, 0.012, 0.025, -0.0075};
  Synthesizer synth(SynthesizerConfig{.snr = 30.0, .seed = 11});
  EplEstimator sut(EplEstimatorConfig{});
  const auto channels_of_block = [](int block) { return std::pair{(block - 1) * 256, block * 256}; };
  const auto bins_clear_of = [&](int from_block, int to_block) {
    const int lo = channels_of_block(from_block).first, hi = channels_of_block(to_block).second;
    int clear = 0;
    for (std::size_t b = 0; b < sut.bins(); ++b) {
      const int first = sut.first_channel() + static_cast<int>(b) * 8, last = first + 7;
      clear += (last < lo || first >= hi) ? 1 : 0;
    }
    return clear;
  };
  const auto mask_without = [](int from_block, int to_block) {
    std::uint64_t m = ~std::uint64_t{0};
    for (int b = from_block; b <= to_block; ++b) m &= ~(std::uint64_t{1} << (b - 1));
    return m;
  };
  std::vector<std::int16_t> iq(2 * kSpectrumChannels);
  std::vector<EplPeriod> periods;
  for (std::int64_t j = 0; j < 150; ++j) {  // 3 periods of 0.5 s at 10 ms
    const std::int64_t t = kT0 + j * 10 * kMs;
    std::array<double, 5> e{};
    if (j >= 50) e = d;
    synth.spectrum_iq(t, e, iq.data());
    SpectrumView view{t, 0, 10, iq.data()};
    const int feed = sut.feed_of(view);
    if (j >= 50 && feed == 2) view.blocks = mask_without(18, 18);
    if (j >= 100 && feed == 3) view.blocks = mask_without(14, 23);
    if (sut.add(view)) periods.push_back(sut.result());
  }
  ASSERT_TRUE(sut.flush());
  periods.push_back(sut.result());
  ASSERT_EQ(periods.size(), 3u);
  const double r_coverage = static_cast<double>(bins_clear_of(18, 18)) / static_cast<double>(sut.bins());
  EXPECT_LT(r_coverage, 0.95);  // the block is in the band
  for (std::size_t p = 1; p < 3; ++p) {
    const FeedEpl& r = periods[p].feeds[2];
    EXPECT_TRUE(r.valid) << "period " << p << ": " << to_string(r.status);
    EXPECT_NEAR(r.epl_m, d[2], 2.5e-6) << "period " << p;
    EXPECT_DOUBLE_EQ(r.coverage, r_coverage) << "period " << p;
    EXPECT_EQ(r.spectra, 10);
    EXPECT_EQ(r.partial_spectra, 10);
    EXPECT_DOUBLE_EQ(periods[p].feeds[0].coverage, 1.0);
  }
  EXPECT_TRUE(periods[1].feeds[3].valid);
  const FeedEpl& b = periods[2].feeds[3];
  EXPECT_FALSE(b.valid);
  EXPECT_EQ(b.status, EplStatus::kLowCoverage);
  EXPECT_DOUBLE_EQ(b.coverage, static_cast<double>(bins_clear_of(14, 23)) / static_cast<double>(sut.bins()));
  EXPECT_LT(b.coverage, 0.5);
  EXPECT_EQ(sut.partial_total(), 20u + 10u);
}

// Issue 24 item 14: with 20 % of the datagrams lost, an EPL that changes
// within the period was biased by how fast it changes (an outside re-test:
// 0.44 um at 0.02 mm/s, 11.4 um at 0.5 mm/s, 30.8 um at 1.5 mm/s from the
// loss-free run): each channel block (32 bins) was summed over its own
// subset of spectra, so held the EPL at its own mean time. Here the five
// feeds ramp at 0.02, 0.2, 0.5, 1.0 and 1.5 mm/s; the lossy run drops each
// of a spectrum's 64 blocks with probability 0.2 (seeded); both runs see
// the same spectra otherwise (one synthesizer seed). Expected: the lossy
// run within 2 um of the loss-free one at every rate (measured: 0.27-0.56
// um; before the fix 0.52, 5.2, 6.9, 16.1 and 20.6 um), and the loss-free
// run at the truth, rate x
// k x 0.5 s from the calibration period, within 2.5 um (the whole-spectrum
// tolerance above).
TEST(EplEstimator, LossDoesNotBiasAnEplThatChangesWithinThePeriod) {
  const std::array<double, 5> rate{0.02e-3, 0.2e-3, 0.5e-3, 1.0e-3, 1.5e-3};  // m/s
  constexpr int kPeriods = 8;
  const auto run = [&](double loss) {
    Synthesizer synth(SynthesizerConfig{.snr = 30.0, .seed = 11});
    EplEstimator sut(EplEstimatorConfig{});
    std::mt19937_64 rng(77);
    std::bernoulli_distribution lost(loss);
    std::vector<std::int16_t> iq(2 * kSpectrumChannels);
    std::vector<EplPeriod> periods;
    for (std::int64_t j = 0; j < kPeriods * 50; ++j) {  // 10 ms spectra
      const std::int64_t t = kT0 + j * 10 * kMs;
      std::array<double, 5> e{};
      for (std::size_t i = 0; i < 5; ++i) e[i] = rate[i] * static_cast<double>(t - kT0) * 1e-9;
      synth.spectrum_iq(t, e, iq.data());
      SpectrumView view{t, 0, 10, iq.data()};
      for (int b = 0; b < 64; ++b) {
        if (lost(rng)) view.blocks &= ~(std::uint64_t{1} << b);
      }
      if (sut.add(view)) periods.push_back(sut.result());
    }
    if (sut.flush()) periods.push_back(sut.result());
    return periods;
  };
  const auto clean = run(0.0);
  const auto lossy = run(0.2);
  ASSERT_EQ(clean.size(), static_cast<std::size_t>(kPeriods));
  ASSERT_EQ(lossy.size(), static_cast<std::size_t>(kPeriods));
  std::array<double, 5> worst{};
  for (std::size_t k = 1; k < kPeriods; ++k) {
    for (std::size_t i = 0; i < 5; ++i) {
      const FeedEpl& c = clean[k].feeds[i];
      const FeedEpl& l = lossy[k].feeds[i];
      ASSERT_TRUE(c.valid && l.valid) << "period " << k << " feed " << i;
      EXPECT_GT(l.partial_spectra, 5) << "the loss did not reach feed " << i;
      EXPECT_NEAR(c.epl_m, rate[i] * 0.5 * static_cast<double>(k), 2.5e-6) << "period " << k << " feed " << i;
      EXPECT_NEAR(l.epl_m, c.epl_m, 2.0e-6) << "period " << k << " feed " << i << " at " << rate[i] * 1e3 << " mm/s";
      worst[i] = std::max(worst[i], std::abs(l.epl_m - c.epl_m));
    }
  }
  std::cout << "largest |lossy - loss-free| per feed (um):";
  for (double w : worst) std::cout << " " << w * 1e6;
  std::cout << "\n";
}

TEST(EplEstimator, APeriodIsHeldWhileTheAssemblerHoldsSpectraOfIt) {
  // With the assembler given, a period that ends while one of its spectra
  // is in flight (incomplete) stays pending; its partial spectrum, delivered
  // when it falls out of the window, is still counted in it, and settle()
  // closes it. Spectrum 49 (the last of period 0, feed l) lacks block 64
  // (outside the band); 8 slots, so it comes out on spectrum 57's first frame.
  Synthesizer synth(SynthesizerConfig{.snr = 30.0, .seed = 5});
  SpectrumAssembler assembler(AssemblerConfig{.deliver_partial = true});
  EplEstimator sut(EplEstimatorConfig{});
  std::vector<std::uint8_t> frames(kSpectrumFrameBytes);
  std::vector<EplPeriod> periods;
  const auto take = [&](const SpectrumView* s) {
    if (!s) return;
    if (sut.add(*s, &assembler)) periods.push_back(sut.result());
    if (sut.settle(assembler)) periods.push_back(sut.result());
  };
  for (int j = 0; j < 60; ++j) {
    const std::int64_t t = kT0 + j * 10 * kMs;
    ASSERT_TRUE(synth.spectrum_frames(t, std::array<double, 5>{}, frames.data()));
    for (int b = 0; b < 64; ++b) {
      if (j == 49 && b == 63) continue;
      const PushResult r = assembler.push(frames.data() + b * kFrameBytes, kFrameBytes);
      take(r.partial);
      take(r.spectrum);
      if (j < 57) {
        EXPECT_TRUE(periods.empty()) << "spectrum " << j;
      }
    }
  }
  ASSERT_EQ(periods.size(), 1u);
  EXPECT_EQ(periods[0].start_ns, kT0);
  EXPECT_TRUE(periods[0].whole);
  EXPECT_EQ(periods[0].feeds[4].spectra, 10);
  EXPECT_EQ(periods[0].feeds[4].partial_spectra, 1);
  EXPECT_EQ(sut.late_total(), 0u);
  EXPECT_FALSE(sut.current_whole());  // period 1 has spectra 50..59 of 50..99
}

// ------------------------------------------------------------ stream time gate

TEST(StreamTimeGate, RefusesTimesAheadOfTheClockAndNeverTakesThemAsTheReference) {
  // The stream's bound wide (10 s) so that only the clock's is tested.
  StreamTimeGate sut(TimeGateConfig{.max_ahead_of_clock_ns = 200 * kMs, .max_jump_ns = 10 * kS, .resync_spectra = 4});
  const std::int64_t t0 = kT0;
  EXPECT_EQ(sut.check(t0, t0 + 10 * kMs).verdict, TimeVerdict::kAccepted);  // establishes the stream's time
  for (int k = 0; k < 10; ++k) {  // the clock is the authority: no run of these resynchronises
    const TimeCheck c = sut.check(t0 + 1000 * kS + k * 5 * kMs, t0 + 10 * kMs + k * kMs);
    EXPECT_EQ(c.verdict, TimeVerdict::kAheadOfClock);
    EXPECT_EQ(c.off_ns, 1000 * kS + k * 4 * kMs - 10 * kMs);
  }
  EXPECT_EQ(sut.check(t0 + 5 * kMs, t0 + 20 * kMs).verdict, TimeVerdict::kAccepted);
  EXPECT_EQ(sut.stream_time_ns(), t0 + 5 * kMs);
  // 200 ms ahead is allowed, 201 ms not.
  EXPECT_EQ(sut.check(t0 + 220 * kMs, t0 + 20 * kMs).verdict, TimeVerdict::kAccepted);
  EXPECT_EQ(sut.check(t0 + 221 * kMs + 1, t0 + 20 * kMs).verdict, TimeVerdict::kAheadOfClock);
  EXPECT_EQ(sut.counters().ahead_of_clock, 11u);
  EXPECT_EQ(sut.counters().resyncs, 0u);
  EXPECT_THROW(StreamTimeGate(TimeGateConfig{.max_ahead_of_clock_ns = 0}), std::invalid_argument);
  EXPECT_THROW(StreamTimeGate(TimeGateConfig{.resync_spectra = 0}), std::invalid_argument);
}

TEST(StreamTimeGate, JudgesTheStreamByItsOwnTimeAdvancedByTheClock) {
  StreamTimeGate sut(TimeGateConfig{.max_ahead_of_clock_ns = 10 * kS, .max_jump_ns = 200 * kMs, .resync_spectra = 4});
  const std::int64_t t0 = kT0;
  EXPECT_TRUE(sut.check(t0, t0).accepted());
  // 2 s ahead of the stream, 5 ms of clock later: refused, by 2 s - 5 ms.
  const TimeCheck glitch = sut.check(t0 + 2 * kS, t0 + 5 * kMs);
  EXPECT_EQ(glitch.verdict, TimeVerdict::kAheadOfStream);
  EXPECT_EQ(glitch.off_ns, 2 * kS - 5 * kMs);
  EXPECT_EQ(sut.check(t0 + 5 * kMs, t0 + 5 * kMs).verdict, TimeVerdict::kAccepted);
  // A pause of 10 s, resuming in step with the clock: accepted at once.
  EXPECT_EQ(sut.check(t0 + 10 * kS, t0 + 10 * kS).verdict, TimeVerdict::kAccepted);
  // Reordered by 150 ms: within the bound; by 250 ms: behind the stream.
  EXPECT_EQ(sut.check(t0 + 10 * kS - 150 * kMs, t0 + 10 * kS).verdict, TimeVerdict::kAccepted);
  EXPECT_EQ(sut.stream_time_ns(), t0 + 10 * kS);  // an older spectrum does not move it back
  const TimeCheck behind = sut.check(t0 + 10 * kS - 250 * kMs, t0 + 10 * kS);
  EXPECT_EQ(behind.verdict, TimeVerdict::kBehindStream);
  EXPECT_EQ(behind.off_ns, -250 * kMs);
  EXPECT_EQ(sut.counters().off_stream, 2u);
}

TEST(StreamTimeGate, ResynchronisesOnTheFourthConsistentSpectrum) {
  StreamTimeGate sut(TimeGateConfig{.max_ahead_of_clock_ns = 10 * kS, .max_jump_ns = 200 * kMs, .resync_spectra = 4});
  const std::int64_t t0 = kT0, jump = 5 * kS, dt = 10 * kMs;
  EXPECT_TRUE(sut.check(t0, t0).accepted());
  // Two at the new time, then one at the old (a straggler) breaks the run.
  EXPECT_FALSE(sut.check(t0 + jump + dt, t0 + dt).accepted());
  EXPECT_FALSE(sut.check(t0 + jump + 2 * dt, t0 + 2 * dt).accepted());
  EXPECT_EQ(sut.check(t0 + 2 * dt, t0 + 2 * dt).verdict, TimeVerdict::kAccepted);
  // The same time over and over is not a stream: no resync.
  for (int k = 0; k < 6; ++k) EXPECT_FALSE(sut.check(t0 + jump + 3 * dt, t0 + 3 * dt).accepted());
  // Then the new time advancing: the 4th consecutive (counting the one above) resynchronises.
  EXPECT_FALSE(sut.check(t0 + jump + 4 * dt, t0 + 4 * dt).accepted());
  EXPECT_FALSE(sut.check(t0 + jump + 5 * dt, t0 + 5 * dt).accepted());
  EXPECT_EQ(sut.check(t0 + jump + 6 * dt, t0 + 6 * dt).verdict, TimeVerdict::kResynchronised);
  EXPECT_EQ(sut.stream_time_ns(), t0 + jump + 6 * dt);
  EXPECT_TRUE(sut.check(t0 + jump + 7 * dt, t0 + 7 * dt).accepted());
  EXPECT_EQ(sut.check(t0 + 8 * dt, t0 + 8 * dt).verdict, TimeVerdict::kBehindStream);  // the old time is off now
  EXPECT_EQ(sut.counters().resyncs, 1u);
  EXPECT_EQ(sut.counters().off_stream, 2u + 6u + 2u + 1u);
}

// ---------------------------------------------------------- recording format

TEST(RecordFile, RoundTripAndTruncation) {
  std::stringstream io;
  write_record_magic(io);
  const std::vector<std::uint8_t> a{1, 2, 3}, b(1312, 0xAB);
  write_record(io, 123456789012345, a.data(), 3);
  write_record(io, -5, b.data(), 1312);
  std::string bytes = io.str();
  EXPECT_EQ(bytes.size(), 8u + 12 + 3 + 12 + 1312);
  EXPECT_EQ(bytes.substr(0, 7), "MAOVDIF");
  std::istringstream in(bytes);
  RecordReader sut(in);
  Record r;
  ASSERT_EQ(sut.next(r), RecordReader::Next::kRecord);
  EXPECT_EQ(r.receive_time_ns, 123456789012345);
  EXPECT_EQ(r.bytes, a);
  ASSERT_EQ(sut.next(r), RecordReader::Next::kRecord);
  EXPECT_EQ(r.receive_time_ns, -5);
  EXPECT_EQ(r.bytes, b);
  EXPECT_EQ(sut.next(r), RecordReader::Next::kEnd);
  std::istringstream cut(bytes.substr(0, bytes.size() - 1));
  RecordReader sut2(cut);
  ASSERT_EQ(sut2.next(r), RecordReader::Next::kRecord);
  EXPECT_EQ(sut2.next(r), RecordReader::Next::kTruncated);
  std::istringstream not_ours("hello world");
  EXPECT_THROW(RecordReader{not_ours}, std::runtime_error);
}

// The backlog rule, worked by hand: periods of 100 ms from 0, stale bound
// 200 ms, resume at 100 ms of age (times in ms below, ns in the calls).
TEST(BacklogGate, DropsWhatCanOnlyMakeStalePeriodsUntilDataAreFreshAgain) {
  constexpr std::int64_t ms = 1'000'000;
  BacklogGate sut({200 * ms, 100 * ms, 100 * ms, 0});
  EXPECT_EQ(sut.period_end_ns(250 * ms), 300 * ms);
  EXPECT_EQ(sut.period_end_ns(300 * ms), 400 * ms);
  EXPECT_EQ(sut.period_end_ns(-50 * ms), 0);
  // Keeping: t = 1000 (period end 1100) at now 1300: 1300 - 1100 = 200, not > 200: kept.
  EXPECT_FALSE(sut.drop(1000 * ms, 1300 * ms));
  EXPECT_FALSE(sut.dropping());
  // t = 1000 at now 1301: its period is stale before it completes: dropped, a backlog begins.
  EXPECT_TRUE(sut.drop(1000 * ms, 1301 * ms));
  EXPECT_TRUE(sut.dropping());
  // Dropping: t = 1195 at now 1296 is 101 old (> 100): dropped, although its period could still be fresh.
  EXPECT_TRUE(sut.drop(1195 * ms, 1296 * ms));
  EXPECT_EQ(sut.last_dropped_ns(), 1195 * ms);
  EXPECT_EQ(sut.last_dropped_age_ns(), 101 * ms);
  // t = 1200 at now 1300 is 100 old: fresh, kept, dropping ends.
  EXPECT_FALSE(sut.drop(1200 * ms, 1300 * ms));
  EXPECT_FALSE(sut.dropping());
  EXPECT_FALSE(sut.drop(1205 * ms, 1305 * ms));  // kept as before (its period ends 1300: 5 ago)
  EXPECT_EQ(sut.counters().dropped, 2U);
  EXPECT_EQ(sut.counters().backlogs, 1U);
  EXPECT_EQ(sut.last_dropped_ns(), 1195 * ms);
}

TEST(BacklogGate, ATimeBehindTheStreamIsNotBacklogAndBadSettingsAreNamed) {
  constexpr std::int64_t ms = 1'000'000;
  BacklogGate sut({200 * ms, 100 * ms, 100 * ms, 0});
  // 5 s behind now, but before the stream's floor (a replayed time): left to the time gate.
  EXPECT_FALSE(sut.drop(5000 * ms, 10'000 * ms, 9800 * ms));
  EXPECT_EQ(sut.counters().dropped, 0U);
  // At the floor it is the stream's own backlog.
  EXPECT_TRUE(sut.drop(9800 * ms, 10'301 * ms, 9800 * ms));
  auto message = [](BacklogGateConfig c) -> std::string {
    try {
      BacklogGate g(c);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message({200 * ms, 100 * ms, 0, 0}).find("period_ns must be > 0, got 0"), std::string::npos);
  EXPECT_NE(message({0, 100 * ms, 100 * ms, 0}).find("stale_after_ns must be > 0"), std::string::npos);
  EXPECT_NE(message({200 * ms, 300 * ms, 100 * ms, 0}).find("resume_age_ns must be in (0, stale_after_ns 200000000], got 300000000"),
            std::string::npos);
  EXPECT_EQ(message({200 * ms, 200 * ms, 100 * ms, 0}), "");
}

}  // namespace
}  // namespace mao::correlator
