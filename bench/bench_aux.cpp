// The auxiliary estimator's cost (issue 14's budget: <= 5 us per IMU sample, <= 0.2 ms per camera
// frame for the auxiliary estimator and manager together): one IMU sample (attitude filter + UKF
// prediction, 4.40), one range reading (altitude correction, 4.45), one downward frame of 150
// tracks (planar flow + velocity correction, 4.29-4.34, 4.47), and the odometry manager's final
// stream step (state machine + row) per IMU sample; the depth-aided variant (7.5): one frame's
// depth lookups (150 features, bilinear) and one frame of 150 tracks with depth (3D-2D
// translation solve + 3D velocity correction, 7.45-7.48).
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "msvio/aux/aux_estimator.h"
#include "msvio/core/so3.h"
#include "msvio/frontend/depth_lookup.h"
#include "msvio/odom/odometry_manager.h"

namespace msvio {
namespace {

const Pose kDown(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())), Eigen::Vector3d(0, 0, -0.05));

AuxSensors sensors() {
  AuxSensors s;
  s.T_ir = kDown;
  s.T_ic = kDown;
  return s;
}

ImuSample hover(Timestamp t) {
  ImuSample s;
  s.t_ns = t;
  s.acc = Eigen::Vector3d(0.01, -0.02, 9.81);
  s.gyro = Eigen::Vector3d(0.01, 0.02, -0.01);
  return s;
}

/// Two frames of n ground tracks seen from 1 m, the second moved by 1 cm.
std::pair<FeatureFrame, FeatureFrame> frames(int n) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> U(-0.5, 0.5);
  FeatureFrame a, b;
  for (int k = 0; k < n; ++k) {
    FeatureObservation o;
    o.id = k;
    o.xn = Eigen::Vector2d(U(rng), U(rng));
    a.features.push_back(o);
    o.xn += Eigen::Vector2d(0.01, 0.0);
    b.features.push_back(o);
  }
  return {a, b};
}

void BM_AuxImuSample(benchmark::State& state) {
  AuxEstimator aux(AuxOptions{}, sensors());
  Timestamp t = 0;
  aux.addImu(hover(t));
  aux.addRange(RangeSample{t, 1.0});
  for (auto _ : state) {
    t += 5'000'000;
    aux.addImu(hover(t));
  }
}
BENCHMARK(BM_AuxImuSample);

void BM_AuxRange(benchmark::State& state) {
  AuxEstimator aux(AuxOptions{}, sensors());
  Timestamp t = 0;
  aux.addImu(hover(t));
  for (auto _ : state) {
    t += 20'000'000;
    aux.addRange(RangeSample{t, 1.0});
  }
}
BENCHMARK(BM_AuxRange);

void BM_AuxDownwardFrame(benchmark::State& state) {
  AuxEstimator aux(AuxOptions{}, sensors());
  Timestamp t = 0;
  aux.addImu(hover(t));
  aux.addRange(RangeSample{t, 1.0});
  const auto [a, b] = frames(static_cast<int>(state.range(0)));
  bool odd = false;
  for (auto _ : state) {
    t += 50'000'000;
    aux.addFeatures(odd ? b : a, t);
    odd = !odd;
  }
}
BENCHMARK(BM_AuxDownwardFrame)->Arg(150);

void BM_AuxDepthFrame(benchmark::State& state) {
  AuxSensors s = sensors();
  s.depth = true;
  s.rangefinder = false;  // the UKF starts at the first IMU sample
  AuxEstimator aux(AuxOptions{}, s);
  Timestamp t = 0;
  aux.addImu(hover(t));
  auto [a, b] = frames(static_cast<int>(state.range(0)));
  for (auto* f : {&a, &b}) {
    for (auto& o : f->features) o.depth_m = 1.0 + 0.1 * o.xn.x();
  }
  bool odd = false;
  for (auto _ : state) {  // one IMU sample (for the UKF's start and the gyro rotation) and one frame
    t += 50'000'000;
    aux.addImu(hover(t));
    aux.addFeatures(odd ? b : a, t);
    odd = !odd;
  }
  // (the frames alternate ±0.2 m/s, so the UKF gates some; the rest are used)
  state.counters["used"] = aux.stats().depth_accepted;
  state.counters["gated"] = aux.stats().depth_gated;
}
BENCHMARK(BM_AuxDepthFrame)->Arg(150);

