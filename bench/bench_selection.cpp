// Information-gain trail selection (selection/, thesis Ch. 6): 60 of 300 candidates over a
// 10-keyframe horizon (issue 15 goal: ≤ 1 ms on one core, information and greedy together).
#include <benchmark/benchmark.h>

#include <random>

#include "msvio/selection/logdet_greedy.h"

namespace msvio::selection {
namespace {

/// 300 landmarks visible from a camera (optical axis = body z) at the origin, 2-8 m deep; the
/// horizon: 10 poses 0.3 s apart moving at 1 m/s sideways and forward, yawing 0.3 rad/s.
struct Problem {
  PredictionCamera cam;
  std::vector<Pose> future;
  std::vector<Eigen::Vector3d> landmarks;
  explicit Problem(int candidates = 300, int horizon = 10, double spacing_s = 0.3) {
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int k = 1; k <= horizon; ++k) {
      const double t = spacing_s * k;
      future.emplace_back(Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * t, Eigen::Vector3d::UnitY())),
                          Eigen::Vector3d(0.7 * t, 0.1 * t, 0.7 * t));
    }
    while (landmarks.size() < static_cast<size_t>(candidates)) {
      const double z = 5.0 + 3.0 * u(rng);
      const Eigen::Vector3d x(z * 0.75 * u(rng), z * 0.5 * u(rng), z);
      landmarks.push_back(x);
    }
  }
  /// factor: also the low-rank U (the selector forms only the blocks F_k).
  std::vector<TrailInformation> information(bool factor = true, bool pose = false) const {
    InformationOptions io;
    io.low_rank_factor = factor;
    io.pose = pose;
    const std::vector<PredictedView> views = predictedViews(future, cam);  // once, as the selector
    std::vector<TrailInformation> out;
    out.reserve(landmarks.size());
    for (const Eigen::Vector3d& l : landmarks) out.push_back(trailInformation(views, cam, l, io));
    return out;
  }
};

// Λ_l of 300 candidates: the blocks only (factor:0, what the selector forms) or with U.
void BM_TrailInformation300(benchmark::State& state) {
  const Problem p;
  for (auto _ : state) benchmark::DoNotOptimize(p.information(state.range(0) == 1));
}
BENCHMARK(BM_TrailInformation300)->Arg(0)->Arg(1)->ArgName("factor")->Unit(benchmark::kMicrosecond);

void BM_Greedy60Of300(benchmark::State& state) {
  const Problem p;
  const std::vector<TrailInformation> info = p.information();
  const std::vector<double> w(info.size(), 1.0);
  const LogdetObjective start(30, 0.1);
  long evals = 0;
  for (auto _ : state) {
    const GreedyResult r = greedySelect(start, info, w, 60, state.range(0) == 1);
    evals = r.evaluations;
    benchmark::DoNotOptimize(r.value);
  }
  state.counters["evaluations"] = static_cast<double>(evals);
}
BENCHMARK(BM_Greedy60Of300)->Arg(1)->Arg(0)->ArgName("lazy")->Unit(benchmark::kMicrosecond);

// The rank-k form of the same gains (U only, no blocks): log det(I + Vᵀ V), V = L⁻¹ U.
void BM_Greedy60Of300RankK(benchmark::State& state) {
  const Problem p;
  std::vector<TrailInformation> info = p.information();
  for (TrailInformation& t : info) t.F.clear();
  const std::vector<double> w(info.size(), 1.0);
  const LogdetObjective start(30, 0.1);
  long evals = 0;
  for (auto _ : state) {
    const GreedyResult r = greedySelect(start, info, w, 60, state.range(0) == 1);
    evals = r.evaluations;
    benchmark::DoNotOptimize(r.value);
  }
  state.counters["evaluations"] = static_cast<double>(evals);
}
BENCHMARK(BM_Greedy60Of300RankK)->Arg(1)->Arg(0)->ArgName("lazy")->Unit(benchmark::kMicrosecond);

