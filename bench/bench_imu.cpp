// IMU preintegration benchmarks (issue 4 target: one sample <= 1 us).
#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include "msvio/imu/preintegrator.h"
#include "msvio/imu/propagator.h"

namespace {

std::vector<msvio::ImuSample> makeSamples(int n) {
  std::vector<msvio::ImuSample> s(n);
  for (int k = 0; k < n; ++k) {
    const double t = k * 0.005;
    s[k].t_ns = static_cast<msvio::Timestamp>(k) * 5'000'000;
    s[k].acc = Eigen::Vector3d(0.3 * std::sin(t), 0.2 * std::cos(1.3 * t), 9.81 + 0.1 * std::sin(2 * t));
    s[k].gyro = Eigen::Vector3d(0.1 * std::cos(t), -0.2 * std::sin(0.7 * t), 0.3 * std::cos(1.1 * t));
  }
  return s;
}

// One midpoint step with covariance and bias-Jacobian propagation; the interval restarts every
// 20 samples (a 10 Hz keyframe interval at 200 Hz), which adds a negligible amortized cost.
void BM_PreintegrateOneSample(benchmark::State& state) {
  const auto samples = makeSamples(2001);
  msvio::ImuOptions opt;
  msvio::Preintegrator pre(opt, Eigen::Vector3d(0.01, 0.02, -0.01), Eigen::Vector3d(0.001, 0.0, 0.002));
  size_t k = 0;
  pre.start(samples[0]);
  for (auto _ : state) {
    if (++k == samples.size()) k = 1;
    if (k % 20 == 1) pre.start(samples[k - 1]);
    benchmark::DoNotOptimize(pre.addSample(samples[k]));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PreintegrateOneSample)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_PropagateOneSample(benchmark::State& state) {
  const auto samples = makeSamples(2001);
  msvio::ImuOptions opt;
  msvio::NavState x;
  size_t k = 0;
  for (auto _ : state) {
    if (++k == samples.size()) k = 1;
    x = msvio::propagateMidpoint(x, samples[k - 1], samples[k], opt);
    benchmark::DoNotOptimize(x);
  }
}
BENCHMARK(BM_PropagateOneSample)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace
