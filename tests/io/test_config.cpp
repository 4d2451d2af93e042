#include <gtest/gtest.h>

#include <cmath>

#include "../../src/io/yaml_util.h"
#include "io_test_util.h"
#include "msvio/io/config.h"
#include "msvio/io/dataset.h"

namespace msvio {
namespace {

using testing_io::contains;
using testing_io::TempDir;
using testing_io::writeFile;

struct SolverOptions {
  int iterations = 8;
  std::string strategy = "dogleg";
  uint32_t threads = 1;
  template <class V>
  void visitFields(V& v) {
    v("iterations", iterations, "[-] maximum iterations", Constraint::range(1, 100));
    v("strategy", strategy, "trust-region strategy", Constraint::oneOf({"dogleg", "lm"}));
    v("threads", threads, "[-] worker threads");
  }
};

struct EmptyOptions {
  template <class V>
  void visitFields(V&) {}
};

struct AllTypes {
  bool enabled = true;
  int count = 3;
  int64_t big = -5;
  double noise = 2e-3;
  double lo = 0.0, hi = 1.0;
  std::string name = "cam0";
  Eigen::Vector3d gravity{0, 0, -9.81};
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 2, 3> M = Eigen::Matrix<double, 2, 3>::Zero();
  std::vector<double> weights{1.0, 2.5};
  std::vector<std::string> tags{"a", "b"};
  SolverOptions solver;
  EmptyOptions empty;
  template <class V>
  void visitFields(V& v) {
    v("enabled", enabled, "switch");
    v("count", count, "[-] how many", Constraint::nonNegative());
    v("big", big, "[ns] a 64-bit value");
    v("noise", noise, "[m/s^2/sqrt(Hz)] white noise", Constraint::positive());
    v("lo", lo, "[m] lower bound");
    v("hi", hi, "[m] upper bound");
    v("name", name, "a name");
    v("gravity", gravity, "[m/s^2] gravity in the world frame");
    v("R", R, "a rotation");
    v("M", M, "a 2x3 matrix");
    v("weights", weights, "[-] weights", Constraint::nonNegative());
    v("tags", tags, "labels");
    v.section("solver", solver, "solver options");
    v.section("empty", empty, "a section without fields");
  }
  Status validate() const { return lo < hi ? Status::Ok() : Status::Error("lo must be < hi"); }
};

Status loadText(const std::string& text, AllTypes& o, const std::string& source = "test.yaml") {
  const YAML::Node n = YAML::Load(text);
  return loadOptions(n, o, source);
}

TEST(Config, ReadsEveryFieldType) {
  AllTypes o;
  const Status s = loadText(
      "enabled: false\ncount: 7\nbig: 1403715273262142976\nnoise: 1.5e-4\nname: cam1\n"
      "gravity: [0.1, 0.2, -9.8]\nR: [[0, -1, 0], [1, 0, 0], [0, 0, 1]]\nM: [1, 2, 3, 4, 5, 6]\n"
      "weights: [3, 4, 5]\ntags: [x]\nsolver:\n  iterations: 20\n  strategy: lm\n  threads: 4\n",
      o);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_FALSE(o.enabled);
  EXPECT_EQ(o.count, 7);
  EXPECT_EQ(o.big, 1403715273262142976);
  EXPECT_EQ(o.noise, 1.5e-4);
  EXPECT_EQ(o.name, "cam1");
  EXPECT_EQ(o.gravity, Eigen::Vector3d(0.1, 0.2, -9.8));
  EXPECT_EQ(o.R(0, 1), -1.0);
  EXPECT_EQ(o.R(1, 0), 1.0);
  EXPECT_EQ(o.M(0, 2), 3.0);  // flat lists are row-major
  EXPECT_EQ(o.M(1, 0), 4.0);
  EXPECT_EQ(o.weights, (std::vector<double>{3, 4, 5}));
  EXPECT_EQ(o.tags, (std::vector<std::string>{"x"}));
  EXPECT_EQ(o.solver.iterations, 20);
  EXPECT_EQ(o.solver.strategy, "lm");
  EXPECT_EQ(o.solver.threads, 4u);
  EXPECT_EQ(o.hi, 1.0);  // absent keys keep their value
}

struct BadKey {
  std::string text;
  std::string expect;
};

TEST(Config, WrongTypesAndBadValuesNameFileLineAndKey) {
  const std::vector<BadKey> cases = {
      {"count: 2\nnoise: abc\n", "test.yaml:2: key 'noise': expected a number, got 'abc'"},
      {"noise: -1\n", "test.yaml:1: key 'noise': value -1 must be > 0"},
      {"noise: .nan\n", "test.yaml:1: key 'noise': value nan is not finite"},
      {"count: 2.5\n", "test.yaml:1: key 'count': expected an integer, got '2.5'"},
      {"count: -1\n", "test.yaml:1: key 'count': value -1 must be >= 0"},
      {"count: 99999999999\n", "test.yaml:1: key 'count': value 99999999999 is out of range"},
      {"enabled: maybe\n", "test.yaml:1: key 'enabled': expected true or false, got 'maybe'"},
      {"name: [a, b]\n", "test.yaml:1: key 'name': expected a string, got a list of 2"},
      {"gravity: [1, 2]\n", "test.yaml:1: key 'gravity': expected 3 numbers"},
      {"R: [[1, 0, 0], [0, 1]]\n", "key 'R': expected 3 rows"},
      {"R: [[1, 0, 0], [0, 1, 0], [0, x, 1]]\n", "key 'R': row 2 element 1: expected a number, got 'x'"},
      {"weights: [1, -2]\n", "test.yaml:1: key 'weights': element 1: value -2 must be >= 0"},
      {"weights: 3\n", "key 'weights': expected a list of numbers, got '3'"},
      {"tags: [a, [b]]\n", "key 'tags': element 1: expected a string"},
      {"solver:\n  iterations: 0\n", "test.yaml:2: key 'solver.iterations': value 0 must be in [1, 100]"},
      {"solver:\n  strategy: bfgs\n",
       "test.yaml:2: key 'solver.strategy': value 'bfgs' must be one of {dogleg, lm}"},
      {"solver:\n  threads: -2\n", "test.yaml:2: key 'solver.threads': value -2 must be >= 0"},
      {"solver: 3\n", "test.yaml:1: key 'solver': expected a section (map of keys), got '3'"},
      {"lo: 2\nhi: 1\n", "test.yaml: lo must be < hi"},
  };
  for (const auto& c : cases) {
    AllTypes o;
    const AllTypes before = o;
    const Status s = loadText(c.text, o);
    ASSERT_FALSE(s.ok()) << c.text;
    EXPECT_TRUE(contains(s.message(), c.expect)) << c.text << "\n-> " << s.message();
    EXPECT_EQ(o.count, before.count);  // unchanged on error
    EXPECT_EQ(o.noise, before.noise);
    EXPECT_EQ(o.solver.iterations, before.solver.iterations);
  }
}

TEST(Config, UnknownKeysAreErrors) {
  AllTypes o;
  Status s = loadText("count: 1\nnoize: 0.1\nsolver:\n  iteration: 3\n  bogus_key_name: 1\n", o);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(contains(s.message(), "test.yaml:2: unknown key 'noize' (did you mean 'noise'?)"))
      << s.message();
  EXPECT_TRUE(contains(s.message(),
                       "test.yaml:4: unknown key 'solver.iteration' (did you mean 'solver.iterations'?)"))
      << s.message();
  EXPECT_TRUE(contains(s.message(),
                       "test.yaml:5: unknown key 'solver.bogus_key_name' (known keys here: iterations, "
                       "strategy, threads)"))
      << s.message();
  EXPECT_EQ(o.count, 3);  // nothing applied

  s = loadText("count: 1\nnoise: 0.5\ncount: 2\n", o);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "test.yaml:3: duplicate key 'count' (first on line 1)");
}

TEST(Config, ErrorsAreListedInFileOrder) {
  AllTypes o;
  const Status s = loadText("solver:\n  iterations: x\nname: [1]\ncount: z\n", o);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(),
            "test.yaml:2: key 'solver.iterations': expected an integer, got 'x'\n"
            "test.yaml:3: key 'name': expected a string, got a list of 1\n"
            "test.yaml:4: key 'count': expected an integer, got 'z'");
}

