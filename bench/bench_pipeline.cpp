// Benchmarks of the estimator core: one sliding-window optimization (10 keyframes, 150 trails,
// at most 8 iterations) and one marginalization of the oldest keyframe, on a synthetic window
// with 1 px noise and perturbed initial states (the state a new keyframe meets in practice).
#include <malloc.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <string>

#include <benchmark/benchmark.h>

#include "msvio/backend/sliding_window.h"
#include "msvio/core/so3.h"

namespace msvio {
namespace {

struct SyntheticWindow {
  std::vector<NavState> states;
  std::vector<std::vector<WindowObservation>> obs;
  std::vector<ImuSample> imu;
  CameraCalibration cam;
  ImuOptions imu_opts;

  // A 1 m/s sweep with gentle rotation past a shell of landmarks, 10 Hz keyframes, 200 Hz IMU.
  explicit SyntheticWindow(int keyframes) {
    Eigen::Matrix3d R_bc;
    R_bc.col(0) = Eigen::Vector3d(0, -1, 0);
    R_bc.col(1) = Eigen::Vector3d(0, 0, -1);
    R_bc.col(2) = Eigen::Vector3d(1, 0, 0);
    cam.T_bc = Pose(Eigen::Quaterniond(R_bc), Eigen::Vector3d(0.05, 0.0, 0.0));
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1.0, 1.0), r(3.0, 8.0);
    std::normal_distribution<double> n(0.0, 1.0);
    std::vector<Eigen::Vector3d> lm;
    for (int i = 0; i < 1500; ++i) lm.push_back(Eigen::Vector3d(u(rng), u(rng), 0.5 * u(rng)).normalized() * r(rng));
    auto p = [](double t) { return Eigen::Vector3d(std::sin(t), 0.8 * std::cos(0.9 * t), 0.2 * std::sin(1.7 * t)); };
    auto v = [](double t) { return Eigen::Vector3d(std::cos(t), -0.72 * std::sin(0.9 * t), 0.34 * std::cos(1.7 * t)); };
    auto a = [](double t) { return Eigen::Vector3d(-std::sin(t), -0.648 * std::cos(0.9 * t), -0.578 * std::sin(1.7 * t)); };
    const double wz = 0.3;  // yaw rate [rad/s]
    auto q = [wz](double t) { return Eigen::Quaterniond(rotZ(wz * t)); };
    const double t_end = 0.1 * (keyframes - 1);
    for (int k = 0; k <= static_cast<int>(t_end * 200) + 1; ++k) {
      const double t = k / 200.0;
      ImuSample s;
      s.t_ns = fromSec(t);
      s.gyro = Eigen::Vector3d(0, 0, wz);
      s.acc = q(t).conjugate() * (a(t) - Eigen::Vector3d(0, 0, -9.81));
      imu.push_back(s);
    }
    for (int k = 0; k < keyframes; ++k) {
      const double t = 0.1 * k;
      NavState x;
      x.t_ns = fromSec(t);
      x.p = p(t) + (k > 0 ? 0.02 : 0.0) * Eigen::Vector3d(n(rng), n(rng), n(rng));
      x.q = q(t);
      x.v = v(t);
      states.push_back(x);
      std::vector<WindowObservation> o;
      const Pose T_cw = (Pose(q(t), p(t)) * cam.T_bc).inverse();
      for (size_t id = 0; id < lm.size(); ++id) {
        const Eigen::Vector3d pc = T_cw * lm[id];
        if (pc.z() < 0.5 || std::abs(pc.x() / pc.z()) > 0.7 || std::abs(pc.y() / pc.z()) > 0.45) continue;
        o.push_back({0, static_cast<int64_t>(id), pc.head<2>() / pc.z() + Eigen::Vector2d(n(rng), n(rng)) / cam.fx});
      }
      obs.push_back(std::move(o));
    }
  }

