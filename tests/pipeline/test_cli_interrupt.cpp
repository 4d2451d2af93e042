// Crash safety of `msvio run` (issue 11): SIGTERM or SIGINT in the middle of a flight stops the
// run with everything it has estimated written — exit 143 / 130, summary.json with
// "interrupted": true, every file complete up to its last line — and `msvio eval` reads the
// outputs. Until the run has finished, what is on disk (the staging folder next to --out) is a
// valid prefix at every moment: the keyframe file and timing.csv (streamed, one row per finished
// keyframe) have their headers from the start and only ever whole lines.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "cli_test_util.h"
#include "msvio/sim/dataset.h"

namespace msvio {
namespace {

using namespace msvio::test;

/// Data lines (not comments) in a TUM file; -1 if it is not a valid prefix (no header, or a
/// last line without its newline). An empty file is a prefix too (0): the writers create their
/// files one after the other and flush the headers together once all are open.
int tumLines(const fs::path& p) {
  const std::string text = slurp(p);
  if (text.empty()) return 0;
  if (text.rfind("# ", 0) != 0 || text.back() != '\n') return -1;
  int n = 0;
  for (size_t i = 0; i < text.size(); i = text.find('\n', i) + 1) n += text[i] != '#';
  return n;
}

/// Rows of timing.csv; -1 if it is not a valid prefix (no header, a last line without its
/// newline, or a row without its 11 fields). An empty file is a prefix too (0), as in tumLines.
int timingRows(const fs::path& p) {
  const std::string text = slurp(p);
  if (text.empty()) return 0;
  if (text.rfind("#t [ns],", 0) != 0 || text.back() != '\n') return -1;
  int n = 0;
  for (size_t i = text.find('\n') + 1; i < text.size(); i = text.find('\n', i) + 1) {
    const std::string row = text.substr(i, text.find('\n', i) - i);
    if (std::count(row.begin(), row.end(), ',') != 10) return -1;
    ++n;
  }
  return n;
}

class CliInterrupt : public ::testing::TestWithParam<int> {};

// The run is stopped once its staging folder holds 5 keyframe states. Real-time playback
// (--speed 0.5: 7 s for the 3.5 s flight) makes "mid-flight" certain on any machine — a loaded
// one only runs later, never sooner; the offline run stops the same way (the same check in the
// same loop), only too fast to catch reliably in a test.
TEST_P(CliInterrupt, SignalMidFlightKeepsValidOutputsThatEvalReads) {
  const int sig = GetParam();
  const fs::path work = fs::path(MSVIO_BINARY_DIR) / "test_data" / ("cli_interrupt_" + std::to_string(sig));
  fs::remove_all(work);
  auto scenario = sim::loadScenario("scenarios/euroc_room.yaml");
  ASSERT_TRUE(scenario.ok()) << scenario.status().message();
  scenario->opts.duration_s = 3.5;
  scenario->opts.landmarks.enabled = false;
  scenario->cameras.resize(1);
  scenario->depth.clear();
  auto stats = sim::writeSimDataset(*scenario, (work / "flight").string());
  ASSERT_TRUE(stats.ok()) << stats.status().message();

  const fs::path out = work / "run";
  const std::string log = (work / "run").string();
  const pid_t pid = spawnMsvio({"run", "--quiet", "--speed", "0.5", "--dataset", (work / "flight").string(), "--out",
                                out.string()},
                               log);
  ASSERT_GT(pid, 0);
  int lines = 0;
  bool exited_early = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (lines < 5 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (::waitpid(pid, nullptr, WNOHANG) == pid) {
      exited_early = true;
      break;
    }
    for (const auto& staging : stagingFolders(out)) {
      const fs::path kf = staging / "trajectory_keyframes.tum";
      if (!fs::exists(kf)) continue;
      const int n = tumLines(kf);
      EXPECT_GE(n, 0) << kf << " is not a valid prefix";  // header first, whole lines only
      lines = std::max(lines, n);
      const fs::path timing = staging / "timing.csv";
      if (fs::exists(timing)) {
        EXPECT_GE(timingRows(timing), 0) << timing << " is not a valid prefix";
      }
    }
  }
  ASSERT_FALSE(exited_early) << slurp(log + ".err");
  ASSERT_GE(lines, 5) << "no keyframes within 60 s: " << slurp(log + ".err");
  ASSERT_EQ(::kill(pid, sig), 0);
  const Exec e = waitMsvio(pid, log);
  EXPECT_EQ(e.signal, 0) << "ended by signal " << e.signal;
  EXPECT_EQ(e.code, 128 + sig) << e.err;
  EXPECT_NE(e.err.find(sig == SIGTERM ? "interrupted by SIGTERM" : "interrupted by SIGINT"), std::string::npos)
      << e.err;

  const auto summary = expectValidRun(out);
  EXPECT_EQ(summary["interrupted"], true);
  EXPECT_EQ(summary["interrupted_by"], sig == SIGTERM ? "SIGTERM" : "SIGINT");
  const int kf = summary["keyframes_published"].get<int>();
  EXPECT_GE(kf, 5);
  EXPECT_EQ(tumLines(out / "trajectory_keyframes.tum"), kf);
  // One timing row per finished keyframe, the initialization's (no state published) included.
  EXPECT_GE(timingRows(out / "timing.csv"), kf);
  EXPECT_LT(summary["images"].get<int>(), 71) << "the whole flight was read";

  const Exec ev = runMsvio({"eval", "-q", "--no-series", "--align", "4dof", "--est",
                            (out / "trajectory_keyframes.tum").string(), "--gt", (work / "flight").string(), "--json",
                            (work / "eval.json").string()},
                           (work / "eval").string());
  EXPECT_EQ(ev.signal, 0);
  EXPECT_EQ(ev.code, 0) << ev.err;
  const auto eval = nlohmann::json::parse(slurp(work / "eval.json"));
  EXPECT_EQ(eval["ate"]["position_m"]["count"].get<int>(), kf);
}

INSTANTIATE_TEST_SUITE_P(Signals, CliInterrupt, ::testing::Values(SIGTERM, SIGINT),
                         [](const ::testing::TestParamInfo<int>& i) { return i.param == SIGTERM ? "SIGTERM" : "SIGINT"; });

}  // namespace
}  // namespace msvio
