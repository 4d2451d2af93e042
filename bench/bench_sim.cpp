// Simulator benchmarks: rendering one 752x480 frame of the room scene (target <= 5 ms on one
// core), and writing a 60 s two-camera dataset (euroc_room scenario, landmarks off; target: well
// under a minute).
#include <filesystem>

#include <benchmark/benchmark.h>

#include "msvio/core/so3.h"
#include "msvio/sim/dataset.h"
#include "msvio/sim/renderer.h"

namespace msvio::sim {
namespace {

struct RoomFixture {
  Scene scene;
  std::vector<CameraRenderer> renderers;
  RoomFixture(int supersample, int blur) {
    SceneSpec spec;  // 4 x 4 x 2 m room (thesis 6.3) with default textures (1024^2) and 8 boxes
    spec.clutter_boxes = 8;
    scene = buildScene(spec, 1).value();
    CameraCalibration c;  // EuRoC cam0
    c.distortion = DistortionModel::kRadialTangential;
    c.distortion_coeffs = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
    RenderOptions o;
    o.supersample = supersample;
    o.motion_blur_samples = blur;
    renderers.push_back(CameraRenderer::create(c, o).value());
  }
};

void BM_RenderRoomFrame(benchmark::State& state) {
  RoomFixture f(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  CameraRenderer& r = f.renderers[0];
  cv::Mat img;
  int k = 0;
  for (auto _ : state) {
    // Different views each iteration (forward camera yawing around the room centre).
    const double yaw = 0.1 * (k++ % 60);
    Eigen::Matrix3d R;
    R.col(0) = Eigen::Vector3d(std::sin(yaw), -std::cos(yaw), 0);
    R.col(1) = Eigen::Vector3d(0, 0, -1);
    R.col(2) = Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0);
    std::vector<Pose> poses(static_cast<size_t>(state.range(1)),
                            Pose(Eigen::Quaterniond(R), Eigen::Vector3d(0.3, -0.2, 1.1)));
    r.render(f.scene, poses, 1.0, static_cast<uint64_t>(k), &img);
    benchmark::DoNotOptimize(img.data);
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
// Args: supersample N, motion-blur sub-frames.
BENCHMARK(BM_RenderRoomFrame)->Args({1, 1})->Args({2, 1})->Args({1, 3})->Unit(benchmark::kMillisecond);

void BM_WriteEurocRoom60s(benchmark::State& state) {
  // The repository's scenarios/ folder, found from this source file (benchmarks get no source-dir macro).
  const auto file = std::filesystem::path(__FILE__).parent_path().parent_path() / "scenarios" / "euroc_room.yaml";
  auto sc = loadScenario(file.string());
  if (!sc.ok()) {
    state.SkipWithError(sc.status().message().c_str());
    return;
  }
  sc->opts.duration_s = 60.0;
  sc->opts.landmarks.enabled = false;
  sc->opts.png_compression = static_cast<int>(state.range(1));
  const std::string out = (std::filesystem::temp_directory_path() / "msvio_bench_sim").string();
  for (auto _ : state) {
    std::filesystem::remove_all(out);
    auto stats = writeSimDataset(*sc, out, /*async_write=*/state.range(0) != 0);
    if (!stats.ok()) state.SkipWithError(stats.status().message().c_str());
  }
  std::filesystem::remove_all(out);
}
// Args: async (1 = PNGs encoded on a second thread, the default; 0 = inline), PNG zlib level
// (0 = the default).
// Real time is what counts here (the CPU time column is the main thread's only).
BENCHMARK(BM_WriteEurocRoom60s)
    ->Args({1, 0})
    ->Args({0, 0})
    ->Args({1, 1})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace
}  // namespace msvio::sim