  Preintegrator preintegration(size_t k) const {
    return *Preintegrator::fromBuffer(imu_opts, imu, states[k - 1].t_ns, states[k].t_ns, Eigen::Vector3d::Zero(),
                                      Eigen::Vector3d::Zero());
  }
  /// A window initialized with the first n keyframes (all by default).
  std::unique_ptr<SlidingWindow> make(const SlidingWindowOptions& wo, size_t n = 0) const {
    if (n == 0) n = states.size();
    auto w = std::make_unique<SlidingWindow>(wo, imu_opts, std::vector<CameraCalibration>{cam});
    std::vector<Preintegrator> pre;
    for (size_t k = 1; k < n; ++k) pre.push_back(preintegration(k));
    (void)w->initialize(std::vector<NavState>(states.begin(), states.begin() + static_cast<long>(n)),
                        std::vector<std::vector<WindowObservation>>(obs.begin(), obs.begin() + static_cast<long>(n)),
                        std::move(pre), {});
    return w;
  }
  void add(SlidingWindow& w, size_t k) const { (void)w.addKeyframe(states[k], obs[k], preintegration(k)); }
};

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

// solver: "native" (WindowSolver) or "ceres" (the reference path), run back to back.
// "native" runs the inverse-depth model (the only one it solves), "ceres" the default
// anchored-bearing landmarks, "ceres_inverse_depth" Ceres on the native solver's model.
void BM_WindowOptimize(benchmark::State& state, const char* variant) {
  const SyntheticWindow data(10);
  SlidingWindowOptions wo;
  wo.max_features = 150;
  wo.max_iterations = 8;
  const std::string v = variant;
  wo.solver = v == "native" ? "native" : "ceres";
  if (v != "ceres") wo.landmark_model = "inverse_depth";
  steadyHeap();
  double cov_s = 0.0, cost = 0.0;
  int64_t n = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto w = data.make(wo);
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
BENCHMARK_CAPTURE(BM_WindowOptimize, native, "native")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WindowOptimize, ceres, "ceres")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WindowOptimize, ceres_inverse_depth, "ceres_inverse_depth")->Unit(benchmark::kMillisecond);

void BM_WindowMarginalizeOldest(benchmark::State& state, const char* solver) {
  const SyntheticWindow data(11);
  SlidingWindowOptions wo;
  wo.window_size = 10;
  wo.keyframe_parallax_px = 0.0;  // always marginalize the oldest
  wo.solver = solver;
  if (std::string(solver) == "native") wo.landmark_model = "inverse_depth";
  steadyHeap();
  for (auto _ : state) {
    state.PauseTiming();
    auto w = data.make(wo);
    (void)w->optimize();
    state.ResumeTiming();
    auto m = w->marginalize();
    benchmark::DoNotOptimize(m);
  }
}
// The first marginalization turns the gauge and bias priors into the first (rank-deficient,
// eigendecomposition) prior; BM_WindowMarginalizeOldestWithPrior times the steady state: a
// window that already carries a prior, whose reduced system has full rank (Cholesky path).
void BM_WindowMarginalizeOldestWithPrior(benchmark::State& state, const char* solver) {
  const SyntheticWindow data(12);
  SlidingWindowOptions wo;
  wo.window_size = 10;
  wo.keyframe_parallax_px = 0.0;
  wo.solver = solver;
  if (std::string(solver) == "native") wo.landmark_model = "inverse_depth";
  steadyHeap();
  for (auto _ : state) {
    state.PauseTiming();
    auto w = data.make(wo, 11);
    (void)w->optimize();
    (void)w->marginalize();
    data.add(*w, 11);
    (void)w->optimize();
    state.ResumeTiming();
    auto m = w->marginalize();
    state.counters["marginalized_oldest"] = m.ok() && *m ? 1 : 0;
    benchmark::DoNotOptimize(m);
  }
}
BENCHMARK_CAPTURE(BM_WindowMarginalizeOldestWithPrior, native, "native")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WindowMarginalizeOldestWithPrior, ceres, "ceres")->Unit(benchmark::kMillisecond);

BENCHMARK_CAPTURE(BM_WindowMarginalizeOldest, native, "native")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WindowMarginalizeOldest, ceres, "ceres")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace msvio
