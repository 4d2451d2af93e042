// `msvio sim`: render a simulated EuRoC/ASL dataset (images, depth, IMU, rangefinder, ground
// truth, landmark observations) from a scenario file. See docs/sim.md.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "commands.h"
#include "msvio/sim/dataset.h"

namespace msvio::cli {

namespace {

struct SimArgs {
  std::string scenario;
  std::string out;
  long long seed = -1;
  double duration = -1.0;
  bool no_landmarks = false;
  int cameras = -1;          // keep only the first N cameras (-1: all)
  int png_compression = -1;  // override the scenario's PNG level (-1: keep)
};

int runSim(const SimArgs& a) {
  auto sc = sim::loadScenario(a.scenario);
  if (!sc.ok()) {
    std::fprintf(stderr, "msvio sim: %s\n", sc.status().message().c_str());
    return 2;
  }
  if (a.seed >= 0) sc->opts.seed = static_cast<int>(a.seed);
  if (a.duration > 0) sc->opts.duration_s = a.duration;
  if (a.no_landmarks) sc->opts.landmarks.enabled = false;
  if (a.png_compression >= 0) sc->opts.png_compression = a.png_compression;
  if (a.cameras >= 0 && static_cast<size_t>(a.cameras) < sc->cameras.size()) {
    // Fewer cameras (e.g. a long monocular soak dataset at half the disk space): depth cameras
    // registered to a removed camera go with it.
    sc->cameras.resize(static_cast<size_t>(a.cameras));
    sc->depth.erase(std::remove_if(sc->depth.begin(), sc->depth.end(),
                                   [&](const auto& d) { return d.camera >= a.cameras; }),
                    sc->depth.end());
  }
  // The overrides go through the scenario's own limits (e.g. --duration against duration_s).
  if (Status s = validateOptions(sc->opts); !s.ok()) {
    std::fprintf(stderr, "msvio sim: %s (with the command-line overrides)\n",
                 s.withContext(a.scenario).message().c_str());
    return 2;
  }
  auto stats = sim::writeSimDataset(*sc, a.out);
  if (!stats.ok()) {
    std::fprintf(stderr, "msvio sim: %s\n", stats.status().message().c_str());
    return 1;
  }
  std::printf("msvio sim: wrote %s (%.2f s): %d IMU samples", a.out.c_str(), stats->duration_s, stats->imu_samples);
  for (size_t i = 0; i < stats->frames.size(); ++i) std::printf(", cam%zu %d frames", i, stats->frames[i]);
  if (stats->depth_frames) std::printf(", %d depth frames", stats->depth_frames);
  if (stats->range_samples) std::printf(", %d range samples", stats->range_samples);
  if (stats->landmarks) std::printf(", %d landmarks, %lld observations", stats->landmarks, stats->observations);
  std::printf("\n");
  return 0;
}

}  // namespace

Command registerSimCommand(CLI::App& root) {
  auto args = std::make_shared<SimArgs>();
  CLI::App* app = root.add_subcommand(
      "sim",
      "Render a simulated dataset from a scenario file (scenarios/*.yaml, docs/sim.md): EuRoC/ASL\n"
      "folder DIR/mav0 (camN, depthN, imu0, range0, state_groundtruth_estimate0), DIR/groundtruth.tum,\n"
      "DIR/landmarks.csv and DIR/observations.csv. Same scenario + seed -> byte-identical output.");
  app->add_option("--scenario", args->scenario, "scenario YAML file")->required()->check(CLI::ExistingFile);
  app->add_option("--out", args->out, "output folder (created; existing files are overwritten)")->required();
  app->add_option("--seed", args->seed, "override the scenario's seed (noise, textures, clutter)")
      ->check(CLI::Range(0LL, 2147483647LL));
  app->add_option("--duration", args->duration, "override the scenario's duration [s]")
      ->check(CLI::PositiveNumber);
  app->add_option("--cameras", args->cameras, "render only the scenario's first N cameras (e.g. 1: cam0 only)")
      ->check(CLI::Range(1, 16));
  app->add_option("--png-compression", args->png_compression, "override the scenario's PNG zlib level (0-9)")
      ->check(CLI::Range(0, 9));
  app->add_flag("--no-landmarks", args->no_landmarks, "do not write landmarks.csv / observations.csv");
  return Command{app, [args]() { return runSim(*args); }};
}

}  // namespace msvio::cli
