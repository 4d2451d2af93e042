// The native window solver (window_solver.h) against the Ceres reference path: both minimize the
// same cost from the same start, so run to convergence they must reach the same states and the
// same latest-state covariance — on synthetic windows (with and without a marginalization prior,
// dogleg and Levenberg–Marquardt) and along a whole simulated room flight with the oracle
// front-end. Plus: the native path is bit-for-bit deterministic, also under another heap layout.
#include <ceres/autodiff_cost_function.h>
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include "backend/oracle_sim_input.h"
#include "backend/oracle_window.h"
#include "backend/synthetic_window.h"
#include "msvio/backend/factors/anchored_reprojection_factor.h"
#include "msvio/backend/factors/reprojection_factor.h"
#include "msvio/backend/manifold.h"
#include "msvio/backend/sliding_window.h"
#include "msvio/backend/window_solver.h"
#include "msvio/core/so3.h"

namespace msvio {
namespace {

using test::SyntheticFlight;

// Largest difference between two states: positions, velocities and biases relative to
// max(1, |value|) (units m, m/s, m/s², rad/s), rotations as the angle between them [rad].
double stateDifference(const NavState& a, const NavState& b) {
  auto rel = [](const Eigen::Vector3d& x, const Eigen::Vector3d& y) {
    return (x - y).norm() / std::max(1.0, y.norm());
  };
  const double angle = logQuat(Eigen::Quaterniond(a.q.conjugate() * b.q)).norm();
  return std::max({rel(a.p, b.p), rel(a.v, b.v), rel(a.b_a, b.b_a), rel(a.b_w, b.b_w), angle});
}

double windowDifference(const SlidingWindow& a, const SlidingWindow& b) {
  EXPECT_EQ(a.size(), b.size());
  double d = 0.0;
  for (size_t k = 0; k < std::min(a.size(), b.size()); ++k)
    d = std::max(d, stateDifference(a.state(k), b.state(k)));
  return d;
}

double covarianceDifference(const SlidingWindow& a, const SlidingWindow& b) {
  const auto ca = a.latestCovariance(), cb = b.latestCovariance();
  EXPECT_TRUE(ca.ok() && cb.ok());
  if (!ca.ok() || !cb.ok()) return 1.0;
  return (*ca - *cb).norm() / cb->norm();
}

// Run to convergence: the iterates of the two solvers differ (different linear algebra), their
// minimum does not.
SlidingWindowOptions convergedOptions(const std::string& solver, const std::string& trust_region,
                                      const std::string& landmark_model) {
  SlidingWindowOptions wo;
  wo.max_features = 150;
  EXPECT_TRUE(parseEnum(solver, wo.solver));
  // 3-D (anchored bearing) or 1-D (inverse depth) landmarks
  EXPECT_TRUE(parseEnum(landmark_model, wo.landmark_model));
  EXPECT_TRUE(parseEnum(trust_region, wo.trust_region));
  wo.max_iterations = 100;
  wo.function_tolerance = 1e-14;
  wo.parameter_tolerance = 1e-14;
  wo.keyframe_parallax_px = 0.0;  // always marginalize the oldest keyframe
  return wo;
}

const char* const kLandmarkModels[] = {"anchored_bearing", "inverse_depth"};

TEST(WindowSolver, SyntheticWindowConvergesToTheCeresSolution) {
  const SyntheticFlight flight(10);
  for (const std::string model : kLandmarkModels) {
    for (const std::string tr : {"dogleg", "lm"}) {
      auto ceres = flight.start(convergedOptions("ceres", tr, model), 10);
      auto native = flight.start(convergedOptions("native", tr, model), 10);
      const auto sc = ceres->optimize();
      const auto sn = native->optimize();
      ASSERT_TRUE(sc.ok() && sn.ok());
      const double d = windowDifference(*native, *ceres), dc = covarianceDifference(*native, *ceres);
      std::printf(
          "%s, %s: ceres %d iterations, cost %.10g -> %.10g; native %d iterations, cost %.10g -> %.10g | "
          "state difference %.2e, covariance %.2e\n",
          model.c_str(), tr.c_str(), sc->iterations, sc->initial_cost, sc->final_cost, sn->iterations,
          sn->initial_cost, sn->final_cost, d, dc);
      EXPECT_NEAR(sn->initial_cost, sc->initial_cost, 1e-12 * sc->initial_cost);  // same problem
      EXPECT_NEAR(sn->final_cost, sc->final_cost, 1e-9 * sc->final_cost);
      EXPECT_LT(sn->final_cost, 0.1 * sn->initial_cost);  // the start was far from the minimum
      EXPECT_EQ(sn->num_features, sc->num_features);
      EXPECT_EQ(sn->num_reprojection, sc->num_reprojection);
      EXPECT_LT(d, 1e-6);
      EXPECT_LT(dc, 1e-6);
    }
  }
}

// After marginalizations the window carries a dense prior (3.202) over 9 keyframes.
TEST(WindowSolver, WithMarginalizationPriorConvergesToTheCeresSolution) {
  const SyntheticFlight flight(14);
  for (const std::string model : kLandmarkModels) {
    auto ceres = flight.start(convergedOptions("ceres", "dogleg", model), 11);
    auto native = flight.start(convergedOptions("native", "dogleg", model), 11);
    for (size_t k = 11; k <= 13; ++k) {
      for (SlidingWindow* w : {ceres.get(), native.get()}) {
        ASSERT_TRUE(w->optimize().ok());
        auto m = w->marginalize();
        ASSERT_TRUE(m.ok() && *m);
        EXPECT_TRUE(flight.add(*w, k).ok());
      }
      EXPECT_FALSE(native->usesGaugePrior());
    }
    const auto sc = ceres->optimize();
    const auto sn = native->optimize();
    ASSERT_TRUE(sc.ok() && sn.ok());
    const double d = windowDifference(*native, *ceres), dc = covarianceDifference(*native, *ceres);
    std::printf(
        "%s, with prior: ceres %d iterations, cost %.10g; native %d iterations, cost %.10g | state "
        "difference %.2e, covariance %.2e\n",
        model.c_str(), sc->iterations, sc->final_cost, sn->iterations, sn->final_cost, d, dc);
    EXPECT_NEAR(sn->final_cost, sc->final_cost, 1e-7 * sc->final_cost);
    EXPECT_LT(d, 1e-6);
    EXPECT_LT(dc, 1e-6);
  }
}

// Whole oracle runs on simulator output (test_oracle_sim's input, seed 1): converged, every
// keyframe's latest state agrees; with the default 8 iterations both reach the same accuracy.
void checkOracleFlight(const std::string& model, bool whole_flight) {
  const test::OracleInput in = test::simulateOracleInput(
      "scenarios/euroc_room.yaml", 1, 20.0, 1.0,
      "window_solver_room_1_" + model);  // own folder: ctest runs the two models in parallel
  ASSERT_GT(in.keyframes.size(), 150u);
  test::OracleInput head = in;
  head.keyframes.resize(50);  // 5 s
  std::vector<std::vector<NavState>> latest(2);
  for (int s = 0; s < 2; ++s) {
    SlidingWindowOptions wo = convergedOptions(s == 0 ? "ceres" : "native", "dogleg", model);
    wo.keyframe_parallax_px = SlidingWindowOptions().keyframe_parallax_px;
    wo.max_iterations = 30;
    const test::OracleRun r = test::runOracleWindow(
        head, wo, 1, {}, 20, [&](const SlidingWindow& w, size_t) { latest[s].push_back(w.latest()); });
    EXPECT_EQ(r.failed_steps, 0);
  }
  ASSERT_EQ(latest[0].size(), latest[1].size());
  // The first window (gauge prior, 1 s of data) leaves the accelerometer bias weakly observable:
  // there both solvers stop ~1e-6 m/s² apart (both within 1e-4 σ of each other); once the window
  // is constrained by marginalization priors they agree to ~1e-7 and better.
  double worst = 0.0, worst_later = 0.0;
  for (size_t k = 0; k < latest[0].size(); ++k) {
    const double d = stateDifference(latest[1][k], latest[0][k]);
    worst = std::max(worst, d);
    if (k >= 20) worst_later = std::max(worst_later, d);
    if (std::getenv("MSVIO_TEST_SOLVER_VERBOSE")) {
      const NavState& a = latest[1][k];
      const NavState& b = latest[0][k];
      std::printf("k %zu dp %.2e dth %.2e dv %.2e dba %.2e dbw %.2e\n", k, (a.p - b.p).norm(),
                  logQuat(Eigen::Quaterniond(a.q.conjugate() * b.q)).norm(), (a.v - b.v).norm(),
                  (a.b_a - b.b_a).norm(), (a.b_w - b.b_w).norm());
    }
  }
  std::printf(
      "%s, converged oracle run, %zu keyframes: largest latest-state difference native vs ceres %.2e "
      "(from keyframe 20 on: %.2e)\n",
      model.c_str(), latest[0].size(), worst, worst_later);
  EXPECT_LT(worst, 1e-5);
  EXPECT_LT(worst_later, 1e-6);

  if (!whole_flight) return;
  double ate[2];
  for (int s = 0; s < 2; ++s) {
    SlidingWindowOptions wo;
    wo.max_features = 150;
    wo.solver = s == 0 ? WindowSolverType::kCeres : WindowSolverType::kNative;
    EXPECT_TRUE(parseEnum(model, wo.landmark_model));
    const test::OracleRun r = test::runOracleWindow(in, wo, 1);
    EXPECT_EQ(r.failed_steps, 0);
    ate[s] = r.ate_rmse_m;
    std::printf("%s, default options, %s: ATE %.4f m, rot %.3f deg, max error %.4f m\n", model.c_str(),
                enumName(wo.solver), r.ate_rmse_m, r.rot_rmse_deg, r.max_err_m);
  }
  EXPECT_LT(ate[1], 0.05);
  EXPECT_NEAR(ate[1], ate[0], 0.005);
}

TEST(WindowSolver, OracleSimulatorFlightMatchesCeresAnchoredBearing) {
  checkOracleFlight("anchored_bearing", true);
}
// The thesis model: the converged comparison over the first 5 s only; the whole flight at the
// default options is run for the default (anchored) model above — this test is kept short.
TEST(WindowSolver, OracleSimulatorFlightMatchesCeresInverseDepth) {
  checkOracleFlight("inverse_depth", false);
}

// Same input → the same bits, also when the heap is laid out differently (the native solver never
// orders anything by address).
TEST(WindowSolver, IsDeterministicAcrossHeapLayouts) {
  const SyntheticFlight flight(16);
  for (const std::string model : kLandmarkModels) {
    std::vector<std::vector<double>> runs;
    std::vector<std::unique_ptr<char[]>> ballast;
    for (int run = 0; run < 2; ++run) {
      if (run == 1) {
        std::mt19937 rng(5);
        for (int i = 0; i < 300; ++i)
          ballast.emplace_back(new char[16 + rng() % 5000]);  // shift later allocations
      }
      SlidingWindowOptions wo;
      wo.solver = WindowSolverType::kNative;
      EXPECT_TRUE(parseEnum(model, wo.landmark_model));
      wo.keyframe_parallax_px = 0.0;
      auto w = flight.start(wo, 11);
      std::vector<double> bits;
      for (size_t k = 11; k <= flight.states.size(); ++k) {
        auto s = w->optimize();
        ASSERT_TRUE(s.ok());
        bits.push_back(s->final_cost);
        for (size_t i = 0; i < w->size(); ++i) {
          const NavState x = w->state(i);
          for (const double v :
               {x.p.x(), x.p.y(), x.p.z(), x.q.x(), x.q.y(), x.q.z(), x.q.w(), x.v.x(), x.v.y(), x.v.z(),
                x.b_a.x(), x.b_a.y(), x.b_a.z(), x.b_w.x(), x.b_w.y(), x.b_w.z()}) {
            bits.push_back(v);
          }
        }
        auto cov = w->latestCovariance();
        ASSERT_TRUE(cov.ok());
        bits.insert(bits.end(), cov->data(), cov->data() + cov->size());
        if (k == flight.states.size()) break;
        ASSERT_TRUE(w->marginalize().ok());
        EXPECT_TRUE(flight.add(*w, k).ok());
      }
      runs.push_back(std::move(bits));
    }
    ASSERT_EQ(runs[0].size(), runs[1].size());
    EXPECT_EQ(std::memcmp(runs[0].data(), runs[1].data(), runs[0].size() * sizeof(double)), 0) << model;
  }
}

// ρ(s) = s + 0.05 s²: ρ″ > 0, so ceres::Corrector applies its second-order term (the Cauchy loss
// of the window never does). Not a robust loss — only a test of the correction's semantics.
class StiffeningLoss : public ceres::LossFunction {
 public:
  void Evaluate(double s, double rho[3]) const override {
    rho[0] = s + 0.05 * s * s;
    rho[1] = 1.0 + 0.1 * s;
    rho[2] = 0.1;
  }
};

// r = w (x − x0) in ambient coordinates (a valid residual on a manifold block too).
template <int N>
struct AmbientPrior {
  double x0[N];
  double w;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    for (int i = 0; i < N; ++i) r[i] = T(w) * (x[i] - T(x0[i]));
    return true;
  }
};

// A hand-made problem fed to WindowSolver and to ceres::Solve: 3 keyframes (pose priors, speed/
// bias priors), 40 features anchored in keyframe 0 seen by keyframes 1 and 2 with StiffeningLoss:
// inverse depths with ReprojectionFactor, or anchored bearings with AnchoredReprojectionFactor
// plus their AnchorObservationFactor (a residual on the landmark alone). Both solvers converge to
// the same point.
void checkHandMadeProblem(bool anchored) {
  std::mt19937 rng(17);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int K = 3, L = 40, D = anchored ? 3 : 1;
  std::vector<Pose> truth;
  for (int k = 0; k < K; ++k)
    truth.emplace_back(Eigen::Quaterniond(rotZ(0.05 * k)), Eigen::Vector3d(0.3 * k, 0.05 * k, 0));
  const Eigen::Matrix2d S = normalizedPlaneSqrtInfo(1.0, 460.0, 460.0);
  std::vector<std::unique_ptr<ceres::CostFunction>> costs;
  struct Obs {
    int observer, landmark;  // observer −1: the anchor observation (anchored bearings)
  };
  std::vector<Obs> obs;
  std::vector<double> lm0;
  for (int l = 0; l < L; ++l) {
    const Eigen::Vector3d p_w(u(rng), u(rng), 4.0 + u(rng));
    const Eigen::Vector3d a = truth[0].inverse() * p_w;
    const Eigen::Vector2d h = a.head<2>() / a.z() + Eigen::Vector2d(n01(rng), n01(rng)) / 460.0;
    const double rho0 = (1.0 / a.z()) * (1.0 + 0.1 * n01(rng));
    if (anchored) {
      lm0.insert(lm0.end(), {h.x() + 2.0 * n01(rng) / 460.0, h.y() + 2.0 * n01(rng) / 460.0, rho0});
      costs.push_back(std::make_unique<AnchorObservationFactor>(h, S));
      obs.push_back({-1, l});
    } else {
      lm0.push_back(rho0);
    }
    for (int j = 1; j < K; ++j) {
      const Eigen::Vector3d b = truth[j].inverse() * p_w;
      const Eigen::Vector2d z = b.head<2>() / b.z() + Eigen::Vector2d(n01(rng), n01(rng)) / 460.0;
      if (anchored) {
        costs.push_back(std::make_unique<AnchoredReprojectionFactor>(z, Pose(), Pose(), S));
      } else {
        costs.push_back(std::make_unique<ReprojectionFactor>(h, z, Pose(), Pose(), S));
      }
      obs.push_back({j, l});
    }
  }
  const size_t num_landmark_residuals = costs.size();
  std::vector<std::array<double, 7>> pose0(K);
  std::vector<std::array<double, 9>> sb0(K);
  for (int k = 0; k < K; ++k) {
    const Eigen::Quaterniond q =
        (truth[k].q * expQuat(Eigen::Vector3d(0.01 * n01(rng), 0.01 * n01(rng), 0.01 * n01(rng))))
            .normalized();
    const Eigen::Vector3d p = truth[k].p + 0.02 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    pose0[k] = {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
    for (int i = 0; i < 9; ++i) sb0[k][i] = 0.01 * n01(rng);
  }
  // Priors centred on the truth (weight 100 on pose 0: the gauge; 5 elsewhere) and on zero
  // speed/bias (weight 10).
  for (int k = 0; k < K; ++k) {
    auto* fp = new AmbientPrior<7>;
    const Eigen::Quaterniond& q = truth[k].q;
    const double x0[7] = {truth[k].p.x(), truth[k].p.y(), truth[k].p.z(), q.x(), q.y(), q.z(), q.w()};
    std::copy_n(x0, 7, fp->x0);
    fp->w = k == 0 ? 100.0 : 5.0;
    auto* fs = new AmbientPrior<9>;
    std::fill_n(fs->x0, 9, 0.0);
    fs->w = 10.0;
    costs.emplace_back(new ceres::AutoDiffCostFunction<AmbientPrior<7>, 7, 7>(fp));
    costs.emplace_back(new ceres::AutoDiffCostFunction<AmbientPrior<9>, 9, 9>(fs));
  }
  const StiffeningLoss loss;
  for (const bool dogleg : {true, false}) {
    // Native.
    WindowSolver native;
    native.reset(K, D);
    for (int k = 0; k < K; ++k) {
      std::copy_n(pose0[k].data(), 7, native.pose(k));
      std::copy_n(sb0[k].data(), 9, native.speedBias(k));
    }
    for (int l = 0; l < L; ++l) ASSERT_EQ(native.addLandmark(&lm0[static_cast<size_t>(D * l)]), l);
    for (size_t i = 0; i < num_landmark_residuals; ++i) {
      const Status st =
          obs[i].observer < 0
              ? native.addLandmarkOnlyResidual(costs[i].get(), &loss, obs[i].landmark)
              : native.addLandmarkResidual(costs[i].get(), &loss, 0, obs[i].observer, obs[i].landmark);
      ASSERT_TRUE(st.ok()) << st.message();
    }
    for (int k = 0; k < K; ++k) {
      ASSERT_TRUE(
          native.addStateResidual(costs[num_landmark_residuals + 2 * k].get(), nullptr, {SolverBlock::pose(k)}).ok());
      ASSERT_TRUE(
          native.addStateResidual(costs[num_landmark_residuals + 2 * k + 1].get(), nullptr, {SolverBlock::speedBias(k)})
              .ok());
    }
    WindowSolverOptions wso;
    wso.trust_region = dogleg ? TrustRegionStrategy::kDogleg : TrustRegionStrategy::kLevenbergMarquardt;
    wso.max_iterations = 100;
    wso.function_tolerance = wso.parameter_tolerance = 1e-15;
    auto sn = native.solve(wso);
    ASSERT_TRUE(sn.ok()) << sn.status().message();
    // Ceres on the same cost functions.
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    PoseManifold manifold;
    std::vector<std::array<double, 7>> pose = pose0;
    std::vector<std::array<double, 9>> sb = sb0;
    std::vector<double> lm = lm0;
    for (int k = 0; k < K; ++k) {
      problem.AddParameterBlock(pose[k].data(), 7, &manifold);
      problem.AddResidualBlock(costs[num_landmark_residuals + 2 * k].get(), nullptr, pose[k].data());
      problem.AddResidualBlock(costs[num_landmark_residuals + 2 * k + 1].get(), nullptr, sb[k].data());
    }
    for (size_t i = 0; i < num_landmark_residuals; ++i) {
      double* block = &lm[static_cast<size_t>(D * obs[i].landmark)];
      auto* l = const_cast<StiffeningLoss*>(&loss);
      if (obs[i].observer < 0) {
        problem.AddResidualBlock(costs[i].get(), l, block);
      } else {
        problem.AddResidualBlock(costs[i].get(), l, pose[0].data(), pose[obs[i].observer].data(), block);
      }
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_SCHUR;
    so.trust_region_strategy_type = dogleg ? ceres::DOGLEG : ceres::LEVENBERG_MARQUARDT;
    so.max_num_iterations = 100;
    so.function_tolerance = so.parameter_tolerance = 1e-15;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary sc;
    ceres::Solve(so, &problem, &sc);
    ASSERT_TRUE(sc.IsSolutionUsable());
    double d = 0.0;
    for (int k = 0; k < K; ++k) {
      for (int i = 0; i < 7; ++i) d = std::max(d, std::abs(native.pose(k)[i] - pose[k][i]));
      for (int i = 0; i < 9; ++i) d = std::max(d, std::abs(native.speedBias(k)[i] - sb[k][i]));
    }
    // Landmark coordinates relative to their size (bearings ~0.2, inverse depths ~0.25 1/m).
    for (int l = 0; l < L; ++l) {
      for (int c = 0; c < D; ++c) {
        const double ref = lm[static_cast<size_t>(D * l + c)];
        d = std::max(d, std::abs(native.landmark(l)[c] - ref) / std::max(std::abs(ref), 0.1));
      }
    }
    std::printf(
        "%s, %s, curved loss: ceres cost %.12g -> %.12g (%zu iterations), native %.12g -> %.12g (%d) | "
        "largest difference %.2e\n",
        anchored ? "anchored bearing" : "inverse depth", dogleg ? "dogleg" : "lm", sc.initial_cost,
        sc.final_cost, sc.iterations.size() - 1, sn->initial_cost, sn->final_cost, sn->iterations, d);
    EXPECT_NEAR(sn->initial_cost, sc.initial_cost, 1e-12 * sc.initial_cost);
    EXPECT_NEAR(sn->final_cost, sc.final_cost, 1e-10 * sc.final_cost);
    EXPECT_LT(sn->final_cost, 0.5 * sn->initial_cost);
    // Anchored bearings: the cost is flat to double rounding (|Δcost|/cost ~1e-16) within ~2e-8
    // along the weakest landmark directions (measured: Ceres dogleg and LM, run to a relative
    // step of 1e-15, stop 1.7e-8 and 2.3e-8 from the native minimum); inverse depths: ~1e-13.
    EXPECT_LT(d, anchored ? 1e-7 : 1e-8);
  }
}

TEST(WindowSolver, HandMadeProblemWithCurvedLossMatchesCeresInverseDepth) { checkHandMadeProblem(false); }
TEST(WindowSolver, HandMadeProblemWithCurvedLossMatchesCeresAnchoredBearing) { checkHandMadeProblem(true); }

// The residual-registration checks name what is wrong.
TEST(WindowSolver, RejectsResidualsOfTheWrongShape) {
  const Eigen::Matrix2d S = Eigen::Matrix2d::Identity();
  const ReprojectionFactor thesis(Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), Pose(), Pose(), S);
  const AnchoredReprojectionFactor anchored(Eigen::Vector2d::Zero(), Pose(), Pose(), S);
  const AnchorObservationFactor anchor(Eigen::Vector2d::Zero(), S);
  WindowSolver solver;
  solver.reset(2, 3);
  const double lm[3] = {0.1, 0.2, 0.5};
  ASSERT_EQ(solver.addLandmark(lm), 0);
  EXPECT_EQ(solver.numLandmarks(), 1);
  EXPECT_TRUE(solver.addLandmarkResidual(&anchored, nullptr, 0, 1, 0).ok());
  EXPECT_TRUE(solver.addLandmarkOnlyResidual(&anchor, nullptr, 0).ok());
  const Status wrong_dim = solver.addLandmarkResidual(&thesis, nullptr, 0, 1, 0);  // a 1-D landmark factor
  EXPECT_FALSE(wrong_dim.ok());
  EXPECT_NE(wrong_dim.message().find("(7, 7, 3)"), std::string::npos) << wrong_dim.message();
  EXPECT_FALSE(solver.addLandmarkResidual(&anchored, nullptr, 0, 2, 0).ok());  // keyframe 2 does not exist
  EXPECT_FALSE(solver.addLandmarkResidual(&anchored, nullptr, 0, 1, 1).ok());  // landmark 1 does not exist
  EXPECT_FALSE(solver.addLandmarkOnlyResidual(&anchored, nullptr, 0).ok());    // has pose blocks
  solver.reset(2, 1);
  EXPECT_EQ(solver.numLandmarks(), 0);
  const double rho = 0.5;
  EXPECT_EQ(solver.addLandmark(&rho), 0);
  EXPECT_TRUE(solver.addLandmarkResidual(&thesis, nullptr, 0, 1, 0).ok());
  EXPECT_FALSE(solver.addLandmarkOnlyResidual(&anchor, nullptr, 0).ok());  // 3-D block on a 1-D landmark
}

// A 2-row residual on a landmark and one Euclidean global block of `global_size` values (its
// values are never evaluated here).
class LandmarkAndGlobalResidual : public ceres::CostFunction {
 public:
  explicit LandmarkAndGlobalResidual(int global_size) {
    set_num_residuals(2);
    *mutable_parameter_block_sizes() = {3, global_size};
  }
  bool Evaluate(double const* const*, double* residuals, double**) const override {
    residuals[0] = residuals[1] = 0.0;
    return true;
  }
};

// Euclidean global blocks of up to kMaxGlobalSize values (the IMU intrinsics: 15), of which
// landmark residuals may use only those of at most kMaxGlobalTangent.
TEST(WindowSolver, GlobalBlockSizes) {
  WindowSolver solver;
  solver.reset(2, 3);
  const std::vector<double> value(16, 0.0);
  const auto small =
      solver.addGlobalBlock(value.data(), BlockManifold::kEuclidean, WindowSolver::kMaxGlobalTangent);
  const auto large =
      solver.addGlobalBlock(value.data(), BlockManifold::kEuclidean, WindowSolver::kMaxGlobalSize);
  ASSERT_TRUE(small.ok() && large.ok());
  EXPECT_FALSE(
      solver.addGlobalBlock(value.data(), BlockManifold::kEuclidean, WindowSolver::kMaxGlobalSize + 1).ok());
  EXPECT_EQ(solver.reducedDim(), WindowSolver::kMaxGlobalTangent + WindowSolver::kMaxGlobalSize + 30);
  const double lm[3] = {0.1, 0.2, 0.5};
  ASSERT_EQ(solver.addLandmark(lm), 0);
  const LandmarkAndGlobalResidual on_small(WindowSolver::kMaxGlobalTangent),
      on_large(WindowSolver::kMaxGlobalSize);
  EXPECT_TRUE(solver.addLandmarkOnlyResidual(&on_small, nullptr, 0, {*small}).ok());
  EXPECT_FALSE(solver.addLandmarkOnlyResidual(&on_large, nullptr, 0, {*large}).ok());
}

}  // namespace
}  // namespace msvio
