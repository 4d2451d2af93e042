#include "msvio/eval/report.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "msvio/eval/eval_files.h"
#include "msvio/eval/synthetic.h"
#include "msvio/io/trajectory_io.h"

namespace msvio::eval {
namespace {

namespace fs = std::filesystem;

/// Checks that every <tag> inside the SVG/HTML body is closed in order (well-formed nesting).
/// Void HTML elements (meta) and self-closed tags are accepted. Returns "" or the problem.
std::string checkNesting(const std::string& html) {
  std::vector<std::string> stack;
  std::size_t i = 0;
  while ((i = html.find('<', i)) != std::string::npos) {
    const std::size_t j = html.find('>', i);
    if (j == std::string::npos) return "unterminated tag at " + std::to_string(i);
    std::string tag = html.substr(i + 1, j - i - 1);
    i = j + 1;
    if (tag.empty() || tag[0] == '!') continue;  // doctype
    const bool closing = tag[0] == '/';
    const bool self_closing = tag.back() == '/';
    std::string name = tag.substr(closing ? 1 : 0);
    name = name.substr(0, name.find_first_of(" \n/"));
    if (name == "meta") continue;
    if (closing) {
      if (stack.empty() || stack.back() != name) return "unexpected </" + name + ">";
      stack.pop_back();
    } else if (!self_closing) {
      stack.push_back(name);
    }
  }
  return stack.empty() ? "" : "unclosed <" + stack.back() + ">";
}

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t i = s.find(what); i != std::string::npos; i = s.find(what, i + 1)) ++n;
  return n;
}

class ReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // One folder per test: ctest runs the cases of this file in parallel.
    dir_ = fs::path(MSVIO_BINARY_DIR) / "test_tmp" /
           (std::string("eval_report_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const Timestamp t0 = 1'700'000'000LL * kNsPerSec;
    in_.gt_path = (dir_ / "gt.tum").string();
    in_.est_path = (dir_ / "est.tum").string();
    in_.cov_path = (dir_ / "cov.txt").string();
    ASSERT_TRUE(io::writeTumTrajectory(in_.gt_path, roomFlightTrajectory(30.0, 200.0, t0)).ok());
    SyntheticEstimateOptions so;
    const SyntheticEstimate se = makeSyntheticEstimate(30.0, t0, so, 4);
    ASSERT_TRUE(io::writeTumTrajectory(in_.est_path, se.estimate).ok());
    ASSERT_TRUE(io::writeCovariance(in_.cov_path, se.covariance).ok());
  }
  fs::path dir_;
  ReportInputs in_;
};

