// Benchmarks of the control core and the batch simulator (Google Benchmark).
// Build type Release; figures are recorded in the README with the machine.
//   build-release/bin/mao_bench

#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>

#include "config/loader.hpp"
#include "report/csv_writer.hpp"
#include "sim/batch_simulator.hpp"

namespace {

using namespace mao;

// One AWPI step, m = 5, n = 2 (paper profile), alternating between an
// unsaturated and a saturating measurement so both paths are timed.
void BM_ControllerStep_5x2(benchmark::State& state) {
  const auto profile = config::load_profile("nobeyama45m-paper");
  control::AwpiController sut(profile.awpi_config());
  Eigen::VectorXd y_small = Eigen::VectorXd::Constant(5, 0.5);
  Eigen::VectorXd y_large = Eigen::VectorXd::Constant(5, 30.0);
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(5);
  bool flip = false;
  for (auto _ : state) {
    const auto& r = sut.step(flip ? y_large : y_small, g, 0.001);
    benchmark::DoNotOptimize(r.u.data());
    flip = !flip;
  }
}
BENCHMARK(BM_ControllerStep_5x2);

void BM_ControllerStep_7x3(benchmark::State& state) {
  control::AwpiConfig c;
  c.measurement_matrix = Eigen::MatrixXd::Random(7, 3);
  c.gains.integral = Eigen::VectorXd::Constant(3, 1.57);
  c.gains.proportional = Eigen::VectorXd::Constant(3, 0.316);
  c.saturation_limit = Eigen::VectorXd::Constant(3, 1.0);
  control::AwpiController sut(c);
  const Eigen::VectorXd y = Eigen::VectorXd::Random(7);
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(7);
  for (auto _ : state) benchmark::DoNotOptimize(sut.step(y, g, 0.001).u.data());
}
BENCHMARK(BM_ControllerStep_7x3);

// The 90 s paper scenario at 1 ms (90 001 steps) without output.
void BM_PaperScenario_NoOutput(benchmark::State& state) {
  const auto profile = config::load_profile("nobeyama45m-paper");
  const auto scenario = config::load_scenario("paper", profile);
  for (auto _ : state) {
    sim::BatchSimulator sut(profile, scenario, 0.001);
    double sum = 0.0;
    while (!sut.done()) sum += sut.advance().control->u(0);
    benchmark::DoNotOptimize(sum);
  }
  state.SetLabel("90001 steps");
}
BENCHMARK(BM_PaperScenario_NoOutput)->Unit(benchmark::kMillisecond);

// The same with every row written to run.csv.
void BM_PaperScenario_Csv(benchmark::State& state) {
  const auto profile = config::load_profile("nobeyama45m-paper");
  const auto scenario = config::load_scenario("paper", profile);
  const auto path = std::filesystem::temp_directory_path() / "mao_bench_run.csv";
  for (auto _ : state) {
    sim::BatchSimulator sut(profile, scenario, 0.001);
    report::RunCsvWriter csv(path, 5, 2);
    while (!sut.done()) csv.write(sut.advance());
    csv.close();
  }
  state.SetLabel("90001 rows, " + std::to_string(std::filesystem::file_size(path) / 1024) + " KiB");
  std::filesystem::remove(path);
}
BENCHMARK(BM_PaperScenario_Csv)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