void BM_DepthLookup(benchmark::State& state) {
  cv::Mat depth(480, 752, CV_32FC1);
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) depth.at<float>(v, u) = static_cast<float>(1.0 + 0.001 * u);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  FeatureFrame f;
  for (int k = 0; k < state.range(0); ++k) {
    FeatureObservation o;
    o.id = k;
    o.px = Eigen::Vector2d(750 * U(rng), 478 * U(rng));
    f.features.push_back(o);
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(attachDepth(depth, 752, 480, 0.1, 10.0, DepthLookupOptions{}, f).ok());
  }
}
BENCHMARK(BM_DepthLookup)->Arg(150);

void BM_OdometryFinalStreamSample(benchmark::State& state) {
  ImuOptions imu;
  OdometryManager odom(OdometryOptions{}, imu, Pose(), true);
  AuxiliaryOdometryOptions ao;
  odom.enableAux(ao, sensors());
  odom.setImuRateCallback([](const OdometryOutput& o) { benchmark::DoNotOptimize(o.t_ns); });
  Timestamp t = 0;
  (void)odom.propagate(hover(t));
  odom.addRange(RangeSample{t, 1.0});
  for (auto _ : state) {
    t += 5'000'000;
    const ImuSample s = hover(t);
    const bool p = odom.propagate(s);
    odom.publishImuRate(s, p, EstimatorStatus::kInitializing);
  }
}
BENCHMARK(BM_OdometryFinalStreamSample);

/// The whole per-IMU-sample step of the manager while the primary is published (nominal) and the
/// auxiliary UKF runs in standby (AuxiliaryOdometryOptions::standby, the default): the primary's
/// propagation, the auxiliary estimator's IMU step, the state machine with the agreement checks,
/// the row. Range readings at 50 Hz are in the loop (every 4th sample), as in flight.
void BM_OdometryStandbyNominalSample(benchmark::State& state) {
  ImuOptions imu;
  OdometryManager odom(OdometryOptions{}, imu, Pose(), true);
  AuxiliaryOdometryOptions ao;
  odom.enableAux(ao, sensors());
  odom.setImuRateCallback([](const OdometryOutput& o) { benchmark::DoNotOptimize(o.t_ns); });
  Timestamp t = 0;
  std::vector<ImuSample> seen;
  auto step = [&](EstimatorStatus st) {
    t += 5'000'000;
    const ImuSample s = hover(t);
    seen.push_back(s);
    if (t % 20'000'000 == 0) odom.addRange(RangeSample{t, 1.0});
    const bool p = odom.propagate(s);
    odom.publishImuRate(s, p, st);
  };
  // Airborne (range 1 m > the takeoff threshold) for 0.5 s, then a primary that agrees.
  for (int k = 0; k < 100; ++k) step(EstimatorStatus::kInitializing);
  SourceState first;
  first.x.t_ns = t;
  first.x.q = Eigen::Quaterniond::Identity();
  odom.beginSegment(first, seen);
  for (int k = 0; k < 20; ++k) step(EstimatorStatus::kTracking);
  if (odom.odometryState() != OdometryState::kNominal) {
    state.SkipWithError("the state machine did not reach nominal");
    return;
  }
  for (auto _ : state) step(EstimatorStatus::kTracking);
  if (odom.odometryState() != OdometryState::kNominal) state.SkipWithError("left nominal");
}
BENCHMARK(BM_OdometryStandbyNominalSample);

/// The range-less rest mode's per-IMU-sample step at rest (estimator.aux.rest): stillness test,
/// the held row.
void BM_RestModeSample(benchmark::State& state) {
  ImuOptions imu;
  OdometryManager odom(OdometryOptions{}, imu, Pose(), true);
  const AuxOptions ao;
  RestModeOptions ro;
  ro.enabled = true;
  odom.enableRestMode(ro, ao);
  odom.setImuRateCallback([](const OdometryOutput& o) { benchmark::DoNotOptimize(o.t_ns); });
  Timestamp t = 0;
  for (auto _ : state) {
    t += 5'000'000;
    const ImuSample s = hover(t);
    const bool p = odom.propagate(s);
    odom.publishImuRate(s, p, EstimatorStatus::kWaitingForMotion);
  }
}
BENCHMARK(BM_RestModeSample);

}  // namespace
}  // namespace msvio