TEST_F(ReportTest, FilesJsonAndHtml) {
  EvalOptions opt;
  opt.time_offset.mode = "estimate";
  opt.alignment.method = "4dof-initial";
  Result<FileEvaluation> fe = evaluateFiles(in_, opt);
  ASSERT_TRUE(fe.ok()) << fe.status().message();
  const EvaluationResult& r = fe->result;
  EXPECT_NEAR(r.time_offset, 0.030, 3e-3);
  EXPECT_NEAR(r.alignment.yaw, -0.7, 5e-3);
  EvalOutputs out;
  out.json_path = (dir_ / "out" / "eval.json").string();
  out.html_path = (dir_ / "out" / "report.html").string();
  out.aligned_path = (dir_ / "out" / "aligned.tum").string();
  ASSERT_TRUE(writeEvalOutputs(*fe, out).ok());

  // JSON holds the same numbers.
  std::ifstream jf(out.json_path);
  const nlohmann::json j = nlohmann::json::parse(jf);
  EXPECT_DOUBLE_EQ(j["ate"]["position_m"]["rmse"].get<double>(), r.ate.translation.rmse);
  EXPECT_DOUBLE_EQ(j["ate"]["rotation_deg"]["max"].get<double>(), r.ate.rotation.max);
  EXPECT_DOUBLE_EQ(j["time_offset"]["offset"].get<double>(), r.time_offset);
  EXPECT_EQ(j["alignment"]["method"], "4dof-initial");
  EXPECT_DOUBLE_EQ(j["drift"]["drift_percent"].get<double>(), r.drift.drift_percent);
  ASSERT_EQ(j["rpe"].size(), r.rpe.size());
  EXPECT_DOUBLE_EQ(j["rpe"][2]["translation_percent"]["median"].get<double>(), r.rpe[2].translation_percent.median);
  EXPECT_DOUBLE_EQ(j["consistency"]["yaw"]["mean"].get<double>(), r.consistency->yaw.mean);
  EXPECT_EQ(j["series"]["t_s"].size(), r.association.est.size());
  EXPECT_EQ(j["consistency"]["position"]["values"].size(), r.consistency->matched);
  EXPECT_GE(j["consistency"]["position"]["effective_count"].get<double>(), 1.0);
  EXPECT_EQ(j["consistency"]["position"]["mean_interval_effective"].size(), 2u);
  EXPECT_EQ(j["inputs"]["ground_truth_format"], "tum");

  // HTML: self-contained (no scripts, no external resources), well formed, all plots present.
  std::ifstream hf(out.html_path);
  std::stringstream ss;
  ss << hf.rdbuf();
  const std::string html = ss.str();
  EXPECT_EQ(checkNesting(html), "");
  EXPECT_EQ(count(html, "<script"), 0u);
  EXPECT_EQ(count(html, "<link"), 0u);
  EXPECT_EQ(count(html, "http"), count(html, "http://www.w3.org/2000/svg"));
  // 4 trajectory views, 2 error plots, 6 envelopes, 2 NEES, 3 RPE box plots.
  EXPECT_EQ(count(html, "<svg "), 17u);
  EXPECT_EQ(count(html, "</svg>"), 17u);
  EXPECT_NE(html.find("3σ"), std::string::npos);
  EXPECT_NE(html.find("N_eff"), std::string::npos);  // the honest interval of one run's mean NEES
  EXPECT_LT(html.size(), 2'000'000u);  // decimated plots

  // Aligned estimate round trip, and the table mentions every block.
  Result<Trajectory> al = io::readTumTrajectory(out.aligned_path);
  ASSERT_TRUE(al.ok());
  EXPECT_EQ(al->size(), r.aligned.size());
  const std::string table = formatTable(r);
  for (const char* key :
       {"time offset", "alignment", "position [m]", "rotation [deg]", "final drift", "NEES", "yaw", "N_eff"}) {
    EXPECT_NE(table.find(key), std::string::npos) << key;
  }
}

TEST_F(ReportTest, BadInputsNameTheFile) {
  ReportInputs bad = in_;
  bad.gt_path = (dir_ / "missing.csv").string();
  Result<FileEvaluation> fe = evaluateFiles(bad, EvalOptions());
  ASSERT_FALSE(fe.ok());
  EXPECT_NE(fe.status().message().find("missing.csv"), std::string::npos);
  EXPECT_NE(fe.status().message().find("ground truth"), std::string::npos);
  // A malformed estimate row is skipped and reported as a note, not fatal.
  std::ofstream(in_.est_path, std::ios::app) << "garbage line\n";
  fe = evaluateFiles(in_, EvalOptions());
  ASSERT_TRUE(fe.ok()) << fe.status().message();
  ASSERT_EQ(fe->read_warnings.size(), 1u);
  EXPECT_NE(fe->read_warnings[0].find("est.tum:"), std::string::npos);
}

