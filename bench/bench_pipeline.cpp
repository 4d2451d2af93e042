// Benchmarks of the estimator core: one sliding-window optimization (10 keyframes, 150 trails,
// at most 8 iterations) and one marginalization of the oldest keyframe, on a synthetic window
// with 1 px noise and perturbed initial states (the state a new keyframe meets in practice).
#include <malloc.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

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

// Two cameras, one budget (issue 13, thesis 5.3.3): camera 1 is a copy of camera 0 that takes the
// odd feature ids of each keyframe, so the scene, the trails and the 150-trail budget (even split,
// 75 + 75) are those of BM_WindowOptimize. Camera 1 observes at the keyframes (synchronized, or
// trail-interpolated pseudo-keyframes: the same reprojection factors) or 40 ms later with the
// pose-interpolated factor of App. F (Ceres only: up to four poses per residual).
void BM_WindowOptimizeTwoCameras(benchmark::State& state, WindowSolverType solver, bool pose_interpolation) {
  const SyntheticFlight data(10);
  const SyntheticFlight late(10, 3, 0.04);
  SlidingWindowOptions wo;
  wo.max_features = 150;
  wo.max_iterations = 8;
  wo.solver = solver;
  wo.selection.strategy = TrailSelectionStrategy::kEvenSplit;
  std::vector<std::vector<WindowObservation>> obs(data.states.size());
  for (size_t k = 0; k < obs.size(); ++k) {
    for (const WindowObservation& o : data.obs[k]) {
      if (o.feature_id % 2 == 0) obs[k].push_back(o);
    }
    for (WindowObservation o : pose_interpolation ? late.obs[k] : data.obs[k]) {
      if (o.feature_id % 2 == 0) continue;
      o.cam_id = 1;
      o.dt_s = pose_interpolation ? 0.04 : 0.0;
      obs[k].push_back(o);
    }
  }
  steadyHeap();
  for (auto _ : state) {
    state.PauseTiming();
    SlidingWindow w(wo, data.imu_opts, {data.cam, data.cam});
    std::vector<Preintegrator> pre;
    for (size_t k = 1; k < data.states.size(); ++k) pre.push_back(data.preintegration(k));
    if (!w.initialize(data.states, obs, std::move(pre), {}).ok()) {
      state.SkipWithError("initialize failed");
      break;
    }
    state.ResumeTiming();
    auto s = w.optimize();
    if (s.ok()) {
      state.counters["iterations"] = s->iterations;
      state.counters["trails_cam1"] = s->features_per_camera[1];
    }
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK_CAPTURE(BM_WindowOptimizeTwoCameras, native, WindowSolverType::kNative, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WindowOptimizeTwoCameras, ceres, WindowSolverType::kCeres, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WindowOptimizeTwoCameras, ceres_pose_interpolation, WindowSolverType::kCeres, true)
    ->Unit(benchmark::kMillisecond);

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