TEST(Config, TopLevelMustBeAMap) {
  AllTypes o;
  const Status s = loadText("- 1\n- 2\n", o);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(contains(s.message(), "expected a map of keys at the top level")) << s.message();
  EXPECT_TRUE(loadText("", o).ok());  // empty document: keep everything
  EXPECT_TRUE(loadText("solver:\n", o).ok());
}

TEST(Config, FileErrors) {
  TempDir dir;
  AllTypes o;
  Status s = loadOptionsFile(dir.str("missing.yaml"), o);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(contains(s.message(), "missing.yaml: cannot open file")) << s.message();
  writeFile(dir.path() / "syntax.yaml", "count: 1\nweights: [1, 2\nname: x\n");
  s = loadOptionsFile(dir.str("syntax.yaml"), o);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(contains(s.message(), "syntax.yaml:")) << s.message();
  EXPECT_TRUE(contains(s.message(), "YAML syntax error")) << s.message();
  s = loadOptionsFile(dir.str(), o);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(contains(s.message(), "is a folder, not a YAML file")) << s.message();
  writeFile(dir.path() / "bad.yaml", "# a comment\ncount: 1\nnoise: fast\n");
  s = loadOptionsFile(dir.str("bad.yaml"), o);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(contains(s.message(), dir.str("bad.yaml") + ":3: key 'noise'")) << s.message();
}