// The final stream's source and state plot (odometry.csv of msvio run, docs/formats.md): in the
// report when the data has it — given, or next to an estimate named trajectory_imu.tum — with one
// dashed line per source switch; not otherwise; a malformed odometry.csv is an error naming it.
TEST_F(ReportTest, SourceAndStatePlotOnlyWithTheFinalStream) {
  auto html = [](const FileEvaluation& fe) { return toHtml(fe.result, fe.inputs); };
  Result<FileEvaluation> plain = evaluateFiles(in_, EvalOptions());
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  EXPECT_FALSE(plain->result.odometry.has_value());
  EXPECT_EQ(count(html(*plain), "Active source"), 0u);
  EXPECT_EQ(count(html(*plain), "Odometry state"), 0u);

  // The estimate as msvio run's final stream: odometry.csv rows at its stamps, aux at rest, then
  // the primary, the auxiliary again (two switches), states to match.
  Result<Trajectory> est = io::readTumTrajectory(in_.est_path);
  ASSERT_TRUE(est.ok());
  const fs::path run = dir_ / "run";
  fs::create_directories(run);
  fs::copy_file(in_.est_path, run / "trajectory_imu.tum");
  {
    std::ofstream f(run / "odometry.csv");
    f << "#t [ns],p_x [m],p_y [m],p_z [m],q_x,q_y,q_z,q_w,v_x [m/s],v_y [m/s],v_z [m/s],source,state,segment\n";
    const size_t n = est->size();
    for (size_t i = 0; i < n; ++i) {
      const char* src = i < n / 4 || i >= 3 * n / 4 ? "aux" : "primary";
      const char* st = i < n / 8 ? "rest" : i < n / 4 ? "non-ideal" : i < 3 * n / 4 ? "nominal" : "pre-nonideal";
      f << (*est)[i].t_ns << ",0,0,0,0,0,0,1,0,0,0," << src << "," << st << ",0\n";
    }
  }
  ReportInputs next = in_;
  next.est_path = (run / "trajectory_imu.tum").string();
  Result<FileEvaluation> fe = evaluateFiles(next, EvalOptions());
  ASSERT_TRUE(fe.ok()) << fe.status().message();
  ASSERT_TRUE(fe->result.odometry.has_value()) << "odometry.csv next to trajectory_imu.tum is read";
  EXPECT_EQ(fe->result.odometry->switches.size(), 2u);
  EXPECT_EQ(fe->result.odometry->switches[0].from, "aux");
  EXPECT_EQ(fe->result.odometry->switches[0].to, "primary");
  const std::string h = html(*fe);
  EXPECT_EQ(checkNesting(h), "");
  EXPECT_EQ(count(h, "Active source"), 1u);
  EXPECT_EQ(count(h, "Odometry state (4.4.1)"), 1u);
  EXPECT_EQ(count(h, "2 source switches"), 1u);
  for (const char* label : {">rest<", ">non-ideal<", ">nominal<", ">pre-rest<", ">pre-nonideal<", ">primary<", ">aux<"}) {
    EXPECT_GE(count(h, label), 1u) << label;
  }
  // Two dashed switch lines in each of the two plots.
  EXPECT_EQ(count(h, "stroke=\"#888\" stroke-width=\"1.2\" stroke-dasharray"), 4u);
  EXPECT_NE(toJson(fe->result, fe->inputs).find("\"time_in_state_s\""), std::string::npos);

  // Named explicitly, next to a differently named estimate; and a bad file is an error.
  ReportInputs given = in_;
  given.odometry_path = (run / "odometry.csv").string();
  fe = evaluateFiles(given, EvalOptions());
  ASSERT_TRUE(fe.ok()) << fe.status().message();
  EXPECT_TRUE(fe->result.odometry.has_value());
  std::ofstream(run / "odometry.csv", std::ios::app) << "1,2,3\n";
  fe = evaluateFiles(given, EvalOptions());
  ASSERT_FALSE(fe.ok());
  EXPECT_NE(fe.status().message().find("odometry.csv:"), std::string::npos) << fe.status().message();
  EXPECT_NE(fe.status().message().find("expected 14"), std::string::npos) << fe.status().message();
}

