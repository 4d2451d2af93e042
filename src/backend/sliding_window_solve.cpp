// SlidingWindow: the optimization problem (Ceres or WindowSolver), the solves, the information
// matrix and the latest-state covariance (4.1). Bookkeeping and marginalization: sliding_window.cpp.
#include <ceres/ceres.h>

#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <chrono>

#include "msvio/backend/covariance.h"
#include "msvio/backend/factors/anchored_reprojection_factor.h"
#include "msvio/backend/factors/bias_prior.h"
#include "msvio/backend/factors/calibrated_reprojection_factor.h"
#include "msvio/backend/factors/calibration_prior.h"
#include "msvio/backend/factors/gauge_prior.h"
#include "msvio/backend/factors/first_estimate.h"
#include "msvio/backend/factors/imu_factor.h"
#include "msvio/backend/factors/imu_intrinsics_prior.h"
#include "msvio/backend/factors/interpolated_reprojection_factor.h"
#include "msvio/backend/factors/reprojection_factor.h"
#include "msvio/backend/manifold.h"
#include "msvio/backend/sliding_window.h"
#include "msvio/backend/window_solver.h"
#include "msvio/core/so3.h"
#include "sliding_window_internal.h"

namespace msvio {

// ---- The terms of the window problem (3.168)-(3.173) ------------------------------------------

void SlidingWindow::describeKeyframeBlocks(Problem& p) const {
  // Block 2k: keyframe k's pose, 2k + 1: its speed/bias.
  for (size_t k = 0; k < keyframes_.size(); ++k) {
    p.addBlock(Problem::BlockKind::kPose, static_cast<int>(k), makeBlockInfo(keyframes_[k]->pose, BlockManifold::kPose));
    p.addBlock(Problem::BlockKind::kSpeedBias, static_cast<int>(k),
               makeBlockInfo(keyframes_[k]->sb, BlockManifold::kEuclidean, 9));
  }
}

int SlidingWindow::calibrationBlock(Problem& p, int cam, bool extrinsic_block) {
  CalibrationState& st = calib_[static_cast<size_t>(cam)];
  double* address = extrinsic_block ? st.T_ic : st.time_offset_s;
  const int found = p.findBlock(address);
  if (found >= 0) return found;
  ++p.num_globals;
  return p.addBlock(Problem::BlockKind::kGlobal, p.num_globals - 1,
                    extrinsic_block ? makeBlockInfo(address, BlockManifold::kPose)
                                    : makeBlockInfo(address, BlockManifold::kEuclidean, 1));
}

int SlidingWindow::euclideanGlobalBlock(Problem& p, double* address, int size) {
  const int found = p.findBlock(address);
  if (found >= 0) return found;
  ++p.num_globals;
  return p.addBlock(Problem::BlockKind::kGlobal, p.num_globals - 1,
                    makeBlockInfo(address, BlockManifold::kEuclidean, size));
}

int SlidingWindow::accScaleBlock(Problem& p) { return euclideanGlobalBlock(p, acc_scale_, 3); }

int SlidingWindow::imuIntrinsicsBlock(Problem& p) {
  return euclideanGlobalBlock(p, imu_intrinsics_, kImuIntrinsicsDim);
}

void SlidingWindow::describeImuFactor(Problem& p, int k, bool repropagate) {
  // IMU factor (3.169) between keyframes k − 1 and k.
  const Eigen::Vector3d g_w(0, 0, -imu_options_.gravity_magnitude);
  Keyframe& kj = *keyframes_[static_cast<size_t>(k)];
  Keyframe& ki = *keyframes_[static_cast<size_t>(k - 1)];
  if (!kj.imu_from_prev) return;
  if (kj.imu_from_prev->deltaT() > options_.max_imu_factor_dt_s) {
    ++p.num_long_imu_skipped;
    return;
  }
  Preintegrator& pre = *kj.imu_from_prev;
  const Eigen::Map<const Eigen::Vector3d> b_a(ki.sb + 3), b_w(ki.sb + 6);
  const ImuIntrinsicsEstimation model = options_.calibration.imu_intrinsics;
  ImuIntrinsicsVector x_lin = ImuIntrinsicsVector::Zero();  // the correction pre is integrated at
  if (model == ImuIntrinsicsEstimation::kFull) {
    // Re-propagated at the current intrinsics when they moved too far (B.3.4), like the biases.
    Eigen::Matrix3d L_a, L_w;
    fullIntrinsics(&L_a, &L_w);
    if (repropagate) pre.repropagateIfNeeded(b_a, b_w, L_a, L_w);
    x_lin = intrinsicsCorrection(pre.linearizationAccIntrinsics(), pre.linearizationGyroIntrinsics(),
                                 imu_options_.L_a, imu_options_.L_w);
  } else if (repropagate) {
    pre.repropagateIfNeeded(b_a, b_w);
  }
  auto factor = ImuFactor::create(pre, g_w, model, x_lin);
  if (!factor.ok()) return;
  if (model != ImuIntrinsicsEstimation::kNone) {
    const int block = model == ImuIntrinsicsEstimation::kAccScale ? accScaleBlock(p) : imuIntrinsicsBlock(p);
    p.addResidual(withFirstEstimates(std::move(*factor), {ki.pose, ki.sb, kj.pose, kj.sb, nullptr}), nullptr,
                  {2 * (k - 1), 2 * (k - 1) + 1, 2 * k, 2 * k + 1, block}, -1, Problem::Term::kImu);
    return;
  }
  p.addResidual(withFirstEstimates(std::move(*factor), {ki.pose, ki.sb, kj.pose, kj.sb}), nullptr,
                {2 * (k - 1), 2 * (k - 1) + 1, 2 * k, 2 * k + 1}, -1, Problem::Term::kImu);
}

Status SlidingWindow::describeTrail(Problem& p, Trail& t) {
  // One landmark and its observations (3.170-3.171): the anchor observation (anchored bearing)
  // and one reprojection per other observer, with the camera's calibration blocks when estimated.
  const TrailKey key(t.cam_id, t.id);
  const CameraCalibration& cam = cameras_[static_cast<size_t>(t.cam_id)];
  const Eigen::Matrix2d sqrt_info = normalizedPlaneSqrtInfo(options_.pixel_noise_px, cam.fx, cam.fy);
  // An observation with an extra σ (an interpolated pseudo-observation's estimated error,
  // multicamera.interpolation_noise) is weighted by σ² = σ_px² + (f_x σ_xn)².
  auto weight = [&](const Keyframe& kf) -> Eigen::Matrix2d {
    const auto it = kf.obs_sigma.find(key);
    if (it == kf.obs_sigma.end()) return sqrt_info;
    const double extra_px = cam.fx * it->second;
    return normalizedPlaneSqrtInfo(std::sqrt(options_.pixel_noise_px * options_.pixel_noise_px + extra_px * extra_px),
                                   cam.fx, cam.fy);
  };
  Keyframe* anchor = t.observers.front();
  const Eigen::Vector2d& h = anchor->obs.at(key);
  if (p.landmark_values.size() + 3 > p.landmark_values.capacity())
    return Status::Error("SlidingWindow: landmark buffer too small");  // would move the blocks
  double* lm = p.landmark_values.data() + p.landmark_values.size();
  p.landmark_values.insert(p.landmark_values.end(), t.lm, t.lm + 3);
  const int landmark = static_cast<int>(p.landmark_trails.size());
  p.landmark_trails.push_back(&t);
  // Inverse-depth model (3.136): only ρ is a parameter; anchored bearing: all of λ, with the
  // anchor observation as a residual of its own.
  const int lm_block = p.addBlock(Problem::BlockKind::kLandmark, landmark,
                                  anchored_bearing_ ? makeBlockInfo(lm, BlockManifold::kEuclidean, 3)
                                                    : makeBlockInfo(lm + 2, BlockManifold::kEuclidean, 1));
  p.landmark_block.push_back(lm_block);
  const OnlineCalibrationOptions& oc = options_.calibration;
  const CalibrationBlocks cal{oc.estimate_extrinsics, oc.estimate_time_offset};
  int globals[2];
  int num_globals = 0;
  if (cal.extrinsic) globals[num_globals++] = calibrationBlock(p, t.cam_id, true);
  const int offset_block = cal.time_offset ? calibrationBlock(p, t.cam_id, false) : -1;
  if (cal.time_offset) globals[num_globals++] = offset_block;
  if (anchored_bearing_) {
    if (cal.time_offset) {
      const auto v = anchor->velocity.find(key);
      p.addResidual(std::make_unique<TimeShiftedAnchorFactor>(
                        h, v != anchor->velocity.end() ? v->second : Eigen::Vector2d::Zero(), anchor->time_offset_s,
                        weight(*anchor)),
                    p.reprojection_loss.get(), {lm_block, offset_block}, landmark, Problem::Term::kTrail);
    } else {
      p.addResidual(std::make_unique<AnchorObservationFactor>(h, weight(*anchor)), p.reprojection_loss.get(), {lm_block},
                    landmark, Problem::Term::kTrail);
    }
  }
  const int anchor_index = static_cast<int>(indexOf(anchor));
  const std::optional<PoseInterpolation> anchor_bracket = observationBracket(*anchor, key);
  for (size_t j = 1; j < t.observers.size(); ++j) {
    Keyframe* obs = t.observers[j];
    const Eigen::Vector2d& z_j = obs->obs.at(key);
    const std::optional<PoseInterpolation> obs_bracket = observationBracket(*obs, key);
    if (anchor_bracket || obs_bracket) {
      // Pose interpolation (App. F, F.16): the distinct keyframe poses of the two observations.
      int kf_of_block[InterpolatedReprojectionFactor::kMaxPoses];
      int num_poses = 0;
      auto block = [&](int k) {
        for (int i = 0; i < num_poses; ++i)
          if (kf_of_block[i] == k) return i;
        kf_of_block[num_poses] = k;
        return num_poses++;
      };
      auto slots = [&](const std::optional<PoseInterpolation>& br, int k) {
        if (!br) {
          const int b = block(k);
          return PoseInterpolation{b, b, 0.0};
        }
        const int a = block(br->a);
        return PoseInterpolation{a, block(br->b), br->lambda};
      };
      const PoseInterpolation at_anchor = slots(anchor_bracket, anchor_index);
      const PoseInterpolation at_obs = slots(obs_bracket, static_cast<int>(indexOf(obs)));
      std::vector<const double*> first(static_cast<size_t>(num_poses) + 1, nullptr);
      int ids[5] = {-1, -1, -1, -1, -1};
      for (int i = 0; i < num_poses; ++i) {
        first[static_cast<size_t>(i)] = keyframes_[static_cast<size_t>(kf_of_block[i])]->pose;
        ids[i] = 2 * kf_of_block[i];
      }
      ids[num_poses] = lm_block;
      auto cost = withFirstEstimates(
          std::make_unique<InterpolatedReprojectionFactor>(num_poses, at_anchor, at_obs, anchored_bearing_ ? 3 : 1, h,
                                                           z_j, cam.T_bc, cam.T_bc, weight(*obs)),
          first);
      p.addResidual(std::move(cost), p.reprojection_loss.get(), ids, num_poses + 1, landmark, Problem::Term::kTrail);
      ++p.num_reprojection;
      continue;
    }
    // observation_pose_from_imu: an observation away from its keyframe's time is the keyframe's
    // with the body motion across the gap in front of the extrinsic (T_bk_bt T_bc), held fixed in
    // this solve and recomputed from the new state in the next (observationOffset).
    const Pose T_bc_anchor = options_.observation_pose_from_imu ? observationOffset(*anchor, key) * cam.T_bc : cam.T_bc;
    const Pose T_bc_obs = options_.observation_pose_from_imu ? observationOffset(*obs, key) * cam.T_bc : cam.T_bc;
    std::unique_ptr<ceres::CostFunction> factor;
    if (cal.any()) {
      const auto v = obs->velocity.find(key);
      factor = std::make_unique<CalibratedReprojectionFactor>(
          z_j, v != obs->velocity.end() ? v->second : Eigen::Vector2d::Zero(), obs->time_offset_s, extrinsic(t.cam_id),
          weight(*obs), cal);
    } else if (anchored_bearing_) {
      factor = std::make_unique<AnchoredReprojectionFactor>(z_j, T_bc_anchor, T_bc_obs, weight(*obs));
    } else {
      factor = std::make_unique<ReprojectionFactor>(h, z_j, T_bc_anchor, T_bc_obs, weight(*obs));
    }
    auto cost = withFirstEstimates(std::move(factor), {anchor->pose, obs->pose, nullptr});
    const int observer_index = static_cast<int>(indexOf(obs));
    int ids[5] = {2 * anchor_index, 2 * observer_index, lm_block, -1, -1};
    for (int g = 0; g < num_globals; ++g) ids[3 + g] = globals[g];
    p.addResidual(std::move(cost), p.reprojection_loss.get(), ids, 3 + num_globals, landmark, Problem::Term::kTrail);
    ++p.num_reprojection;
  }
  // Synchronized stereo rays (5.1.1): the trail seen by another camera of an observing keyframe.
  // At the anchor the pose cancels and the residual holds the landmark alone (its depth through
  // the baseline: scale without motion); at a later keyframe it is the reprojection (3.137-3.142)
  // with the observing camera's extrinsic. The cross-camera factors use the rig's extrinsics, so
  // they stay out while the extrinsics are estimated (EstimatorOptions::validate refuses that).
  if (cal.any()) return Status::Ok();
  for (size_t j = 0; j < t.observers.size(); ++j) {
    Keyframe* obs = t.observers[j];
    const auto c = obs->cross.find(key);
    if (c == obs->cross.end()) continue;
    const CameraCalibration& cam2 = cameras_[static_cast<size_t>(c->second.cam)];
    const Eigen::Matrix2d sqrt_info2 = normalizedPlaneSqrtInfo(options_.pixel_noise_px, cam2.fx, cam2.fy);
    if (j == 0) {
      std::unique_ptr<ceres::CostFunction> factor;
      if (anchored_bearing_) {
        factor = std::make_unique<AnchoredSameFrameFactor>(c->second.xn, cam.T_bc, cam2.T_bc, sqrt_info2);
      } else {
        factor =
            std::make_unique<ReprojectionFactorSameFrame>(h, c->second.xn, cam.T_bc, cam2.T_bc, sqrt_info2);
      }
      p.addResidual(std::move(factor), p.reprojection_loss.get(), {lm_block}, landmark,
                    Problem::Term::kTrail);
    } else {
      std::unique_ptr<ceres::CostFunction> factor;
      if (anchored_bearing_) {
        factor = std::make_unique<AnchoredReprojectionFactor>(c->second.xn, cam.T_bc, cam2.T_bc, sqrt_info2);
      } else {
        factor = std::make_unique<ReprojectionFactor>(h, c->second.xn, cam.T_bc, cam2.T_bc, sqrt_info2);
      }
      auto cost = withFirstEstimates(std::move(factor), {anchor->pose, obs->pose, nullptr});
      const int observer_index = static_cast<int>(indexOf(obs));
      p.addResidual(std::move(cost), p.reprojection_loss.get(),
                    {2 * anchor_index, 2 * observer_index, lm_block}, landmark, Problem::Term::kTrail);
    }
    ++p.num_reprojection;
  }
  return Status::Ok();
}

void SlidingWindow::describeFirstWindowPriors(Problem& p, bool refresh_gauge) {
  // Until the first marginalization: the gauge prior (4.2.3) on one keyframe of the initial
  // window (GaugePriorOptions::keyframe: the thesis' first, or the newest, whose state is the first
  // one published), the bias prior and the calibration prior; the first marginalization carries
  // them into its prior (the gauge either with the keyframe it holds, or as a carried term).
  if (gauge_kf_ == nullptr) return;
  const int gauge_block = 2 * static_cast<int>(indexOf(gauge_kf_));
  if (refresh_gauge) gauge_pose_ = gauge_kf_->T_wb();  // at its value before this solve
  if (!gauge_pose_) return;
  p.addResidual(std::make_unique<GaugePriorFactor>(*gauge_pose_, options_.gauge), nullptr, {gauge_block}, -1,
                Problem::Term::kFirstWindowPrior);
  if (options_.bias_prior.enabled()) {
    p.addResidual(std::make_unique<BiasPriorFactor>(bias_prior_acc_, bias_prior_gyro_, options_.bias_prior), nullptr,
                  {1}, -1, Problem::Term::kFirstWindowPrior);
  }
  // Calibration priors on the blocks this problem holds (cameras with trails in it, the IMU).
  const OnlineCalibrationOptions& oc = options_.calibration;
  if (const int s = p.findBlock(acc_scale_); s >= 0) {
    p.addResidual(std::make_unique<ScalePriorFactor>(acc_scale_prior_mean_, oc.prior_acc_scale), nullptr, {s}, -1,
                  Problem::Term::kFirstWindowPrior);
  }
  if (const int l = p.findBlock(imu_intrinsics_); l >= 0) {  // (B.98)
    p.addResidual(
        std::make_unique<ImuIntrinsicsPriorFactor>(imu_intrinsics_prior_mean_, intrinsicsPriorSigma(oc)),
        nullptr, {l}, -1, Problem::Term::kFirstWindowPrior);
  }
  for (size_t cam = 0; cam < calib_.size(); ++cam) {
    const CalibrationState& st = calib_[cam];
    const int ext = p.findBlock(st.T_ic), off = p.findBlock(st.time_offset_s);
    if (ext >= 0) {
      p.addResidual(std::make_unique<ExtrinsicPriorFactor>(st.prior_mean.T_ic, oc.prior_translation_m,
                                                           oc.prior_rotation_rad),
                    nullptr, {ext}, -1, Problem::Term::kFirstWindowPrior);
    }
    if (off >= 0) {
      p.addResidual(std::make_unique<TimeOffsetPriorFactor>(st.prior_mean.time_offset_s, oc.prior_time_offset_s),
                    nullptr, {off}, -1, Problem::Term::kFirstWindowPrior);
    }
  }
}

Status SlidingWindow::describePrior(Problem& p, const std::shared_ptr<const MarginalizationPrior>& prior) {
  Problem::PriorTerm term{prior, {}};
  for (const auto& b : prior->blocks) {
    int id = p.findBlock(b.address);
    if (id < 0) {
      // A calibration block that no residual of this problem uses (its camera lost its trails).
      for (size_t cam = 0; cam < calib_.size() && id < 0; ++cam) {
        if (b.address == calib_[cam].T_ic) id = calibrationBlock(p, static_cast<int>(cam), true);
        if (b.address == calib_[cam].time_offset_s) id = calibrationBlock(p, static_cast<int>(cam), false);
      }
    }
    if (id < 0 && b.address == acc_scale_) id = accScaleBlock(p);
    if (id < 0 && b.address == imu_intrinsics_) id = imuIntrinsicsBlock(p);
    if (id < 0) return Status::Error("SlidingWindow: a marginalization prior holds a block outside the window");
    term.blocks.push_back(id);
  }
  p.priors.push_back(std::move(term));
  return Status::Ok();
}

Status SlidingWindow::describeSolve(Problem& p, const std::vector<Trail*>& trails, bool gauge_prior) {
  describeKeyframeBlocks(p);
  // Calibration blocks come before any landmark (their values live in calib_).
  if (estimatesCalibration()) {
    std::vector<char> used(calib_.size(), 0);
    for (const Trail* t : trails) used[static_cast<size_t>(t->cam_id)] = 1;
    for (size_t cam = 0; cam < calib_.size(); ++cam) {
      if (!used[cam]) continue;
      if (options_.calibration.estimate_extrinsics) calibrationBlock(p, static_cast<int>(cam), true);
      if (options_.calibration.estimate_time_offset) calibrationBlock(p, static_cast<int>(cam), false);
    }
  }
  if (options_.calibration.estimatesAccScale()) accScaleBlock(p);
  if (options_.calibration.estimatesFullIntrinsics()) imuIntrinsicsBlock(p);
  for (int k = 1; k < static_cast<int>(keyframes_.size()); ++k) describeImuFactor(p, k, true);
  p.reprojection_loss.reset(makeReprojectionLoss(options_.cauchy_scale));
  p.landmark_values.reserve(3 * trails.size());  // no reallocation: the block addresses stay valid
  for (Trail* t : trails) {
    if (Status s = describeTrail(p, *t); !s.ok()) return s;
  }
  for (const auto& prior : priors_) {
    if (Status s = describePrior(p, prior); !s.ok()) return s;
  }
  if (priors_.empty() && gauge_prior) describeFirstWindowPriors(p, true);
  return Status::Ok();
}

Status SlidingWindow::describeMarginalization(Problem& p, const std::vector<Trail*>& trails) {
  describeKeyframeBlocks(p);
  const Keyframe* k0 = keyframes_.front().get();
  for (const auto& prior : priors_) {
    bool touches = false;
    for (const auto& b : prior->blocks) touches = touches || b.address == k0->pose || b.address == k0->sb;
    if (!touches) continue;
    if (Status s = describePrior(p, prior); !s.ok()) return s;
  }
  if (estimatesCalibration()) {
    // The calibration blocks of the trails' cameras exist before the first-window priors look
    // for them (the first marginalization carries the calibration prior).
    for (const Trail* t : trails) {
      if (options_.calibration.estimate_extrinsics) calibrationBlock(p, t->cam_id, true);
      if (options_.calibration.estimate_time_offset) calibrationBlock(p, t->cam_id, false);
    }
  }
  if (options_.calibration.estimatesAccScale()) accScaleBlock(p);
  if (options_.calibration.estimatesFullIntrinsics()) imuIntrinsicsBlock(p);
  if (priors_.empty()) describeFirstWindowPriors(p, false);
  if (keyframes_.size() > 1) describeImuFactor(p, 1, false);
  p.reprojection_loss.reset(makeReprojectionLoss(options_.cauchy_scale));
  p.landmark_values.reserve(3 * trails.size());
  for (Trail* t : trails) {
    if (Status s = describeTrail(p, *t); !s.ok()) return s;
  }
  return Status::Ok();
}

// ---- Consumers --------------------------------------------------------------------------------

Status SlidingWindow::toCeres(Problem& p) {
  p.problem = std::make_unique<ceres::Problem>(Problem::ceresOptions());
  ceres::Problem& problem = *p.problem;
  for (const auto& b : p.blocks) {
    if (b.kind == Problem::BlockKind::kLandmark) continue;  // added with their residuals, in trail order
    problem.AddParameterBlock(b.address(), b.info.ambient_size,
                              b.info.manifold == BlockManifold::kPose ? &p.pose_manifold : nullptr);
  }
  std::vector<double*> ptrs;
  auto add = [&](const Problem::Residual& r) {
    ptrs.clear();
    for (int i = 0; i < r.num_blocks; ++i) {
      const Problem::Block& b = p.blocks[static_cast<size_t>(r.blocks[static_cast<size_t>(i)])];
      if (b.kind == Problem::BlockKind::kLandmark && !problem.HasParameterBlock(b.address()))
        problem.AddParameterBlock(b.address(), b.info.ambient_size);
      ptrs.push_back(b.address());
    }
    return problem.AddResidualBlock(const_cast<ceres::CostFunction*>(r.cost),
                                    const_cast<ceres::LossFunction*>(r.loss), ptrs);
  };
  // Order: IMU factors and trails, the marginalization priors, then the first-window priors.
  p.residual_ids.assign(p.residuals.size(), nullptr);
  for (size_t i = 0; i < p.residuals.size(); ++i) {
    if (p.residuals[i].term != Problem::Term::kFirstWindowPrior) p.residual_ids[i] = add(p.residuals[i]);
  }
  for (const auto& prior : p.priors) {
    ptrs.clear();
    for (int id : prior.blocks) ptrs.push_back(p.blocks[static_cast<size_t>(id)].address());
    p.owned.push_back(std::make_unique<MarginalizationFactor>(prior.prior));
    p.prior_ids.push_back(problem.AddResidualBlock(p.owned.back().get(), nullptr, ptrs));
  }
  for (size_t i = 0; i < p.residuals.size(); ++i) {
    if (p.residuals[i].term == Problem::Term::kFirstWindowPrior) p.residual_ids[i] = add(p.residuals[i]);
  }
  return Status::Ok();
}

Status SlidingWindow::toNative(Problem& p, WindowSolver& solver) {
  const int num_kf = static_cast<int>(keyframes_.size());
  solver.reset(num_kf, anchored_bearing_ ? 3 : 1);
  for (int k = 0; k < num_kf; ++k) {
    std::copy_n(keyframes_[static_cast<size_t>(k)]->pose, 7, solver.pose(k));
    std::copy_n(keyframes_[static_cast<size_t>(k)]->sb, 9, solver.speedBias(k));
  }
  // Description block → solver block (keyframes and globals) or landmark index.
  std::vector<SolverBlock> state(p.blocks.size());
  for (size_t i = 0; i < p.blocks.size(); ++i) {
    const Problem::Block& b = p.blocks[i];
    switch (b.kind) {
      case Problem::BlockKind::kPose: state[i] = SolverBlock::pose(b.index); break;
      case Problem::BlockKind::kSpeedBias: state[i] = SolverBlock::speedBias(b.index); break;
      case Problem::BlockKind::kGlobal: {
        auto g = solver.addGlobalBlock(b.info.address, b.info.manifold, b.info.ambient_size);
        if (!g.ok()) return g.status();
        state[i] = SolverBlock::global(*g);
        break;
      }
      case Problem::BlockKind::kLandmark: break;
    }
  }
  // Landmark i of the description is the solver's landmark i.
  for (const int lm_block : p.landmark_block) solver.addLandmark(p.blocks[static_cast<size_t>(lm_block)].info.address);
  std::vector<int> globals;
  std::vector<SolverBlock> blocks;
  for (const Problem::Residual& r : p.residuals) {
    if (r.landmark >= 0) {
      const int l = r.landmark;
      const bool on_poses = p.blocks[static_cast<size_t>(r.blocks[0])].kind == Problem::BlockKind::kPose;
      globals.clear();
      for (int i = on_poses ? 3 : 1; i < r.num_blocks; ++i)
        globals.push_back(state[static_cast<size_t>(r.blocks[static_cast<size_t>(i)])].index);
      const Status s = on_poses ? solver.addLandmarkResidual(r.cost, r.loss,
                                                             p.blocks[static_cast<size_t>(r.blocks[0])].index,
                                                             p.blocks[static_cast<size_t>(r.blocks[1])].index, l, globals)
                                : solver.addLandmarkOnlyResidual(r.cost, r.loss, l, globals);
      if (!s.ok()) return s;
      continue;
    }
    blocks.clear();
    for (int i = 0; i < r.num_blocks; ++i) blocks.push_back(state[static_cast<size_t>(r.blocks[static_cast<size_t>(i)])]);
    if (Status s = solver.addStateResidual(r.cost, r.loss, blocks); !s.ok()) return s;
  }
  for (const auto& prior : p.priors) {
    blocks.clear();
    for (int id : prior.blocks) blocks.push_back(state[static_cast<size_t>(id)]);
    if (Status s = solver.addPrior(prior.prior, blocks); !s.ok()) return s;
  }
  return Status::Ok();
}

Status SlidingWindow::toMarginalizationBuilder(const Problem& p, MarginalizationBuilder& builder) const {
  // Blocks are declared in the order residuals first use them (the prior's column order), after
  // the leaving keyframe's two blocks; the builder evaluates each residual at once.
  builder.addParameterBlock(p.blocks[0].info);
  builder.addParameterBlock(p.blocks[1].info);
  auto declare = [&](const Problem::Residual& r) {
    for (int i = 0; i < r.num_blocks; ++i) builder.addParameterBlock(p.blocks[static_cast<size_t>(r.blocks[static_cast<size_t>(i)])].info);
  };
  auto add = [&](const Problem::Residual& r) {
    declare(r);
    std::vector<const double*> ptrs;
    bool touches_k0 = r.landmark >= 0;  // trails: their landmark is marginalized
    for (int i = 0; i < r.num_blocks; ++i) {
      const int id = r.blocks[static_cast<size_t>(i)];
      touches_k0 = touches_k0 || id < 2;
      ptrs.push_back(p.blocks[static_cast<size_t>(id)].info.address);
    }
    // A first-window calibration prior touches only kept blocks: carried into the prior as is.
    return touches_k0 ? builder.addResidualBlock(r.cost, r.loss, ptrs) : builder.addCarriedResidualBlock(r.cost, r.loss, ptrs);
  };
  // Order: the priors, the first-window priors, the IMU factor, the trails.
  for (const auto& prior : p.priors) {
    for (const auto& b : prior.prior->blocks) builder.addParameterBlock(b);
    if (Status s = builder.addPrior(*prior.prior); !s.ok()) return s;
  }
  for (const Problem::Term term : {Problem::Term::kFirstWindowPrior, Problem::Term::kImu, Problem::Term::kTrail}) {
    for (const auto& r : p.residuals) {
      if (r.term != term) continue;
      if (Status s = add(r); !s.ok()) return s;
    }
  }
  return Status::Ok();
}

void SlidingWindow::readSolution(const Problem& p, const WindowSolver* native) {
  if (native != nullptr) {
    for (size_t k = 0; k < keyframes_.size(); ++k) {
      std::copy_n(native->pose(static_cast<int>(k)), 7, keyframes_[k]->pose);
      std::copy_n(native->speedBias(static_cast<int>(k)), 9, keyframes_[k]->sb);
    }
    int g = 0;
    for (const auto& b : p.blocks) {
      if (b.kind != Problem::BlockKind::kGlobal) continue;
      std::copy_n(native->global(g++), b.info.ambient_size, b.address());
    }
    for (size_t i = 0; i < p.landmark_trails.size(); ++i) {
      const double* l = native->landmark(static_cast<int>(i));
      if (anchored_bearing_) {
        std::copy_n(l, 3, p.landmark_trails[i]->lm);
      } else {
        p.landmark_trails[i]->lm[2] = l[0];
      }
    }
    return;
  }
  for (size_t i = 0; i < p.landmark_trails.size(); ++i) {
    std::copy(p.landmark_values.begin() + 3 * static_cast<long>(i), p.landmark_values.begin() + 3 * static_cast<long>(i) + 3,
              p.landmark_trails[i]->lm);
  }
}

Status SlidingWindow::solveCeres(const std::vector<Trail*>& trails, WindowSolveSummary& out) {
  Problem p;
  if (Status s = describeSolve(p, trails, true); !s.ok()) return s;
  if (Status s = toCeres(p); !s.ok()) return s;
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.trust_region_strategy_type = options_.trust_region == TrustRegionStrategy::kLevenbergMarquardt
                                     ? ceres::LEVENBERG_MARQUARDT
                                     : ceres::DOGLEG;
  so.max_num_iterations = options_.max_iterations;
  so.function_tolerance = options_.function_tolerance;
  so.parameter_tolerance = options_.parameter_tolerance;
  if (options_.max_solver_time_s > 0) so.max_solver_time_in_seconds = options_.max_solver_time_s;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  // Schur elimination order: the landmarks (group 0, contiguous, so in trail order), then each
  // keyframe block in its own group in window order, then the calibration blocks — never address
  // order (deterministic).
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (const int b : p.landmark_block) ordering->AddElementToGroup(p.blocks[static_cast<size_t>(b)].address(), 0);
  int group = 1;
  for (const auto& b : p.blocks) {
    if (b.kind == Problem::BlockKind::kPose || b.kind == Problem::BlockKind::kSpeedBias)
      ordering->AddElementToGroup(b.address(), group++);
  }
  for (const auto& b : p.blocks) {
    if (b.kind == Problem::BlockKind::kGlobal) ordering->AddElementToGroup(b.address(), group++);
  }
  so.linear_solver_ordering = ordering;
  ceres::Solver::Summary summary;
  ceres::Solve(so, p.problem.get(), &summary);
  if (!summary.IsSolutionUsable()) return Status::Error("SlidingWindow: solver failed: " + summary.message);
  readSolution(p, nullptr);

  out.iterations = static_cast<int>(summary.iterations.size()) - 1;
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.num_features = static_cast<int>(trails.size());
  out.num_reprojection = p.num_reprojection;
  out.num_long_imu_skipped = p.num_long_imu_skipped;
  out.solve_time_s = summary.total_time_in_seconds;

  // Latest-state covariance (4.1) from the final Jacobian — before any trail is removed:
  // the Schur complement of the landmarks, then the newest keyframe's 15 states last.
  const auto t_cov = std::chrono::steady_clock::now();
  if (auto S = reducedStateInformation(p); S.ok()) {
    auto cov = blockCovariance(*S, static_cast<int>(S->cols()) - 15, 15);
    if (cov.ok()) {
      last_hessian_latest_cov_ = *cov;
      has_latest_cov_ = true;
    }
    const int global_dim = static_cast<int>(S->cols()) - 15 * static_cast<int>(keyframes_.size());
    if (global_dim > 0) {
      if (auto gcov = blockCovariance(*S, 0, global_dim); gcov.ok()) readCalibrationSigma(p, *gcov);
    }
  }
  out.covariance_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_cov).count();
  return Status::Ok();
}

