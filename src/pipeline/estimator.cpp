// Estimator: the facade that composes the stages (estimator.h). It converts the inputs once — the
// rig's IMU noise into the options, every camera into the IMU frame, each image stamp onto the
// IMU clock — and routes each measurement: front-end stage, then the shell's hand-over to the
// back-end stage. The stages: frontend_stage.cpp, backend_stage.cpp, odom/odometry_manager.cpp;
// the threads: stage_shell.cpp.
#include "msvio/pipeline/estimator.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <utility>

namespace msvio {
namespace {

/// Angle between a camera's optical axis and the body's −z [rad].
double angleFromDown(const CameraCalibration& c) {
  const Eigen::Vector3d axis_b = c.T_bc.q * Eigen::Vector3d::UnitZ();
  return std::acos(std::max(-1.0, std::min(1.0, -axis_b.z())));
}

/// The planar-ground flow (4.3.1) needs the camera to look at the ground: within 30° of down.
constexpr double kMaxFlowAxisAngle = 30.0 * M_PI / 180.0;

/// The auxiliary estimator's flow camera (estimator.aux.flow_camera, docs/aux.md): the one asked
/// for (an error when it does not look down), or −1's choice — the master when it looks down,
/// else the lowest-index camera that does; none when no camera looks down.
Result<std::optional<int>> auxFlowCamera(const EstimatorOptions& options, const Rig& rig) {
  const int asked = options.odometry.aux.flow_camera;
  const int n = static_cast<int>(rig.cameras.size());
  if (asked >= 0) {
    if (asked >= n) {
      return Status::Errorf("estimator.aux.flow_camera is {} but the rig has {} cameras", asked, n);
    }
    const double a = angleFromDown(rig.cameras[static_cast<size_t>(asked)]);
    if (a > kMaxFlowAxisAngle) {
      return Status::Errorf(
          "estimator.aux.flow_camera {}: its optical axis is {:.1f} deg from the body's -z; the "
          "planar-ground flow "
          "(4.3.1) needs a downward camera (within {:.0f} deg)",
          asked, a * 180.0 / M_PI, kMaxFlowAxisAngle * 180.0 / M_PI);
    }
    return std::optional<int>(asked);
  }
  const int m = options.master_camera;
  if (angleFromDown(rig.cameras[static_cast<size_t>(m)]) <= kMaxFlowAxisAngle) return std::optional<int>(m);
  for (int c = 0; c < n; ++c) {
    if (angleFromDown(rig.cameras[static_cast<size_t>(c)]) <= kMaxFlowAxisAngle) return std::optional<int>(c);
  }
  return std::optional<int>();
}

/// The depth stream of the depth-aided auxiliary velocity (7.5, docs/aux.md): the one registered to
/// flow_camera when it is asked for (an error when it has none), else to the master, else to the
/// lowest-index camera that has one; an error when the rig has no depth stream.
Result<DepthCalibration> auxDepthStream(const EstimatorOptions& options, const Rig& rig) {
  auto of = [&rig](int cam) -> const DepthCalibration* {
    for (const DepthCalibration& d : rig.depth) {
      if (d.camera_index == cam) return &d;
    }
    return nullptr;
  };
  if (rig.depth.empty()) {
    return Status::Error(
        "estimator.aux.velocity_source is depth but the rig has no depth stream (a depthN/ folder, "
        "dataset.use_depth: true)");
  }
  const int asked = options.odometry.aux.flow_camera;
  if (asked >= 0) {
    if (const DepthCalibration* d = of(asked)) return *d;
    return Status::Errorf(
        "estimator.aux.flow_camera {}: the depth-aided velocity needs a depth stream registered to "
        "it, and none is",
        asked);
  }
  if (const DepthCalibration* d = of(options.master_camera)) return *d;
  const DepthCalibration* best = nullptr;
  for (const DepthCalibration& d : rig.depth) {
    if (!best || d.camera_index < best->camera_index) best = &d;
  }
  return *best;
}

}  // namespace

Result<std::unique_ptr<Estimator>> Estimator::create(const EstimatorOptions& options_in, const Rig& rig) {
  if (Status s = rig.validate(); !s.ok()) return s;
  // IMU noise precedence (docs/architecture.md): the rig's calibration, then configured overrides.
  EstimatorOptions options = options_in;
  options.imu = options_in.imu.withNoiseFrom(rig.imu);
  // The preintegrations carry the intrinsics Jacobian the window's IMU factors need, none otherwise.
  options.imu.intrinsics_jacobians = options.window.calibration.imu_intrinsics;
  if (Status s = validateOptions(options); !s.ok()) return s;
  const bool has_depth = !rig.depth.empty();
  const bool depth_velocity = auxUsesDepth(options.odometry.aux, has_depth);
  if (options.odometry.aux.mode == AuxMode::kOn && !rig.rangefinder && !(depth_velocity && has_depth)) {
    return Status::Error(
        depth_velocity
            ? "estimator.aux.mode is on but the rig has neither a rangefinder (range0/sensor.yaml) nor a "
              "depth stream for the depth-aided velocity (depthN/, dataset.use_depth)"
            : "estimator.aux.mode is on but the rig has no rangefinder (range0/sensor.yaml)");
  }
  if (options.master_camera >= static_cast<int>(rig.cameras.size())) {
    return Status::Errorf("estimator: master camera {} but the rig has {} cameras", options.master_camera,
                          rig.cameras.size());
  }
  const bool aux = auxRuns(options.odometry.aux, rig.rangefinder.has_value(), has_depth);
  std::optional<int> flow_camera;
  std::optional<DepthCalibration> aux_depth;
  if (aux && depth_velocity) {
    auto d = auxDepthStream(options, rig);
    if (!d.ok()) return d.status();
    aux_depth = *d;
    flow_camera = d->camera_index;
  } else if (aux) {
    auto fc = auxFlowCamera(options, rig);
    if (!fc.ok()) return fc.status();
    flow_camera = *fc;
  }
  // The estimator's body frame is the IMU (exact for an IMU anywhere on the rig, no angular
  // acceleration needed): every camera is re-expressed in it once, here.
  std::vector<CameraCalibration> cameras = rig.cameras;
  if (!rig.imuIsBody()) {
    for (size_t k = 0; k < cameras.size(); ++k) cameras[k].T_bc = rig.T_ic(static_cast<int>(k));
  }
  // One front-end stage per camera used: the master's, with multicamera.mode on every other
  // camera's (Ch. 5), and the auxiliary estimator's flow camera; off, other secondary images are
  // ignored as before multi-camera support.
  const int m = options.master_camera;
  const bool all = options.multicamera.mode != MultiCameraMode::kOff;
  std::vector<std::unique_ptr<FrontendStage>> stages(cameras.size());
  for (size_t k = 0; k < cameras.size(); ++k) {
    const int cam = static_cast<int>(k);
    if (cam != m && !all && flow_camera != cam) continue;
    auto stage = FrontendStage::create(options, cameras[k], rig.cameras[k].time_offset_ns, cam, cam == m,
                                       k < rig.masks.size() ? rig.masks[k] : cv::Mat());
    if (!stage.ok()) return stage.status();
    stages[k] = std::move(*stage);
  }
  std::optional<StereoMatcher> stereo;
  if (options.multicamera.stereo.enabled) {
    const int right = options.multicamera.stereo.camera;
    if (right >= static_cast<int>(cameras.size())) {
      return Status::Errorf("estimator.multicamera.stereo.camera {} but the rig has {} cameras", right,
                            cameras.size());
    }
    auto matcher = StereoMatcher::create(options.multicamera.stereo, cameras[static_cast<size_t>(m)],
                                         cameras[static_cast<size_t>(right)]);
    if (!matcher.ok()) return matcher.status();
    stereo = std::move(*matcher);
  }
  // The planned future poses of the information-gain selection (6.1.3), read once.
  std::shared_ptr<const selection::MotionPredictor> predictor;
  if (!options.window.selection.reference_file.empty()) {
    if (options.window.selection.strategy != TrailSelectionStrategy::kInformationGain) {
      return Status::Errorf("estimator.window.selection.reference_file '{}' is used by the information_gain "
                            "strategy only (strategy: {})",
                            options.window.selection.reference_file, enumName(options.window.selection.strategy));
    }
    auto loaded = selection::loadReferenceTrajectory(options.window.selection.reference_file);
    if (!loaded.ok()) return Status::Errorf("estimator.window.selection.reference_file: {}", loaded.status().message());
    predictor = std::move(*loaded);
  }
  auto est = std::unique_ptr<Estimator>(
      new Estimator(options, rig, std::move(cameras), std::move(stages), aux, flow_camera, aux_depth));
  est->stereo_ = std::move(stereo);
  if (predictor) est->backend_.setMotionPredictor(std::move(predictor));
  return est;
}

Estimator::Estimator(const EstimatorOptions& options, Rig rig, std::vector<CameraCalibration> cameras,
                     std::vector<std::unique_ptr<FrontendStage>> stages, bool aux,
                     std::optional<int> flow_camera, std::optional<DepthCalibration> aux_depth)
    : options_(options),
      rig_(std::move(rig)),
      frontends_(std::move(stages)),
      clock_(options.master_camera),
      good_run_(frontends_.size(), 0),
      poor_run_(frontends_.size(), 0),
      odom_(options.odometry, options.imu, rig_.imu.T_bi, rig_.imuIsBody()),
      backend_(options, rig_, std::move(cameras),
               frontends_[static_cast<size_t>(options.master_camera)]->calibration().fx, odom_),
      aux_depth_(std::move(aux_depth)),
      shell_(StageShell::modeOf(options), backend_) {
  if (aux) {
    // The auxiliary estimator (4.3) in the IMU frame. The flow camera's tracks (auxFlowCamera)
    // give the flow velocity; without a downward camera the UKF has the altitude only.
    // With a depth stream (7.5) the flow camera is the depth's camera and the velocity is 3D.
    AuxSensors sensors;
    sensors.gravity = options.imu.gravity_magnitude;
    sensors.rangefinder = rig_.rangefinder.has_value();
    if (rig_.rangefinder) {
      sensors.T_ir = rig_.imu.T_bi.inverse() * rig_.rangefinder->T_br;
      sensors.range_max_m = rig_.rangefinder->max_range_m;
      sensors.range_noise_m = rig_.rangefinder->noise_std_m;
    }
    sensors.depth = aux_depth_.has_value();
    if (flow_camera) {
      sensors.T_ic = rig_.T_ic(*flow_camera);
      // A master camera hands over every tracked image, not only keyframes; a secondary one does anyway.
      frontends_[static_cast<size_t>(*flow_camera)]->setEveryFrame(true);
      backend_.setAuxFlowCamera(*flow_camera);
    }
    odom_.enableAux(options.odometry.aux, sensors);
  } else if (restModeRuns(options.odometry.aux, rig_.rangefinder.has_value(), !rig_.depth.empty())) {
    // Without a rangefinder: the held pose at rest from the IMU's stillness (docs/aux.md).
    odom_.enableRestMode(options.odometry.aux.rest, options.odometry.aux.estimator);
  }
}

void Estimator::updateKeyframeClock(const FrontendResult& r) {
  const size_t cam = static_cast<size_t>(r.cam_id);
  const bool good = !r.dark && r.tracked >= options_.failure.min_tracked_features;
  good_run_[cam] = good ? good_run_[cam] + 1 : 0;
  poor_run_[cam] = good ? 0 : poor_run_[cam] + 1;
  const MultiCameraOptions& mc = options_.multicamera;
  int to = clock_;
  if (r.cam_id == clock_ && poor_run_[cam] >= mc.handover_frames) {
    // The camera tracking well for the longest takes over (ties: the lower index).
    int best_run = 0;
    for (size_t c = 0; c < frontends_.size(); ++c) {
      if (!frontends_[c] || static_cast<int>(c) == clock_) continue;
      if (good_run_[c] > best_run) {
        best_run = good_run_[c];
        to = static_cast<int>(c);
      }
    }
  }
  const int master = options_.master_camera;
  if (clock_ != master && r.cam_id == master && good_run_[cam] >= mc.handback_frames) to = master;
  if (to == clock_) return;
  frontends_[static_cast<size_t>(clock_)]->setKeyframeClock(false);
  frontends_[static_cast<size_t>(to)]->setKeyframeClock(true);
  clock_ = to;
}

void Estimator::matchStereo(const FrontendStage& fe, FrontendResult& r) {
  const int left = options_.master_camera;
  const int right = options_.multicamera.stereo.camera;
  if (r.cam_id != left && r.cam_id != right) return;
  const Timestamp tol = static_cast<Timestamp>(std::llround(options_.multicamera.sync_tolerance_s * 1e9));
  auto same = [tol](Timestamp a, Timestamp b) { return std::abs(a - b) <= tol; };
  auto run = [&](const StereoHalf& l, const cv::Mat& right_image) {
    auto m = stereo_->match(l.features, l.image, right_image, right);
    if (!m.ok()) return;
    r.stereo = std::move(*m);
    r.stereo_ms = stereo_->lastStats().ms;
  };
  if (r.cam_id == left) {
    stereo_left_.reset();
    last_left_t_ = r.t_ns;
    // The matches belong to the master's keyframes (while it holds the keyframe clock).
    if (r.dark || !r.is_keyframe || clock_ != left) return;
    StereoHalf l{r.t_ns, fe.equalizedImage(), r.frame};
    if (stereo_right_ && same(stereo_right_->t_ns, r.t_ns)) {  // the right image came first
      run(l, stereo_right_->image);
      stereo_right_.reset();
      return;
    }
    l.image = l.image.clone();  // the tracker reuses its buffer for the next frame
    stereo_left_ = std::move(l);
    return;
  }
  stereo_right_.reset();
  if (r.dark) return;
  if (stereo_left_ && same(stereo_left_->t_ns, r.t_ns)) {
    run(*stereo_left_, fe.equalizedImage());
    stereo_left_.reset();
    return;
  }
  // The master frame of this instant may still come (then it is kept for it); it has come when
  // the master's latest frame is of this instant or later.
  if (!last_left_t_ || *last_left_t_ < r.t_ns - tol)
    stereo_right_ = StereoHalf{r.t_ns, fe.equalizedImage().clone(), {}};
}

bool Estimator::usesCamera(int cam_id) const {
  return cam_id >= 0 && cam_id < static_cast<int>(frontends_.size()) && frontends_[static_cast<size_t>(cam_id)];
}

Status Estimator::addRange(const RangeSample& s) {
  if (!odom_.auxEnabled()) return Status::Ok();
  if (last_range_t_ && s.t_ns <= *last_range_t_) {
    return Status::Errorf("range sample at {} ns is not after the previous one ({} ns): ignored", s.t_ns,
                          *last_range_t_);
  }
  last_range_t_ = s.t_ns;
  shell_.handRange(s);
  return Status::Ok();
}

Estimator::~Estimator() = default;

Status Estimator::addImu(const ImuSample& s) {
  if (Status st = checkImuSample(options_.imu, s); !st.ok()) return st;
  for (const auto& fe : frontends_) {
    if (!fe) continue;
    if (Status st = fe->addImu(s); !st.ok()) return st;
  }
  shell_.handImu(s);
  return Status::Ok();
}

Status Estimator::addImage(const ImageFrame& frame_cam) { return addImage(frame_cam, nullptr); }

Status Estimator::addImage(const ImageFrame& frame_cam, const DepthFrame* depth) {
  const bool known = frame_cam.cam_id >= 0 && frame_cam.cam_id < static_cast<int>(frontends_.size());
  FrontendStage* fe = known ? frontends_[static_cast<size_t>(frame_cam.cam_id)].get() : nullptr;
  if (!fe) return Status::Ok();  // a camera without a stage (multicamera.mode off): ignored
  // The one place a camera stamp enters: from here on (rotation prediction, preintegration
  // intervals, initialization, outputs) every stage sees the IMU clock, t_imu = t_cam + t_d.
  ImageFrame frame = frame_cam;
  frame.t_ns = fe->imuTime(frame_cam.t_ns);
  FrontendResult r;
  Status st;
  try {
    st = fe->checkImage(frame);
    if (st.ok()) {
      // Pipelined: may wait for the back-end (before the front-end's clock starts, so
      // timing.csv shows the front-end's work).
      const Eigen::Vector3d b_w = shell_.predictionBias();
      st = fe->track(frame, b_w, r);
    }
  } catch (const std::exception& e) {
    // OpenCV and Eigen report some failures by throwing: the frame is rejected like bad input.
    return Status::Errorf("image at {} ns: front-end error: {}: ignored", frame.t_ns, e.what());
  }
  if (!r.accepted) return st;  // rejected before the back-end needs to know about it
  if (aux_depth_ && r.cam_id == aux_depth_->camera_index) {
    // The features' depths from the registered depth image (7.3), for the auxiliary velocity.
    if (depth) {
      ++depth_use_.images_with_depth;
      const CameraCalibration& c = fe->calibration();
      Status ds =
          attachDepth(depth->depth, c.width, c.height, aux_depth_->min_range_m, aux_depth_->max_range_m,
                      options_.odometry.aux.depth_image, r.frame, &depth_use_.lookup);
      if (!ds.ok() && st.ok()) st = ds;
    } else {
      ++depth_use_.images_without_depth;
    }
  }
  if (stereo_) {
    try {
      matchStereo(*fe, r);
    } catch (const std::exception& e) {  // OpenCV: the matches of this instant are lost, nothing else
      stereo_left_.reset();
      stereo_right_.reset();
      if (st.ok()) st = Status::Errorf("image at {} ns: stereo matching error: {}", frame.t_ns, e.what());
    }
  }
  if (options_.multicamera.handover) updateKeyframeClock(r);
  shell_.handImage(std::move(r));
  return st;
}

void Estimator::flush() { shell_.flush(); }

}  // namespace msvio
