// Accuracy and consistency on a real IMU, on data msvio did not make: the EuRoC V1_01 ADIS16448
// stream and trajectory (first 60 s) with images rendered by ../shared/tools/render_hybrid.py
// (fixture hybrid.render). `msvio run --config config/euroc_mono.yaml`, the README's command.
// Figures and their analysis: docs/backend.md, "A real IMU".
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "msvio/core/so3.h"
#include "msvio/eval/evaluate.h"
#include "msvio/eval/reference_gravity.h"
#include "msvio/eval/states.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/io/trajectory_io.h"
#include "pipeline/cli_test_util.h"  // slurp

namespace msvio {
namespace {

namespace fs = std::filesystem;

using test::slurp;

struct HybridRun {
  fs::path dir;
  Trajectory keyframes;
  io::CovarianceSeries covariances;
  io::GroundTruth gt;
  /// gt with its world levelled by the gravity the recorded IMU measures (eval/reference_gravity.h):
  /// the Vicon frame is tilted 0.19° from it, which a 4-DOF alignment cannot remove.
  io::GroundTruth gt_levelled;
  Eigen::Matrix3d R_level = Eigen::Matrix3d::Identity();  ///< the levelling rotation of gt_levelled
  io::GroundTruth states;      ///< states.csv, read as an EuRoC ground truth (its first 17 columns)
  std::vector<io::StampedState> stamped_states;  ///< states.csv with its σ
  io::GroundTruth gt_biases;   ///< the source trajectory with its biases (hybrid_sources groundtruth.csv)
  std::string summary;         ///< summary.json
  int resets = -1;
};

/// Runs msvio with a preset (config/NAME.yaml) on the hybrid data.
HybridRun runPreset(const std::string& name) {
  HybridRun r;
  r.dir = fs::temp_directory_path() / ("msvio_hybrid_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(r.dir);
  const std::string cmd = std::string("'") + MSVIO_BINARY_DIR + "/bin/msvio' run --quiet --config config/" + name + ".yaml --dataset '" +
                          MSVIO_HYBRID_DIR + "' --out '" + r.dir.string() + "' > '" + r.dir.string() + ".log' 2>&1";
  const int rc = std::system(cmd.c_str());
  EXPECT_EQ(rc, 0) << cmd << "\n" << slurp(r.dir.string() + ".log");
  r.summary = slurp(r.dir / "summary.json");
  try {
    r.resets = nlohmann::json::parse(r.summary).at("resets").get<int>();
  } catch (const std::exception& e) {
    ADD_FAILURE() << r.dir / "summary.json" << ": " << e.what();
  }
  auto kf = io::readTumTrajectory((r.dir / "trajectory_keyframes.tum").string());
  auto cov = io::readCovariance((r.dir / "covariance_keyframes.txt").string());
  auto gt = io::readGroundTruth(std::string(MSVIO_HYBRID_DIR) + "/gt.txt");
  auto st = io::readEurocGroundTruth((r.dir / "states.csv").string());
  auto ss = io::readStates((r.dir / "states.csv").string());
  EXPECT_TRUE(ss.ok()) << ss.status().message();
  if (ss.ok()) r.stamped_states = std::move(*ss);
  auto gb = io::readEurocGroundTruth("../shared/data/hybrid_sources/euroc_v101_first60s/groundtruth.csv");
  EXPECT_TRUE(kf.ok() && cov.ok() && gt.ok() && st.ok() && gb.ok())
      << (kf.ok() ? "" : kf.status().message()) << (cov.ok() ? "" : cov.status().message())
      << (gt.ok() ? "" : gt.status().message()) << (st.ok() ? "" : st.status().message())
      << (gb.ok() ? "" : gb.status().message());
  if (kf.ok()) r.keyframes = std::move(*kf);
  if (cov.ok()) r.covariances = std::move(*cov);
  if (gt.ok()) {
    r.gt = std::move(*gt);
    r.gt_levelled = r.gt;
    DatasetOptions dopt;
    dopt.check_image_files = false;
    auto dataset = openEuroc(MSVIO_HYBRID_DIR, dopt);
    EXPECT_TRUE(dataset.ok()) << dataset.status().message();
    if (dataset.ok()) {
      auto g = eval::estimateReferenceGravity(r.gt.poses, dataset->imuSamples(), {});
      EXPECT_TRUE(g.ok()) << g.status().message();
      if (g.ok()) {
        // Measured: 0.187° (1σ 0.029°); the fit's bias (0.03, 0.14, 0.06) m/s² matches the source's.
        EXPECT_NEAR(g->tilt_deg, 0.187, 0.05);
        eval::levelGroundTruth(g->R_level, &r.gt_levelled);
        r.R_level = g->R_level;
      }
    }
  }
  if (st.ok()) r.states = std::move(*st);
  if (gb.ok()) r.gt_biases = std::move(*gb);
  std::error_code ec;
  fs::remove_all(r.dir, ec);  // everything needed is in memory now
  fs::remove(r.dir.string() + ".log", ec);
  return r;
}

/// Runs msvio once for all tests of this file: the left camera, and both (Ch. 5).
const HybridRun& monoRun() {
  static HybridRun run = runPreset("euroc_mono");
  return run;
}
const HybridRun& stereoRun() {
  static HybridRun run = runPreset("euroc_stereo");
  return run;
}

/// The ATE against the ground truth as recorded (the peer's figures are), the NEES against the
/// levelled one (`levelled`).
eval::EvaluationResult evaluate(const HybridRun& r, const std::string& alignment, bool levelled = false) {
  eval::EvalOptions eo;
  eo.alignment.method = alignment;
  auto ev = eval::evaluateTrajectory(r.keyframes, levelled ? r.gt_levelled : r.gt, &r.covariances, eo);
  EXPECT_TRUE(ev.ok()) << ev.status().message();
  return ev.ok() ? std::move(*ev) : eval::EvaluationResult{};
}

// Measured at this commit: 0.0238 m / 0.55 deg (posyaw; gauge on the first published state and
// pinning the heading about gravity, docs/backend.md), the reference peer 0.0327 m
// (../shared/data/README.md); bounds ~1.5x.
TEST(HybridRealImu, MonoAccuracyPosYaw) {
  const HybridRun& r = monoRun();
  ASSERT_GT(r.keyframes.size(), 400u);
  const eval::EvaluationResult ev = evaluate(r, "4dof");
  std::printf("hybrid real IMU, mono, posyaw ATE %.4f m / %.3f deg over %zu keyframes (%.1f s)\n",
              ev.ate.translation.rmse, ev.ate.rotation.rmse, r.keyframes.size(),
              toSec(r.keyframes.back().t_ns - r.keyframes.front().t_ns));
  EXPECT_LT(ev.ate.translation.rmse, 0.036);
  EXPECT_LT(ev.ate.rotation.rmse, 0.83);
  // The vehicle takes off ~5.4 s after the first IMU sample; tracking starts at the takeoff and
  // covers the flight without a reset (before: a reset 0.2 s after the first initialization).
  EXPECT_EQ(r.resets, 0) << r.summary.substr(0, 400);
  EXPECT_LT(toSec(r.keyframes.front().t_ns - r.gt.poses.front().t_ns), 6.5);
}

// Both cameras synchronized with left->right stereo matching (config/euroc_stereo.yaml,
// docs/multicamera.md "Stereo matching": cam0's keyframe features matched into cam1 are rays of
// the same landmarks; initialized at rest). Measured at this commit: 0.0068 m / 0.46 deg (posyaw;
// without the matching 0.0147 m / 0.77 deg), mono 0.0238 m; the reference peer's stereo 0.0335 m
// (../shared/data/README.md), the goal 0.7 x that = 0.0235 m. NEES (4dof-initial, heading
// and tilt about gravity, levelled reference as in MonoConsistencyPerBlock; gauge sigma_p 1 mm):
// position 1.78 / 3 (0.63 with the default 1 cm), yaw 0.40 / 1, tilt 1.66 / 2, rotation 2.10 / 3
// (unlevelled: tilt 5.36, rotation 5.87).
// Bounds ~1.5x. (The gauge on the first published state, as in euroc_mono.yaml, measured
// 0.0073 m: the preset keeps the thesis' keyframe.)
TEST(HybridRealImu, StereoAccuracyPosYaw) {
  const HybridRun& r = stereoRun();
  ASSERT_GT(r.keyframes.size(), 400u);
  const eval::EvaluationResult ev = evaluate(r, "4dof");
  std::printf("hybrid real IMU, stereo (synchronized, left-right matching), posyaw ATE %.4f m / %.3f deg over %zu keyframes\n",
              ev.ate.translation.rmse, ev.ate.rotation.rmse, r.keyframes.size());
  EXPECT_LT(ev.ate.translation.rmse, 0.010);
  EXPECT_LT(ev.ate.translation.rmse, 0.7 * 0.0335);
  EXPECT_LT(ev.ate.rotation.rmse, 0.7);
  EXPECT_EQ(r.resets, 0) << r.summary.substr(0, 400);
  const eval::EvaluationResult nees = evaluate(r, "4dof-initial", true);
  ASSERT_TRUE(nees.consistency.has_value());
  std::printf("hybrid real IMU, stereo, NEES (4dof-initial, levelled reference): position %.2f/3, yaw %.2f/1, tilt "
              "%.2f/2, rotation %.2f/3\n",
              nees.consistency->position.mean, nees.consistency->yaw.mean, nees.consistency->tilt.mean,
              nees.consistency->rotation.mean);
  EXPECT_GT(nees.consistency->position.mean, 0.5 * 3);
  EXPECT_LT(nees.consistency->position.mean, 1.5 * 1.78);
  EXPECT_LT(nees.consistency->yaw.mean, 2.0 * 1);
  EXPECT_LT(nees.consistency->tilt.mean, 2.0 * 2);
  EXPECT_LT(nees.consistency->rotation.mean, 1.5 * 2.10);
}

// NEES against the first pose's alignment (4dof-initial): the covariance's gauge is the first
// published state (gauge prior on the initial window's newest keyframe, window.gauge.keyframe), so
// that alignment scores the covariance in its own frame, while a whole-trajectory fit would hide
// the drift the covariance describes. Scored against the ground truth levelled by the gravity its
// own IMU measures (its Vicon frame is tilted 0.19°, which no 4-DOF alignment removes; unlevelled
// the tilt NEES is 4.89 / 2). Measured (heading and tilt about gravity, docs/eval.md; the preset's
// gauge sigma_p 1 mm): position 2.16 / 3, yaw 0.485 / 1, tilt 1.69 / 2, rotation 2.21 / 3: each
// within 1.5x of that, and within the issue's [0.5, 2] x dof except yaw, just below it — inside
// the interval one consistent run gives with its N_eff = 5.3 independent poses (0.18-2.51,
// docs/eval.md).
TEST(HybridRealImu, MonoConsistencyPerBlock) {
  const HybridRun& r = monoRun();
  const eval::EvaluationResult ev = evaluate(r, "4dof-initial", true);
  ASSERT_TRUE(ev.consistency.has_value());
  const eval::ConsistencyResult& c = *ev.consistency;
  std::printf("hybrid real IMU, mono, NEES (4dof-initial, levelled reference): position %.2f/3, yaw %.2f/1, tilt "
              "%.2f/2, rotation %.2f/3\n",
              c.position.mean, c.yaw.mean, c.tilt.mean, c.rotation.mean);
  EXPECT_GT(c.position.mean, 0.5 * 3);
  EXPECT_LT(c.position.mean, 1.5 * 2.16);
  EXPECT_GT(c.yaw.mean, 0.485 / 1.5);
  EXPECT_LT(c.yaw.mean, 2.0 * 1);
  EXPECT_GT(c.tilt.mean, 0.5 * 2);
  EXPECT_LT(c.tilt.mean, 1.5 * 1.69);
  EXPECT_GT(c.rotation.mean, 0.5 * 3);
  EXPECT_LT(c.rotation.mean, 1.5 * 2.22);
  // Unlevelled, the reference's tilt dominates the tilt NEES (the reason for levelling).
  const eval::EvaluationResult raw = evaluate(r, "4dof-initial");
  ASSERT_TRUE(raw.consistency.has_value());
  EXPECT_GT(raw.consistency->tilt.mean, 2.0 * c.tilt.mean);
}

// states.csv: velocity and biases against the source trajectory's (its biases are the
// re-generated ground truth's estimates). Measured: velocity 0.016 m/s RMS; b_a 0.020-0.038 m/s^2
// and b_w 0.6-1.2 mrad/s RMS per axis; per-axis NEES with the file's σ about 2 of 3.
TEST(HybridRealImu, StatesVelocityAndBiases) {
  const HybridRun& r = monoRun();
  ASSERT_EQ(r.states.poses.size(), r.keyframes.size());
  ASSERT_FALSE(r.states.velocity.empty());
  ASSERT_FALSE(r.gt_biases.acc_bias.empty());
  const auto& g = r.gt_biases;
  double ba_sq = 0, bw_sq = 0, speed_sq = 0;
  int n = 0;
  std::size_t j = 0;
  for (std::size_t i = 0; i < r.states.poses.size(); ++i) {
    const Timestamp t = r.states.poses[i].t_ns;
    while (j + 1 < g.poses.size() && g.poses[j + 1].t_ns <= t) ++j;
    if (j + 1 >= g.poses.size()) break;
    const double f = static_cast<double>(t - g.poses[j].t_ns) / static_cast<double>(g.poses[j + 1].t_ns - g.poses[j].t_ns);
    const Eigen::Vector3d ba = (1 - f) * g.acc_bias[j] + f * g.acc_bias[j + 1];
    const Eigen::Vector3d bw = (1 - f) * g.gyro_bias[j] + f * g.gyro_bias[j + 1];
    const Eigen::Vector3d v = (1 - f) * g.velocity[j] + f * g.velocity[j + 1];
    const Eigen::Vector3d e_ba = r.states.acc_bias[i] - ba;
    ba_sq += e_ba.squaredNorm();
    bw_sq += (r.states.gyro_bias[i] - bw).squaredNorm();
    speed_sq += std::pow(r.states.velocity[i].norm() - v.norm(), 2);  // frame-free: the speed
    ++n;
  }
  ASSERT_GT(n, 400);
  const double ba_rms = std::sqrt(ba_sq / n), bw_rms = std::sqrt(bw_sq / n), speed_rms = std::sqrt(speed_sq / n);
  std::printf("hybrid real IMU, states.csv vs ground truth: |b_a| err %.4f m/s^2, |b_w| err %.5f rad/s, speed err %.4f m/s RMS\n",
              ba_rms, bw_rms, speed_rms);
  EXPECT_LT(ba_rms, 0.085);
  EXPECT_LT(bw_rms, 0.0022);
  EXPECT_LT(speed_rms, 0.025);
}

// Velocity and bias NEES with states.csv's σ against the source trajectory (velocity through the
// first-pose alignment against the levelled reference, as MonoConsistencyPerBlock; `msvio eval
// --states --level-with-imu` prints the same). Measured: velocity 1.83 / 3, b_a 1.69 / 3, b_ω
// 2.46 / 3 (diagonal): within the issue's [0.5, 2] x dof, bounded within 1.5x of that.
TEST(HybridRealImu, MonoVelocityAndBiasNees) {
  const HybridRun& r = monoRun();
  const eval::EvaluationResult ev = evaluate(r, "4dof-initial", true);
  io::GroundTruth truth = r.gt_biases;
  eval::levelGroundTruth(r.R_level, &truth);
  auto c = eval::compareStates(r.stamped_states, truth, 0.0, 0.25, &ev.alignment);
  ASSERT_TRUE(c.ok()) << c.status().message();
  ASSERT_TRUE(c->has_biases);
  std::printf("hybrid real IMU, mono, states.csv NEES: velocity %.2f/3, b_a %.2f/3, b_w %.2f/3\n",
              c->velocity.nees_diagonal, c->acc_bias.nees_diagonal, c->gyro_bias.nees_diagonal);
  EXPECT_GT(c->velocity.nees_diagonal, 1.83 / 1.5);
  EXPECT_LT(c->velocity.nees_diagonal, 1.83 * 1.5);
  EXPECT_GT(c->acc_bias.nees_diagonal, 1.69 / 1.5);
  EXPECT_LT(c->acc_bias.nees_diagonal, 1.69 * 1.5);
  EXPECT_GT(c->gyro_bias.nees_diagonal, 2.46 / 1.5);
  EXPECT_LT(c->gyro_bias.nees_diagonal, 2.0 * 3);
}

}  // namespace
}  // namespace msvio