Status SlidingWindow::solveNative(const std::vector<Trail*>& trails, WindowSolveSummary& out) {
  if (!native_) native_ = std::make_unique<WindowSolver>();
  WindowSolver& solver = *native_;
  Problem p;
  if (Status s = describeSolve(p, trails, true); !s.ok()) return s;
  if (Status s = toNative(p, solver); !s.ok()) return s;
  WindowSolverOptions so;
  so.trust_region = options_.trust_region;
  so.max_iterations = options_.max_iterations;
  so.function_tolerance = options_.function_tolerance;
  so.parameter_tolerance = options_.parameter_tolerance;
  so.max_time_s = options_.max_solver_time_s;
  auto summary = solver.solve(so);
  if (!summary.ok()) return Status::Error("SlidingWindow: solver failed: " + summary.status().message());
  readSolution(p, &solver);
  out.iterations = summary->iterations;
  out.initial_cost = summary->initial_cost;
  out.final_cost = summary->final_cost;
  out.num_features = static_cast<int>(trails.size());
  out.num_reprojection = p.num_reprojection;
  out.num_long_imu_skipped = p.num_long_imu_skipped;
  // Latest-state covariance (4.1): the final linearization's reduced system (landmarks
  // eliminated, undamped), the newest keyframe's 15 states last.
  const auto t_cov = std::chrono::steady_clock::now();
  Eigen::Matrix<double, 15, 15> cov;
  Eigen::MatrixXd global_cov;  // the calibration blocks' (App. E), when estimated
  if (solver.latestCovariance(options_.marginalization.eigenvalue_threshold, cov,
                              p.num_globals > 0 ? &global_cov : nullptr)
          .ok()) {
    last_hessian_latest_cov_ = cov;
    has_latest_cov_ = true;
    if (p.num_globals > 0) readCalibrationSigma(p, global_cov);
  }
  out.covariance_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_cov).count();
  return Status::Ok();
}

