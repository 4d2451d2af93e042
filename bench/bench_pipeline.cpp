// Benchmarks of the estimator core: one sliding-window optimization (10 keyframes, 150 trails,
// at most 8 iterations) and one marginalization of the oldest keyframe, on a synthetic window
// with 1 px noise and perturbed initial states (the state a new keyframe meets in practice).
#include <malloc.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <string>

#include <benchmark/benchmark.h>

#include "backend/synthetic_window.h"
#include "msvio/backend/sliding_window.h"
#include "msvio/core/so3.h"

namespace msvio {
namespace {

using test::SyntheticFlight;

// Steady-state heap. Every benchmark iteration builds a fresh window, and glibc hands the large
// buffers of the previous one back to the OS (mmap threshold, heap trim), so each iteration would
// pay first-touch page faults (~20 % of the run in perf) that a long-running estimator, whose
// window and solver persist, does not. MSVIO_BENCH_COLD_HEAP=1 keeps glibc's defaults.
void steadyHeap() {
  static const bool done = [] {
    if (std::getenv("MSVIO_BENCH_COLD_HEAP") == nullptr) {
      mallopt(M_MMAP_THRESHOLD, 64 << 20);
      mallopt(M_TRIM_THRESHOLD, 256 << 20);
    }
    return true;
  }();
  (void)done;
}

// solver: "native" (WindowSolver, the default) or "ceres" (the reference path), with the default
// anchored-bearing landmarks (3-D blocks) or the thesis' inverse depths (1-D), run back to back.
void BM_WindowOptimize(benchmark::State& state, WindowSolverType solver, LandmarkModel landmark_model) {
  const SyntheticFlight data(10);
  SlidingWindowOptions wo;
  wo.max_features = 150;
  wo.max_iterations = 8;
  wo.solver = solver;
  wo.landmark_model = landmark_model;
  steadyHeap();
  double cov_s = 0.0, cost = 0.0;
  int64_t n = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto w = data.start(wo);
    state.ResumeTiming();
    auto s = w->optimize();
    if (s.ok()) {
      state.counters["iterations"] = s->iterations;
      cov_s += s->covariance_time_s;
      cost = s->final_cost;
      ++n;
    }
    benchmark::DoNotOptimize(s);
  }
  state.counters["covariance_ms"] = n > 0 ? 1e3 * cov_s / static_cast<double>(n) : 0.0;
  state.counters["final_cost"] = cost;
}
BENCHMARK_CAPTURE(BM_WindowOptimize, native, WindowSolverType::kNative, LandmarkModel::kAnchoredBearing)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WindowOptimize, ceres, WindowSolverType::kCeres, LandmarkModel::kAnchoredBearing)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WindowOptimize, native_inverse_depth, WindowSolverType::kNative, LandmarkModel::kInverseDepth)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WindowOptimize, ceres_inverse_depth, WindowSolverType::kCeres, LandmarkModel::kInverseDepth)->Unit(benchmark::kMillisecond);

// Marginalization does not depend on the solver (MarginalizationBuilder on the final estimate);
// it does on the landmark model (3-D or 1-D blocks eliminated first).
void BM_WindowMarginalizeOldest(benchmark::State& state, LandmarkModel landmark_model) {
  const SyntheticFlight data(11);
  SlidingWindowOptions wo;
  wo.window_size = 10;
  wo.keyframe_parallax_px = 0.0;  // always marginalize the oldest
  wo.landmark_model = landmark_model;
  steadyHeap();
  for (auto _ : state) {
    state.PauseTiming();
    auto w = data.start(wo);
    (void)w->optimize();
    state.ResumeTiming();
    auto m = w->marginalize();
    benchmark::DoNotOptimize(m);
  }
}
// The first marginalization turns the gauge and bias priors into the first (rank-deficient,
// eigendecomposition) prior; BM_WindowMarginalizeOldestWithPrior times the steady state: a
// window that already carries a prior, whose reduced system has full rank (Cholesky path).
void BM_WindowMarginalizeOldestWithPrior(benchmark::State& state, LandmarkModel landmark_model) {
  const SyntheticFlight data(12);
  SlidingWindowOptions wo;
  wo.window_size = 10;
  wo.keyframe_parallax_px = 0.0;
  wo.landmark_model = landmark_model;
  steadyHeap();
  for (auto _ : state) {
    state.PauseTiming();
    auto w = data.start(wo, 11);
    (void)w->optimize();
    (void)w->marginalize();
    (void)data.add(*w, 11);
    (void)w->optimize();
    state.ResumeTiming();
    auto m = w->marginalize();
    state.counters["marginalized_oldest"] = m.ok() && *m ? 1 : 0;
    benchmark::DoNotOptimize(m);
  }
}
BENCHMARK_CAPTURE(BM_WindowMarginalizeOldestWithPrior, anchored_bearing, LandmarkModel::kAnchoredBearing)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WindowMarginalizeOldestWithPrior, inverse_depth, LandmarkModel::kInverseDepth)->Unit(benchmark::kMillisecond);

BENCHMARK_CAPTURE(BM_WindowMarginalizeOldest, anchored_bearing, LandmarkModel::kAnchoredBearing)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WindowMarginalizeOldest, inverse_depth, LandmarkModel::kInverseDepth)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace msvio
