// mao_correlator throughput: frames decoded and folded into spectra per second
// (target >= 1e6 on one core), and the time to estimate the five EPLs of one
// 0.5 s period (target <= 1 ms), with and without folding the period's spectra in.

#include <benchmark/benchmark.h>

#include <array>
#include <vector>

#include "correlator/epl_estimator.hpp"
#include "correlator/spectrum_assembler.hpp"
#include "correlator/synthesizer.hpp"

namespace {

using namespace mao::correlator;

constexpr std::int64_t kT0 = 1709251200LL * 1'000'000'000;  // 2024-03-01
constexpr std::array<double, 5> kEpl{0.001, -0.002, 0.012, 0.025, 0.0};

void BM_DecodeAndFold(benchmark::State& state) {
  // 100 spectra (1 s at 10 ms) of frames; each pass rewrites the seconds
  // field so every pass is new data, not duplicates.
  Synthesizer synth(SynthesizerConfig{.snr = 30.0});
  constexpr int kSpectra = 100;
  std::vector<std::uint8_t> frames(kSpectra * kSpectrumFrameBytes);
  for (int j = 0; j < kSpectra; ++j) {
    synth.spectrum_frames(kT0 + j * 10'000'000LL, kEpl, frames.data() + j * kSpectrumFrameBytes);
  }
  SpectrumAssembler sut;
  std::uint32_t pass = 0;
  std::int64_t completed = 0;
  const std::uint32_t seconds0 = frames[0] | (frames[1] << 8) | (frames[2] << 16) | ((frames[3] & 0x3f) << 24);
  for (auto _ : state) {
    ++pass;
    const std::uint32_t s = seconds0 + pass;
    for (std::size_t f = 0; f < kSpectra * 64; ++f) {
      std::uint8_t* p = frames.data() + f * kFrameBytes;
      p[0] = static_cast<std::uint8_t>(s);
      p[1] = static_cast<std::uint8_t>(s >> 8);
      p[2] = static_cast<std::uint8_t>(s >> 16);
      p[3] = static_cast<std::uint8_t>((s >> 24) & 0x3f);
      const PushResult r = sut.push(p, kFrameBytes);
      completed += r.spectrum != nullptr;
      benchmark::DoNotOptimize(r);
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * kSpectra * 64);
  state.counters["spectra"] = static_cast<double>(completed);
  state.counters["dropped"] = static_cast<double>(sut.counters().spectra_dropped);
}
BENCHMARK(BM_DecodeAndFold)->Unit(benchmark::kMillisecond);

struct CalibratedEstimator {
  Synthesizer synth{SynthesizerConfig{.snr = 30.0}};
  EplEstimator estimator{EplEstimatorConfig{}};
  std::vector<std::vector<std::int16_t>> spectra;  // one 0.5 s period at 10 ms
  std::vector<SpectrumView> views;
  CalibratedEstimator() {
    for (int j = 0; j < 50; ++j) {
      spectra.emplace_back(2 * kSpectrumChannels);
      synth.spectrum_iq(kT0 + j * 10'000'000LL, kEpl, spectra.back().data());
      views.push_back(SpectrumView{kT0 + j * 10'000'000LL, 0, 10, spectra.back().data()});
    }
    fold();
    estimator.estimate(kT0, kT0 + 500'000'000);  // the calibration
  }
  void fold() {
    for (const auto& v : views) estimator.accumulate(estimator.feed_of(v), v);
  }
};

void BM_FoldAndEstimateFiveEpl(benchmark::State& state) {
  CalibratedEstimator c;
  for (auto _ : state) {
    c.fold();
    const EplPeriod& p = c.estimator.estimate(kT0, kT0 + 500'000'000);
    benchmark::DoNotOptimize(p.feeds.data());
  }
}
BENCHMARK(BM_FoldAndEstimateFiveEpl)->Unit(benchmark::kMicrosecond);

void BM_EstimateFiveEplOnly(benchmark::State& state) {
  CalibratedEstimator c;
  for (auto _ : state) {
    state.PauseTiming();
    c.fold();
    state.ResumeTiming();
    const EplPeriod& p = c.estimator.estimate(kT0, kT0 + 500'000'000);
    benchmark::DoNotOptimize(p.feeds.data());
  }
}
BENCHMARK(BM_EstimateFiveEplOnly)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
