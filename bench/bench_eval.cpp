// Trajectory evaluation speed: a 100,000-pose trajectory (1000 s at 100 Hz), SE(3) alignment,
// ATE and RPE (5 lengths, every pose a start). Run with the default repetitions and read the
// median rows, e.g. build/bin/bench_eval --benchmark_filter=Evaluate.
#include <random>

#include <benchmark/benchmark.h>

#include "msvio/core/so3.h"
#include "msvio/eval/evaluate.h"
#include "msvio/eval/synthetic.h"

namespace {

using namespace msvio;
using namespace msvio::eval;

struct Data {
  io::GroundTruth gt;
  Trajectory est;
  Data() {
    gt.poses = roomFlightTrajectory(999.99, 100.0, 0);  // 100,000 poses
    std::mt19937_64 rng(1);
    std::normal_distribution<double> n(0.0, 0.01);
    const Pose T(Eigen::Quaterniond(rotZ(0.5)), Eigen::Vector3d(1, 2, 3));
    est = gt.poses;
    for (auto& s : est) {
      s.pose.p += Eigen::Vector3d(n(rng), n(rng), n(rng));
      s.pose = T * s.pose;
    }
  }
};

const Data& data() {
  static const Data d;
  return d;
}

void BM_EvaluateSe3AteRpe100k(benchmark::State& state) {
  const Data& d = data();
  EvalOptions opt;
  opt.alignment.method = "se3";
  for (auto _ : state) {
    Result<EvaluationResult> r = evaluateTrajectory(d.est, d.gt, nullptr, opt);
    benchmark::DoNotOptimize(r.ok());
    if (!r.ok()) state.SkipWithError(r.status().message().c_str());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(d.est.size()));
}
BENCHMARK(BM_EvaluateSe3AteRpe100k)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_AlignSe3_100k(benchmark::State& state) {
  const Data& d = data();
  AlignmentOptions o;
  o.method = "se3";
  for (auto _ : state) {
    Result<Alignment> a = computeAlignment(d.est, d.gt.poses, true, o);
    benchmark::DoNotOptimize(a.ok());
  }
}
BENCHMARK(BM_AlignSe3_100k)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_Ate100k(benchmark::State& state) {
  const Data& d = data();
  for (auto _ : state) benchmark::DoNotOptimize(computeAte(d.est, d.gt.poses, true).translation.rmse);
}
BENCHMARK(BM_Ate100k)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_Rpe100k(benchmark::State& state) {
  const Data& d = data();
  RpeOptions o;
  for (auto _ : state) {
    Result<std::vector<RpeSegment>> r = computeRpe(d.est, d.gt.poses, true, o);
    benchmark::DoNotOptimize(r.ok());
  }
}
BENCHMARK(BM_Rpe100k)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_TimeOffset100k(benchmark::State& state) {
  const Data& d = data();
  TimeOffsetOptions o;
  o.mode = "estimate";
  for (auto _ : state) {
    Result<TimeOffsetEstimate> r = estimateTimeOffset(d.est, d.gt.poses, o);
    benchmark::DoNotOptimize(r.ok());
  }
}
BENCHMARK(BM_TimeOffset100k)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

}  // namespace