// The whole selection as the selector runs it: the blocks of every candidate, then lazy greedy.
void BM_Select60Of300(benchmark::State& state) {
  const Problem p;
  const std::vector<double> w(p.landmarks.size(), 1.0);
  const LogdetObjective start(30, 0.1);
  for (auto _ : state) {
    const GreedyResult r = greedySelect(start, p.information(false), w, 60, true);
    benchmark::DoNotOptimize(r.value);
  }
}
BENCHMARK(BM_Select60Of300)->Unit(benchmark::kMicrosecond);

// The same with pose states (`information_states: pose`): Λ_l over [p_k; θ_k], d = 60.
void BM_Select60Of300Pose(benchmark::State& state) {
  const Problem p;
  const std::vector<double> w(p.landmarks.size(), 1.0);
  const LogdetObjective start = LogdetObjective::poses(10, 0.1, 0.01);
  long evals = 0;
  for (auto _ : state) {
    const GreedyResult r = greedySelect(start, p.information(false, true), w, 60, true);
    evals = r.evaluations;
    benchmark::DoNotOptimize(r.value);
  }
  state.counters["evaluations"] = static_cast<double>(evals);
}
BENCHMARK(BM_Select60Of300Pose)->Unit(benchmark::kMicrosecond);

// The window's default horizon (5 keyframes 0.1 s apart) with pose states (d = 30), 30 of 200.
void BM_SelectWindowDefaultPose(benchmark::State& state) {
  const Problem p(200, 5, 0.1);
  const std::vector<double> w(p.landmarks.size(), 1.0);
  const LogdetObjective start = LogdetObjective::poses(5, 0.1, 0.01);
  for (auto _ : state) {
    const GreedyResult r =
        greedySelect(start, p.information(false, true), w, static_cast<int>(state.range(0)), true);
    benchmark::DoNotOptimize(r.value);
  }
}
BENCHMARK(BM_SelectWindowDefaultPose)->Arg(30)->Arg(150)->ArgName("picks")->Unit(benchmark::kMicrosecond);

// The same with H (6.1): the first 30 candidates kept from the previous optimization (added to M
// first, so no pick starts from the isotropic M_imu), 60 picked among the other 270.
void BM_Select60Of270AfterH30(benchmark::State& state) {
  const Problem p;
  const std::vector<double> w(p.landmarks.size() - 30, 1.0);
  for (auto _ : state) {
    std::vector<TrailInformation> info = p.information(false);
    LogdetObjective start(30, 0.1);
    for (size_t i = 0; i < 30; ++i) start.add(info[i], 1.0);
    info.erase(info.begin(), info.begin() + 30);
    const GreedyResult r = greedySelect(start, info, w, 60, true);
    benchmark::DoNotOptimize(r.value);
  }
}
BENCHMARK(BM_Select60Of270AfterH30)->Unit(benchmark::kMicrosecond);

/// state.range(0) picks of ~200 candidates over `keyframes` keyframes 0.1 s apart (positions,
/// d = 3 × keyframes), the blocks formed in every iteration as the selector does.
void selectInWindow(benchmark::State& state, int keyframes) {
  const Problem p(200, keyframes, 0.1);
  const std::vector<double> w(p.landmarks.size(), 1.0);
  const LogdetObjective start(3 * keyframes, 0.1);
  for (auto _ : state) {
    const GreedyResult r =
        greedySelect(start, p.information(false), w, static_cast<int>(state.range(0)), true);
    benchmark::DoNotOptimize(r.value);
  }
}

// The thesis' objective in the window: 5 predicted keyframes (d = 15), budget 30 / 150.
void BM_SelectWindowDefault(benchmark::State& state) { selectInWindow(state, 5); }
BENCHMARK(BM_SelectWindowDefault)->Arg(30)->Arg(150)->ArgName("picks")->Unit(benchmark::kMicrosecond);

// The selector's default since session 16 (selection.window_keyframes: 10): the window's 10
// keyframes scored with the trails' observations, then 5 predicted (d = 45). In the window a trail
// counts only in the keyframes that observed it; here every keyframe that sees the landmark
// counts, so this is the costlier bound of it.
void BM_SelectWindowScored(benchmark::State& state) { selectInWindow(state, 15); }
BENCHMARK(BM_SelectWindowScored)->Arg(30)->Arg(150)->ArgName("picks")->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace msvio::selection