Result<Eigen::MatrixXd> SlidingWindow::hessian(Problem& p) const {
  if (!p.problem) return Status::Error("SlidingWindow::hessian: no Ceres problem");
  ceres::Problem::EvaluateOptions eo;
  for (const int b : p.landmark_block) eo.parameter_blocks.push_back(p.blocks[static_cast<size_t>(b)].address());
  for (const auto& b : p.blocks) {
    if (b.kind == Problem::BlockKind::kPose || b.kind == Problem::BlockKind::kSpeedBias)
      eo.parameter_blocks.push_back(b.address());
  }
  for (const auto& b : p.blocks) {
    if (b.kind == Problem::BlockKind::kGlobal) eo.parameter_blocks.push_back(b.address());
  }
  ceres::CRSMatrix crs;
  if (!p.problem->Evaluate(eo, nullptr, nullptr, nullptr, &crs)) {
    return Status::Error("SlidingWindow: Jacobian evaluation failed");
  }
  // H = JᵀJ from the sparse Jacobian (dense would cost O(rows · cols²)).
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(crs.values.size());
  for (int r = 0; r < crs.num_rows; ++r) {
    for (int i = crs.rows[r]; i < crs.rows[r + 1]; ++i) triplets.emplace_back(r, crs.cols[i], crs.values[i]);
  }
  Eigen::SparseMatrix<double> J(crs.num_rows, crs.num_cols);
  J.setFromTriplets(triplets.begin(), triplets.end());
  return Eigen::MatrixXd(Eigen::SparseMatrix<double>(J.transpose() * J));
}