// Selected vs ignored features (selection.csv of msvio run --selection-features, Figs. 6.7-6.8):
// in the report only with the data — next to the estimate, or given — at most four keyframes,
// one plot per camera, a red dot per selected and a blue one per ignored feature; a malformed
// file is an error naming it.
TEST_F(ReportTest, SelectedFeaturesPlotOnlyWithTheSelectionFile) {
  auto html = [](const FileEvaluation& fe) { return toHtml(fe.result, fe.inputs); };
  Result<FileEvaluation> plain = evaluateFiles(in_, EvalOptions());
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  EXPECT_FALSE(plain->result.selection.has_value());
  EXPECT_EQ(count(html(*plain), "Figs. 6.7-6.8"), 0u);
  EXPECT_EQ(count(html(*plain), "<circle"), 0u);

  const fs::path run = dir_ / "run";
  fs::create_directories(run);
  fs::copy_file(in_.est_path, run / "trajectory_keyframes.tum");
  {
    // 10 keyframes, camera 0 with 3 selected + 2 ignored, camera 1 with 1 selected + 4 ignored.
    std::ofstream f(run / "selection.csv");
    f << "#t [ns],camera,id,u [px],v [px],selected\n";
    for (int k = 0; k < 10; ++k) {
      const long long t = 1'700'000'001'000'000'000LL + k * 100'000'000LL;
      for (int i = 0; i < 5; ++i) f << t << ",0," << i << "," << 50 * i << "," << 40 * i << "," << (i < 3) << "\n";
      for (int i = 0; i < 5; ++i) f << t << ",1," << i << "," << 60 * i << "," << 30 * i << "," << (i < 1) << "\n";
    }
  }
  ReportInputs next = in_;
  next.est_path = (run / "trajectory_keyframes.tum").string();
  Result<FileEvaluation> fe = evaluateFiles(next, EvalOptions());
  ASSERT_TRUE(fe.ok()) << fe.status().message();
  ASSERT_TRUE(fe->result.selection.has_value()) << "selection.csv next to the estimate is read";
  EXPECT_EQ(fe->result.selection->keyframes.size(), 10u);
  EXPECT_EQ(fe->result.selection->cameras, 2);
  const std::string h = html(*fe);
  EXPECT_EQ(checkNesting(h), "");
  EXPECT_EQ(count(h, "Figs. 6.7-6.8"), 1u);
  EXPECT_EQ(count(h, "camera 0: 3 selected, 2 ignored"), 4u);  // 4 of the 10 keyframes
  EXPECT_EQ(count(h, "camera 1: 1 selected, 4 ignored"), 4u);
  EXPECT_EQ(count(h, "<circle"), 4u * 10u);
  EXPECT_EQ(count(h, "fill=\"#d62728\"><circle"), 8u);  // one red group per plot

  // Named explicitly; and a bad file is an error naming it.
  ReportInputs given = in_;
  given.selection_path = (run / "selection.csv").string();
  fe = evaluateFiles(given, EvalOptions());
  ASSERT_TRUE(fe.ok()) << fe.status().message();
  EXPECT_TRUE(fe->result.selection.has_value());
  std::ofstream(run / "selection.csv", std::ios::app) << "1700000002000000000,0,1,2,3,2\n";
  fe = evaluateFiles(given, EvalOptions());
  ASSERT_FALSE(fe.ok());
  EXPECT_NE(fe.status().message().find("selection.csv:"), std::string::npos) << fe.status().message();
  EXPECT_NE(fe.status().message().find("not 0 or 1"), std::string::npos) << fe.status().message();
}

}  // namespace
}  // namespace msvio::eval

namespace msvio::eval {
namespace {

/// The real EuRoC ground-truth excerpt (static, 20 Hz) against a moved, clock-shifted copy of
/// itself: 4-DOF initial alignment and the given offset bring the error to interpolation level.
TEST(RealData, EurocGroundTruthAgainstMovedCopy) {
  Result<io::GroundTruth> gt = io::readGroundTruth("../shared/data/euroc_v101_static");
  ASSERT_TRUE(gt.ok()) << gt.status().message();
  const Pose T(Eigen::Quaterniond(Eigen::AngleAxisd(0.9, Eigen::Vector3d::UnitZ())), Eigen::Vector3d(1, -2, 0.3));
  Trajectory est;
  for (std::size_t i = 0; i < gt->poses.size(); i += 2) {
    est.push_back({gt->poses[i].t_ns - 40'000'000, T * gt->poses[i].pose});  // stamps 40 ms early
  }
  EvalOptions opt;
  opt.alignment.method = "4dof-initial";
  opt.time_offset.offset = 0.040;
  Result<EvaluationResult> r = evaluateTrajectory(est, *gt, nullptr, opt);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->gt_format, "euroc-state");
  EXPECT_EQ(r->association.est.size(), est.size());
  EXPECT_NEAR(r->alignment.yaw, -0.9, 1e-12);
  EXPECT_LT(r->ate.translation.max, 1e-9);
  EXPECT_LT(r->ate.rotation.max, 1e-6);
  // 100 ms more (two ground-truth samples) pushes the estimate's last pose past the end of
  // the ground truth: it is dropped and counted, not extrapolated.
  opt.time_offset.offset = 0.140;
  r = evaluateTrajectory(est, *gt, nullptr, opt);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->association.dropped_after, 1u);
  EXPECT_EQ(r->association.est.size(), est.size() - 1);
}

}  // namespace
}  // namespace msvio::eval
