// The output folder of a run (run_outputs.h): staged next to the target and moved into place
// only when complete, never mixing two runs, never deleting what the command did not write;
// and checked writes whose failure names the file.
#include "msvio/pipeline/run_outputs.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

namespace msvio {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

fs::path freshDir(const std::string& name) {
  const fs::path d = fs::path(MSVIO_BINARY_DIR) / "test_data" / ("run_outputs_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

size_t entries(const fs::path& d) {
  return static_cast<size_t>(std::distance(fs::directory_iterator(d), fs::directory_iterator()));
}

TEST(OutputFolder, StagedThenCommittedIntoANewFolder) {
  const fs::path base = freshDir("new");
  const std::string target = (base / "out").string();
  ASSERT_TRUE(OutputFolder::checkTarget(target, false, {"a.txt"}).ok());
  {
    auto f = OutputFolder::stage(target);
    ASSERT_TRUE(f.ok()) << f.status().message();
    EXPECT_EQ(f->stagingPath().rfind(target + ".msvio-partial-", 0), 0u) << f->stagingPath();
    ASSERT_TRUE(writeTextFile(f->file("a.txt"), "one\n").ok());
    EXPECT_FALSE(fs::exists(target));  // nothing at the target until the commit
    ASSERT_TRUE(f->commit().ok());
  }
  EXPECT_EQ(slurp(base / "out/a.txt"), "one\n");
  EXPECT_EQ(entries(base), 1u);  // no staging folder left
}

TEST(OutputFolder, UncommittedStagingIsRemovedAndTheTargetKept) {
  const fs::path base = freshDir("abandon");
  fs::create_directories(base / "out");
  std::ofstream(base / "out/a.txt") << "old\n";
  {
    auto f = OutputFolder::stage((base / "out").string());
    ASSERT_TRUE(f.ok());
    ASSERT_TRUE(writeTextFile(f->file("a.txt"), "new\n").ok());
  }  // e.g. a write failed: no commit
  EXPECT_EQ(slurp(base / "out/a.txt"), "old\n");
  EXPECT_EQ(entries(base), 1u);
}

TEST(OutputFolder, NonEmptyTargetNeedsReplaceAndOnlyOwnFiles) {
  const fs::path base = freshDir("replace");
  const std::string target = (base / "out/").string();  // a trailing separator is the same folder
  fs::create_directories(base / "out");
  std::ofstream(base / "out/a.txt") << "old\n";
  Status s = OutputFolder::checkTarget(target, false, {"a.txt"});
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("is not empty (it holds 'a.txt')"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("--force"), std::string::npos) << s.message();
  ASSERT_TRUE(OutputFolder::checkTarget(target, true, {"a.txt", "b.txt"}).ok());
  {
    auto f = OutputFolder::stage(target);
    ASSERT_TRUE(f.ok()) << f.status().message();
    ASSERT_TRUE(writeTextFile(f->file("b.txt"), "new\n").ok());
    ASSERT_TRUE(f->commit().ok());
  }
  // The old run is gone as a whole: no a.txt from it next to the new b.txt.
  EXPECT_FALSE(fs::exists(base / "out/a.txt"));
  EXPECT_EQ(slurp(base / "out/b.txt"), "new\n");
  EXPECT_EQ(entries(base), 1u);
  // Foreign entries (a file it does not write, a sub-folder) are never replaced.
  std::ofstream(base / "out/notes.txt") << "mine\n";
  s = OutputFolder::checkTarget(target, true, {"b.txt"});
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("'notes.txt', which this command does not write"), std::string::npos) << s.message();
  fs::remove(base / "out/notes.txt");
  fs::create_directories(base / "out/sub");
  EXPECT_FALSE(OutputFolder::checkTarget(target, true, {"b.txt"}).ok());
  EXPECT_TRUE(OutputFolder::checkTarget(target, true, {"b.txt", "sub"}).ok());  // its own sub-folder
  fs::create_symlink(base / "file", base / "out/link");
  EXPECT_FALSE(OutputFolder::checkTarget(target, true, {"b.txt", "sub", "link"}).ok());  // never a link
  // An empty folder and a missing one are fine; a file is not a folder.
  EXPECT_TRUE(OutputFolder::checkTarget((base / "nothing").string(), false, {}).ok());
  std::ofstream(base / "file") << "x";
  s = OutputFolder::checkTarget((base / "file").string(), true, {});
  EXPECT_NE(s.message().find("is not a folder"), std::string::npos) << s.message();
}

TEST(RunOutputs, WriteFailuresNameTheFile) {
  // /dev/full: every write fails with ENOSPC, as on a full disk.
  Status s = writeTextFile("/dev/full", std::string(100000, 'x'));
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("/dev/full: write failed: No space left on device"), std::string::npos) << s.message();
  KeyframeTiming t;
  t.t_ns = 5;
  s = writeTimingCsv("/dev/full", std::vector<KeyframeTiming>(2000, t));
  EXPECT_NE(s.message().find("/dev/full: write failed"), std::string::npos) << s.message();
  auto w = TimingCsvWriter::open("/dev/full");
  ASSERT_TRUE(w.ok()) << w.status().message();
  for (int i = 0; i < 2000; ++i) w->write(t);
  s = w->close();
  EXPECT_NE(s.message().find("/dev/full: write failed"), std::string::npos) << s.message();
  s = writeSegmentsCsv("/dev/full", std::vector<TrackingSegment>(2000));
  EXPECT_NE(s.message().find("/dev/full: write failed"), std::string::npos) << s.message();
  s = writeTextFile((freshDir("nodir") / "missing/x.json").string(), "{}");
  EXPECT_NE(s.message().find("missing/x.json: cannot open for writing: No such file or directory"), std::string::npos)
      << s.message();
}

TEST(RunOutputs, TimingAndSegmentsFormat) {
  const fs::path base = freshDir("format");
  KeyframeTiming t;
  t.t_ns = 1500000000;
  t.frontend_ms = 2.5;
  t.features = 120;
  t.tracked = 90;
  t.features_per_camera = {70, 50};
  ASSERT_TRUE(writeTimingCsv((base / "timing.csv").string(), {t}).ok());
  EXPECT_EQ(slurp(base / "timing.csv"),
            "#t [ns],frontend [ms],optimize [ms],marginalize [ms],total [ms],features,reprojection_rms "
            "[px],tracked,"
            "features_per_camera,stereo [ms],stereo_matches\n"
            "1500000000,2.5,0,0,0,120,0,90,70;50,0,0\n");
  // Streamed row by row: the same bytes; after each flush the file is the header and whole rows.
  KeyframeTiming t2 = t;
  t2.t_ns = 1600000000;
  t2.optimize_ms = 12.345678;
  auto w = TimingCsvWriter::open((base / "streamed.csv").string());
  ASSERT_TRUE(w.ok()) << w.status().message();
  w->flush();
  const std::string one_row = slurp(base / "timing.csv");
  EXPECT_EQ(slurp(base / "streamed.csv"), one_row.substr(0, one_row.find('\n') + 1));  // the header
  w->write(t);
  w->flush();
  EXPECT_EQ(slurp(base / "streamed.csv"), one_row);
  w->write(t2);
  ASSERT_TRUE(w->close().ok());
  ASSERT_TRUE(writeTimingCsv((base / "timing2.csv").string(), {t, t2}).ok());
  EXPECT_EQ(slurp(base / "streamed.csv"), slurp(base / "timing2.csv"));
  TrackingSegment sg;
  sg.index = 1;
  sg.t_begin_ns = 10;
  sg.t_end_ns = 20;
  sg.t_reset_ns = 21;
  sg.keyframes = 3;
  sg.end_reason = "failure detected: x";
  ASSERT_TRUE(writeSegmentsCsv((base / "segments.csv").string(), {sg}).ok());
  EXPECT_EQ(slurp(base / "segments.csv"),
            "#segment,t_begin [ns],t_end [ns],t_reset [ns],keyframes,end_reason\n1,10,20,21,3,\"failure detected: x\"\n");
}

}  // namespace
}  // namespace msvio
