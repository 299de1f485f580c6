// libFuzzer target for everything in mao_correlator that parses bytes or text:
// the VDIF decoder, the spectrum assembler (fed the input as a stream of
// datagrams, plus mutated copies of a valid frame so the fuzzer reaches the
// folding paths), the estimator on whatever spectra complete, the sensor
// bridge's path (partial spectra, the stream time gate, periods held for
// stragglers), the recording reader and the feed pattern parser. Not built by CMake:
//   clang++ -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -I common -I /usr/include/eigen3 \
//     tests/fuzz/vdif_fuzz.cpp common/correlator/*.cpp -o /tmp/vdif_fuzz && /tmp/vdif_fuzz -max_total_time=60

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "correlator/epl_estimator.hpp"
#include "correlator/feed_pattern.hpp"
#include "correlator/record_file.hpp"
#include "correlator/spectrum_assembler.hpp"
#include "correlator/stream_time_gate.hpp"
#include "correlator/vdif.hpp"

using namespace mao::correlator;

namespace {

// A valid frame header for 2024-03-01, block 1 of sample 0, 10 ms.
std::vector<std::uint8_t> valid_frame() {
  std::vector<std::uint8_t> f(kFrameBytes, 0);
  const SampleTime st = sample_time_fields(1709251200LL * 1'000'000'000, 10);
  FrameHeader h;
  h.seconds = st.seconds;
  h.ref_epoch = st.ref_epoch;
  h.integration_ms = 10;
  h.channel_block = 1;
  std::vector<std::int16_t> iq(512, 100);
  encode_frame(h, iq.data(), f.data());
  return f;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // 1. The decoder on the raw input.
  const DecodeResult d = decode_frame(data, size);
  if (d.ok()) (void)d.header.sample_time_ns();

  // 2. The assembler: the input cut into datagrams by its own length bytes,
  //    and valid frames whose header words are overwritten from the input.
  static SpectrumAssembler assembler(AssemblerConfig{.slots = 3});
  static EplEstimator estimator(EplEstimatorConfig{.period_ns = 20'000'000, .calibration_interval_ns = 40'000'000,
                                                   .min_spectra = 1});
  static SpectrumAssembler lossy(AssemblerConfig{.slots = 3, .deliver_partial = true});
  static StreamTimeGate gate(TimeGateConfig{.max_ahead_of_clock_ns = 200'000'000, .max_jump_ns = 200'000'000, .resync_spectra = 2});
  static EplEstimator held(EplEstimatorConfig{.period_ns = 20'000'000, .calibration_interval_ns = 40'000'000,
                                              .min_spectra = 1, .min_coverage = 0.25});
  static const std::vector<std::uint8_t> base = valid_frame();
  std::vector<std::uint8_t> frame = base;
  std::size_t pos = 0;
  while (pos + 2 <= size) {
    const std::size_t len = (static_cast<std::size_t>(data[pos]) | (static_cast<std::size_t>(data[pos + 1]) << 8)) % 1400;
    pos += 2;
    const std::size_t take = std::min(len, size - pos);
    PushResult r;
    if (take >= 20 && (data[pos] & 1)) {
      // Header words 0..4 from the input on a valid frame, data kept.
      std::memcpy(frame.data(), data + pos, 20);
      r = assembler.push(frame.data(), frame.size());
    } else {
      r = assembler.push(data + pos, take);
    }
    if (r.spectrum && estimator.add(*r.spectrum)) (void)estimator.result().feeds.size();
    // The sensor bridge's path: partial spectra, the time gate (its clock
    // from the input too), the estimator holding a period for stragglers.
    {
      const PushResult p = lossy.push(take >= 20 && (data[pos] & 1) ? frame.data() : data + pos,
                                      take >= 20 && (data[pos] & 1) ? frame.size() : take);
      for (const SpectrumView* s : {p.partial, p.spectrum}) {
        if (!s) continue;
        const std::int64_t skew = take > 0 ? static_cast<std::int64_t>(data[pos]) - 128 : 0;
        const std::int64_t now = s->time_ns + skew * 10'000'000;
        const TimeCheck c = gate.check(s->time_ns, now);
        if (!c.accepted()) continue;
        if (c.verdict == TimeVerdict::kResynchronised) {
          while (held.flush()) (void)held.result().whole;
          held.restart_time();
        }
        if (held.add(*s, &lossy)) (void)held.result().feeds.size();
        if (held.settle(lossy)) (void)held.result().feeds.size();
      }
    }
    pos += take;
  }
  while (const SpectrumView* s = lossy.deliver_oldest()) {
    if (held.add(*s, &lossy)) (void)held.result().feeds.size();
    if (held.settle(lossy)) (void)held.result().feeds.size();
  }
  if (held.current_whole()) (void)held.flush();

  // 3. The recording reader.
  {
    std::string bytes(kRecordMagic.begin(), kRecordMagic.end());
    bytes.append(reinterpret_cast<const char*>(data), size);
    std::istringstream in(bytes);
    RecordReader reader(in);
    Record rec;
    for (int i = 0; i < 1000 && reader.next(rec) == RecordReader::Next::kRecord; ++i) {
      (void)assembler.push(rec.bytes.data(), rec.bytes.size());
    }
  }

  // 4. The feed pattern parser on the input as text.
  try {
    const FeedPattern p(std::string(reinterpret_cast<const char*>(data), std::min<std::size_t>(size, 256)),
                        {"c", "t", "r", "b", "l"});
    (void)p.feed_at(static_cast<std::int64_t>(size) * 977, -5, 10'000'000);
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
