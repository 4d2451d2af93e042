#pragma once
// Oracle input from the simulator (shared by back-end tests): renders a one-camera dataset of a
// scenario, reads its ground truth and turns the ground-truth landmark observations
// (observations.csv) plus Gaussian pixel noise into keyframes for test::runOracleWindow.
// Observations also keep their noise-free value (OracleKeyframe::exact_xn, for diagnostics).
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "backend/oracle_window.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/sensors/camera.h"
#include "msvio/sim/dataset.h"
#include "scoped_test_data.h"

namespace msvio::test {

struct SimTruth {
  std::map<Timestamp, NavState> states;  // at the IMU rate, from state_groundtruth_estimate0
};

// EuRoC state ground truth: t, p, q (w x y z), v, b_w, b_a.
inline SimTruth readStateTruth(const std::string& path) {
  SimTruth out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    long long t = 0;
    double v[16];
    if (std::sscanf(line.c_str(), "%lld,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &t, &v[0],
                    &v[1], &v[2], &v[3], &v[4], &v[5], &v[6], &v[7], &v[8], &v[9], &v[10], &v[11], &v[12], &v[13],
                    &v[14], &v[15]) != 17) {
      continue;
    }
    NavState x;
    x.t_ns = t;
    x.p = Eigen::Vector3d(v[0], v[1], v[2]);
    x.q = Eigen::Quaterniond(v[3], v[4], v[5], v[6]).normalized();
    x.v = Eigen::Vector3d(v[7], v[8], v[9]);
    x.b_w = Eigen::Vector3d(v[10], v[11], v[12]);
    x.b_a = Eigen::Vector3d(v[13], v[14], v[15]);
    out.states[t] = x;
  }
  return out;
}

// Renders a one-camera dataset of `scenario_file` (camera at the keyframe rate) and turns it into
// oracle input: every camera frame is a keyframe, observations get `pixel_noise` px of noise.
inline OracleInput simulateOracleInput(const std::string& scenario_file, int seed, double duration_s,
                                      double pixel_noise, const std::string& name,
                                      const std::function<void(sim::Scenario&)>& edit = nullptr) {
  OracleInput in;
  auto scenario = sim::loadScenario(scenario_file);
  EXPECT_TRUE(scenario.ok()) << scenario.status().message();
  if (!scenario.ok()) return in;
  if (edit) edit(*scenario);
  scenario->opts.duration_s = duration_s;
  scenario->opts.seed = seed;
  scenario->cameras.resize(1);
  scenario->cameras[0].rate_hz = 10.0;
  scenario->depth.clear();
  if (std::getenv("MSVIO_TEST_IMU_CLEAN")) scenario->opts.imu.noise = false;  // experiments
  const std::string dir = std::string(MSVIO_BINARY_DIR) + "/test_data/" + name;
  std::filesystem::remove_all(dir);
  const ScopedTestData cleanup(dir);  // everything below is read into `in`
  auto stats = sim::writeSimDataset(*scenario, dir);
  EXPECT_TRUE(stats.ok()) << stats.status().message();
  if (!stats.ok()) return in;
  auto reader = openEuroc(dir + "/mav0");
  EXPECT_TRUE(reader.ok()) << reader.status().message();
  if (!reader.ok()) return in;
  EXPECT_TRUE(reader->warnings().empty());
  in.cameras = reader->cameras();
  in.samples = reader->imuSamples();
  if (reader->imu()) {
    in.imu.acc_noise_density = reader->imu()->acc_noise_density;
    in.imu.gyro_noise_density = reader->imu()->gyro_noise_density;
    in.imu.acc_random_walk = reader->imu()->acc_random_walk;
    in.imu.gyro_random_walk = reader->imu()->gyro_random_walk;
  }
  auto camera = Camera::create(in.cameras[0]);
  EXPECT_TRUE(camera.ok());
  if (!camera.ok()) return in;
  const SimTruth truth = readStateTruth(dir + "/mav0/state_groundtruth_estimate0/data.csv");
  std::mt19937 rng(1000 + seed);
  std::normal_distribution<double> noise(0.0, pixel_noise);
  std::ifstream obs_file(dir + "/observations.csv");
  std::string line;
  std::map<Timestamp, std::vector<WindowObservation>> frames;
  std::map<Timestamp, std::vector<Eigen::Vector2d>> exact;
  while (std::getline(obs_file, line)) {
    if (line.empty() || line[0] == '#') continue;
    long long t = 0, id = 0;
    int cam = 0;
    double u = 0, v = 0, depth = 0;
    if (std::sscanf(line.c_str(), "%lld,%d,%lld,%lf,%lf,%lf", &t, &cam, &id, &u, &v, &depth) != 6 || cam != 0) continue;
    const auto xn = camera->pixelToNormalized(Eigen::Vector2d(u + noise(rng), v + noise(rng)));
    const auto xn_exact = camera->pixelToNormalized(Eigen::Vector2d(u, v));
    if (xn && xn_exact) {
      frames[t].push_back({0, id, *xn});
      exact[t].push_back(*xn_exact);
    }
  }
  for (auto& [t_cam, obs] : frames) {
    const Timestamp t = t_cam + in.cameras[0].time_offset_ns;
    auto it = truth.states.find(t);
    EXPECT_TRUE(it != truth.states.end()) << "no ground truth at camera time " << t;
    if (it == truth.states.end()) continue;
    in.keyframes.push_back({it->second, std::move(obs), std::move(exact[t_cam])});
  }
  return in;
}

}  // namespace msvio::test