std::unique_ptr<ceres::CostFunction> SlidingWindow::withFirstEstimates(
    std::unique_ptr<ceres::CostFunction> cost, const std::vector<const double*>& blocks) const {
  if (!options_.first_estimate_jacobians || priors_.empty()) return cost;
  std::vector<const double*> first(blocks.size(), nullptr);
  bool any = false;
  for (size_t i = 0; i < blocks.size(); ++i) {
    for (const auto& prior : priors_) {
      for (size_t b = 0; b < prior->blocks.size() && blocks[i] != nullptr; ++b) {
        if (prior->blocks[b].address == blocks[i]) {
          first[i] = prior->x0[b].data();
          any = true;
        }
      }
    }
  }
  if (!any) return cost;
  return std::make_unique<FirstEstimateCostFunction>(std::move(cost), std::move(first));
}

Result<Eigen::MatrixXd> SlidingWindow::reducedStateInformation(Problem& p) const {
  // Information of the states with the landmarks eliminated (3.188 with m = the landmarks), in
  // the native solver's order [calibration blocks | 15 per keyframe], built from the residual
  // blocks' tangent Jacobians (robust loss applied as in the solver): each landmark touches only
  // the states that observe it, so its elimination is a low-rank update of their blocks —
  // O(Σ observers²) instead of forming and reducing the full sparse JᵀJ.
  const ceres::Problem& problem = *p.problem;
  std::vector<int> offset(p.blocks.size(), -1);
  int global_dim = 0;
  for (size_t i = 0; i < p.blocks.size(); ++i) {
    if (p.blocks[i].kind != Problem::BlockKind::kGlobal) continue;
    offset[i] = global_dim;
    global_dim += p.blocks[i].info.tangent_size;
  }
  for (size_t i = 0; i < p.blocks.size(); ++i) {
    const Problem::Block& b = p.blocks[i];
    if (b.kind == Problem::BlockKind::kPose) offset[i] = global_dim + 15 * b.index;
    if (b.kind == Problem::BlockKind::kSpeedBias) offset[i] = global_dim + 15 * b.index + 6;
  }
  const int n = global_dim + 15 * static_cast<int>(keyframes_.size());
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(n, n);
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  std::vector<double*> blocks;
  std::vector<RowMatrix> J;
  std::vector<double*> jac;
  std::vector<int> offsets;
  double cost = 0.0;
  // Residual blocks on states only (IMU, priors): JᵀJ into S. Landmark residuals: grouped by
  // landmark, with H_ll and the state couplings u accumulated, then the rank-ld update.
  std::vector<std::pair<ceres::ResidualBlockId, int>> state_ids;  // (id, −1) or (id, landmark)
  for (size_t i = 0; i < p.residuals.size(); ++i) state_ids.emplace_back(p.residual_ids[i], p.residuals[i].landmark);
  for (ceres::ResidualBlockId id : p.prior_ids) state_ids.emplace_back(id, -1);
  auto evaluate = [&](ceres::ResidualBlockId id, int landmark_block_address_index) -> Status {
    problem.GetParameterBlocksForResidualBlock(id, &blocks);
    const int rows = problem.GetCostFunctionForResidualBlock(id)->num_residuals();
    J.resize(blocks.size());
    jac.resize(blocks.size());
    offsets.resize(blocks.size());
    for (size_t k = 0; k < blocks.size(); ++k) {
      const int bi = p.findBlock(blocks[k]);
      offsets[k] = bi >= 0 && bi != landmark_block_address_index ? offset[static_cast<size_t>(bi)] : -1;
      if (bi < 0) return Status::Error("SlidingWindow: a residual uses a block outside the window");
      J[k].resize(rows, problem.ParameterBlockTangentSize(blocks[k]));
      jac[k] = J[k].data();
    }
    if (!problem.EvaluateResidualBlock(id, true, &cost, nullptr, jac.data())) {
      return Status::Error("SlidingWindow: residual evaluation failed (covariance)");
    }
    return Status::Ok();
  };
  for (const auto& [id, landmark] : state_ids) {
    if (landmark >= 0) continue;
    if (Status s = evaluate(id, -1); !s.ok()) return s;
    for (size_t a = 0; a < blocks.size(); ++a) {
      for (size_t c = 0; c < blocks.size(); ++c) {
        S.block(offsets[a], offsets[c], J[a].cols(), J[c].cols()).noalias() += J[a].transpose() * J[c];
      }
    }
  }
  const double eps = options_.marginalization.eigenvalue_threshold;
  std::vector<std::vector<size_t>> of_landmark(p.landmark_trails.size());
  for (size_t i = 0; i < p.residuals.size(); ++i) {
    if (p.residuals[i].landmark >= 0) of_landmark[static_cast<size_t>(p.residuals[i].landmark)].push_back(i);
  }
  std::vector<std::pair<int, Eigen::MatrixXd>> u;  // (state offset, H_state,landmark)
  for (size_t l = 0; l < of_landmark.size(); ++l) {
    const int lm_block = p.landmark_block[l];
    const int ld = p.blocks[static_cast<size_t>(lm_block)].info.tangent_size;
    Eigen::MatrixXd H_ll = Eigen::MatrixXd::Zero(ld, ld);
    u.clear();
    for (const size_t ri : of_landmark[l]) {
      if (Status s = evaluate(p.residual_ids[ri], lm_block); !s.ok()) return s;
      size_t lk = 0;
      for (size_t k = 0; k < blocks.size(); ++k) {
        if (offsets[k] < 0) lk = k;
      }
      H_ll.noalias() += J[lk].transpose() * J[lk];
      for (size_t a = 0; a < blocks.size(); ++a) {
        if (a == lk) continue;
        for (size_t c = 0; c < blocks.size(); ++c) {
          if (c == lk) continue;
          S.block(offsets[a], offsets[c], J[a].cols(), J[c].cols()).noalias() += J[a].transpose() * J[c];
        }
        auto it = std::find_if(u.begin(), u.end(), [&](const auto& e) { return e.first == offsets[a]; });
        if (it == u.end()) {
          u.emplace_back(offsets[a], Eigen::MatrixXd::Zero(J[a].cols(), ld));
          it = u.end() - 1;
        }
        it->second.noalias() += J[a].transpose() * J[lk];
      }
    }
    // Pseudo-inverse of H_ll (an unconstrained landmark direction contributes nothing).
    const Eigen::MatrixXd H_ll_inv = thresholdedPseudoInverse(H_ll, eps);
    for (const auto& [oa, ua] : u) {
      const Eigen::MatrixXd uH = ua * H_ll_inv;
      for (const auto& [oc, uc] : u) S.block(oa, oc, ua.rows(), uc.rows()).noalias() -= uH * uc.transpose();
    }
  }
  return S;
}

Result<WindowInformation> SlidingWindow::information(bool with_gauge_prior) {
  auto trails = selectTrails();
  if (!trails.ok()) return trails.status();
  Problem p;
  if (Status s = describeSolve(p, *trails, with_gauge_prior); !s.ok()) return s;
  if (Status s = toCeres(p); !s.ok()) return s;
  auto H = hessian(p);
  if (!H.ok()) return H.status();
  WindowInformation out;
  out.H = std::move(*H);
  out.num_landmark_params = 0;
  for (const int b : p.landmark_block) out.num_landmark_params += p.blocks[static_cast<size_t>(b)].info.tangent_size;
  return out;
}

}  // namespace msvio
