// Dataset reader throughput: indexing an EuRoC folder (data.csv parsing), walking the merged
// stream, and decoding one real 752x480 PNG.
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "msvio/io/euroc_reader.h"
#include "msvio/io/sensor_yaml.h"

namespace {

namespace fs = std::filesystem;

/// A synthetic mav0 of `seconds` length: imu0 at 200 Hz, cam0 and cam1 at 20 Hz (no image files;
/// the benchmark opens it with check_image_files = false).
/// Removes the synthetic datasets when the benchmark exits.
struct TempRoots {
  std::vector<fs::path> paths;
  ~TempRoots() {
    std::error_code ec;
    for (const auto& p : paths) fs::remove_all(p, ec);
  }
};

fs::path makeDataset(int seconds) {
  static TempRoots roots;
  const fs::path root = fs::temp_directory_path() / fmt::format("msvio_bench_io_{}_{}", seconds, ::getpid());
  if (fs::exists(root / "mav0" / "imu0" / "data.csv")) return root;
  roots.paths.push_back(root);
  for (const char* d : {"imu0", "cam0/data", "cam1/data"}) fs::create_directories(root / "mav0" / d);
  (void)msvio::writeImuSensorYaml((root / "mav0/imu0/sensor.yaml").string(), msvio::ImuCalibration{});
  const int64_t t0 = 1403715273262142976;
  {
    std::ofstream imu(root / "mav0/imu0/data.csv");
    imu << "#timestamp [ns],w_x,w_y,w_z,a_x,a_y,a_z\n";
    for (int64_t i = 0; i < 200LL * seconds; ++i) {
      imu << fmt::format(
          "{},-0.0020943951023931952,0.017453292519943295,0.07749261878854824,9.0874956666666655,"
          "0.13075533333333333,-3.6938381666666662\n",
          t0 + i * 5'000'000);
    }
  }
  for (const char* cam : {"cam0", "cam1"}) {
    msvio::CameraCalibration c;
    c.name = cam;
    (void)msvio::writeCameraSensorYaml((root / "mav0" / cam / "sensor.yaml").string(), c);
    std::ofstream csv(root / "mav0" / cam / "data.csv");
    csv << "#timestamp [ns],filename\n";
    for (int64_t i = 0; i < 20LL * seconds; ++i) {
      const int64_t t = t0 + i * 50'000'000;
      csv << t << ',' << t << ".png\n";
    }
  }
  return root;
}

msvio::DatasetOptions benchOptions() {
  msvio::DatasetOptions o;
  o.check_image_files = false;
  return o;
}

// Ten minutes of data: 120,000 IMU rows + 2 x 12,000 image rows.
void BM_OpenEuroc10min(benchmark::State& state) {
  const fs::path root = makeDataset(600);
  size_t n = 0;
  for (auto _ : state) {
    auto r = msvio::openEuroc(root.string(), benchOptions());
    if (!r.ok()) state.SkipWithError(r.status().message().c_str());
    n = r->size();
    benchmark::DoNotOptimize(n);
  }
  state.counters["rows"] = static_cast<double>(n);
  state.counters["rows/s"] = benchmark::Counter(
      static_cast<double>(n) * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_OpenEuroc10min)->Unit(benchmark::kMillisecond);

void BM_MergedStream10min(benchmark::State& state) {
  const fs::path root = makeDataset(600);
  auto r = msvio::openEuroc(root.string(), benchOptions());
  if (!r.ok()) {
    state.SkipWithError(r.status().message().c_str());
    return;
  }
  msvio::Measurement m;
  size_t n = 0;
  for (auto _ : state) {
    r->rewind();
    n = 0;
    while (r->next(m)) ++n;
    benchmark::DoNotOptimize(n);
  }
  state.counters["items/s"] = benchmark::Counter(
      static_cast<double>(n) * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MergedStream10min)->Unit(benchmark::kMillisecond);

void BM_LoadRealImage(benchmark::State& state) {
  auto r = msvio::openEuroc("../shared/data/euroc_v101_static");
  if (!r.ok()) {
    state.SkipWithError(r.status().message().c_str());
    return;
  }
  for (auto _ : state) {
    auto img = r->loadImage(msvio::CameraFrameRef{0, 0, 0});
    benchmark::DoNotOptimize(img.ok());
  }
}
BENCHMARK(BM_LoadRealImage)->Unit(benchmark::kMillisecond);

// The same file through cv::imread, which loadImage used before its 8-bit grey PNG fast path
// (libpng un-filters Paeth rows of one-byte pixels through a generic loop).
void BM_ImreadRealImage(benchmark::State& state) {
  auto r = msvio::openEuroc("../shared/data/euroc_v101_static");
  if (!r.ok()) {
    state.SkipWithError(r.status().message().c_str());
    return;
  }
  const std::string dir = "../shared/data/euroc_v101_static/mav0/cam0/data/";
  std::string first;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (first.empty() || e.path().string() < first) first = e.path().string();
  }
  for (auto _ : state) {
    cv::Mat img = cv::imread(first, cv::IMREAD_GRAYSCALE);
    benchmark::DoNotOptimize(img.data);
  }
}
BENCHMARK(BM_ImreadRealImage)->Unit(benchmark::kMillisecond);

}  // namespace