// A YAML file beyond io_detail::kMaxYamlFileBytes is refused before it is parsed, naming the
// file and the limit; a device with no end (/dev/zero) stops at the limit instead of filling
// memory.
TEST(Config, OversizedFilesAreRefusedBeforeParsing) {
  TempDir dir;
  AllTypes o;
  const std::filesystem::path big = dir.path() / "big.yaml";
  writeFile(big, "count: 1\n");
  std::filesystem::resize_file(big, io_detail::kMaxYamlFileBytes + 1);  // sparse: no disk space used
  Status s = loadOptionsFile(big.string(), o);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(contains(s.message(), big.string() + ": is 8388609 bytes, more than the 8388608 bytes (8 MiB) a YAML file may have"))
      << s.message();
  s = loadOptionsFile("/dev/zero", o);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(contains(s.message(), "/dev/zero: is longer than the 8388608 bytes (8 MiB) a YAML file may have")) << s.message();
  std::filesystem::resize_file(big, 9);  // "count: 1\n" again
  EXPECT_TRUE(loadOptionsFile(big.string(), o).ok());
}

TEST(Config, DumpIsCommentedAndRoundTripsExactly) {
  AllTypes o;
  o.enabled = false;
  o.count = 12;
  o.big = -1403715273262142976;
  o.noise = 1.0 / 3.0;
  o.lo = -0.1;
  o.hi = 1e-300;
  o.name = "with \"quotes\", colon: and \\ backslash #hash";
  o.gravity = Eigen::Vector3d(0.1, -2.0 / 7.0, 9.80665);
  o.R << 0.36, 0.48, -0.8, -0.8, 0.6, 0, 0.48, 0.64, 0.6;
  o.M << 1, 2, 3, 4.5e-17, 5, 6e20;
  o.weights = {};
  o.tags = {"", "yes", "1.5", "a b"};
  o.solver.iterations = 42;
  o.solver.strategy = "lm";
  o.solver.threads = 7;
  const std::string text = dumpOptions(o);
  EXPECT_TRUE(contains(text, "# [m/s^2/sqrt(Hz)] white noise (> 0)\nnoise: 0.3333333333333333\n")) << text;
  EXPECT_TRUE(contains(
      text, "# solver options\nsolver:\n  # [-] maximum iterations (in [1, 100])\n  iterations: 42\n"))
      << text;
  EXPECT_TRUE(contains(text, "  strategy: \"lm\"\n")) << text;
  EXPECT_TRUE(contains(text, "empty: {}\n")) << text;
  EXPECT_TRUE(contains(text, "R: [[0.36, 0.48, -0.8], [-0.8, 0.6, 0.0], [0.48, 0.64, 0.6]]")) << text;

  AllTypes back;
  const Status s = loadOptions(YAML::Load(text), back, "dump");
  ASSERT_TRUE(s.ok()) << s.message() << "\n" << text;
  EXPECT_EQ(back.enabled, o.enabled);
  EXPECT_EQ(back.count, o.count);
  EXPECT_EQ(back.big, o.big);
  EXPECT_EQ(back.noise, o.noise);
  EXPECT_EQ(back.lo, o.lo);
  EXPECT_EQ(back.hi, o.hi);
  EXPECT_EQ(back.name, o.name);
  EXPECT_EQ(back.gravity, o.gravity);
  EXPECT_EQ(back.R, o.R);
  EXPECT_EQ(back.M, o.M);
  EXPECT_EQ(back.weights, o.weights);
  EXPECT_EQ(back.tags, o.tags);
  EXPECT_EQ(back.solver.iterations, 42);
  EXPECT_EQ(back.solver.strategy, "lm");
  EXPECT_EQ(back.solver.threads, 7u);
  EXPECT_EQ(dumpOptions(back), text);
}

TEST(Config, DatasetOptionsRoundTrip) {
  DatasetOptions o;
  o.cameras = {"cam0", "cam2"};
  o.tum_depth_scale = 1.0 / 1000;
  o.tum_intrinsics = Eigen::Vector4d(517.3, 516.5, 318.6, 255.3);
  o.max_logged_warnings = 0;
  DatasetOptions back;
  ASSERT_TRUE(loadOptions(YAML::Load(dumpOptions(o)), back, "dump").ok());
  EXPECT_EQ(back.cameras, o.cameras);
  EXPECT_EQ(back.tum_depth_scale, o.tum_depth_scale);
  EXPECT_EQ(back.tum_intrinsics, o.tum_intrinsics);
  EXPECT_EQ(back.max_logged_warnings, 0);
  EXPECT_EQ(dumpOptions(back), dumpOptions(o));
}

}  // namespace
}  // namespace msvio
