// `msvio demo` runs from any working directory: its default scenario is built into the binary
// (apps/msvio/demo_scenario.h, generated from scenarios/euroc_room.yaml by CMake).
#include <gtest/gtest.h>

#include <cstdlib>
#include <sys/wait.h>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <nlohmann/json.hpp>

#include "demo_scenario.h"
#include "msvio/sim/scenario.h"

namespace msvio {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// A fresh folder outside the repository, removed at the end.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name) : path(fs::temp_directory_path() / ("msvio_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

TEST(Demo, EmbeddedScenarioLoadsFromAnotherDirectory) {
  const std::string source = std::string(MSVIO_SOURCE_DIR) + "/scenarios/euroc_room.yaml";
  ASSERT_EQ(slurp(source), cli::embeddedDemoScenarioYaml()) << "the embedded scenario is stale: re-run cmake";
  auto ref = sim::loadScenario(source);
  ASSERT_TRUE(ref.ok()) << ref.status().message();

  TempDir tmp("demo_scenario");
  const fs::path cwd = fs::current_path();
  fs::current_path(tmp.path);  // no scenarios/ folder here
  ASSERT_FALSE(fs::exists("scenarios/euroc_room.yaml"));
  auto sc = cli::loadDemoScenario("", "out");
  fs::current_path(cwd);
  ASSERT_TRUE(sc.ok()) << sc.status().message();
  EXPECT_EQ(slurp(tmp.path / "out/scenario.yaml"), slurp(source));  // the run records what it ran
  EXPECT_EQ(sc->opts.name, ref->opts.name);
  EXPECT_EQ(sc->opts.duration_s, ref->opts.duration_s);
  EXPECT_EQ(sc->opts.seed, ref->opts.seed);
  EXPECT_EQ(sc->opts.imu.rate_hz, ref->opts.imu.rate_hz);
  EXPECT_EQ(sc->opts.landmarks.count, ref->opts.landmarks.count);
  ASSERT_EQ(sc->cameras.size(), ref->cameras.size());
  ASSERT_EQ(sc->cameras.size(), 2u);
  for (size_t i = 0; i < sc->cameras.size(); ++i) {
    EXPECT_EQ(sc->cameras[i].name, ref->cameras[i].name);
    EXPECT_EQ(sc->cameras[i].rate_hz, ref->cameras[i].rate_hz);
    EXPECT_TRUE(sc->cameras[i].p_bc == ref->cameras[i].p_bc);
  }
  // An explicit --scenario is still read from the working directory.
  auto missing = cli::loadDemoScenario("no/such/scenario.yaml", tmp.path.string());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("no/such/scenario.yaml"), std::string::npos) << missing.status().message();
}

// The whole demo (5 s flight: simulate, run, evaluate) from a directory outside the repository.
TEST(Demo, RunsOutsideTheRepository) {
  TempDir tmp("demo_run");
  const std::string cmd = "cd '" + tmp.path.string() + "' && '" + MSVIO_BINARY_DIR +
                          "/bin/msvio' demo --duration 5 --no-report --out d > demo.log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd << "\n" << slurp(tmp.path / "demo.log");
  int frames = 0;
  for (const auto& e : fs::directory_iterator(tmp.path / "d/dataset/mav0/cam0/data")) frames += e.path().extension() == ".png";
  EXPECT_EQ(frames, 101);  // 5 s at 20 Hz, both ends
  const auto eval = nlohmann::json::parse(slurp(tmp.path / "d/eval.json"));
  const double ate = eval["ate"]["position_m"]["rmse"].get<double>();
  const int poses = eval["ate"]["position_m"]["count"].get<int>();
  std::printf("demo from %s: %d poses, ATE %.4f m\n", tmp.path.c_str(), poses, ate);
  EXPECT_GT(poses, 20);
  EXPECT_LT(ate, 0.10);

  // Again into the same folder: refused without --force (nothing touched), replaced with it; a
  // folder holding anything the demo does not write is never replaced.
  const std::string again = "cd '" + tmp.path.string() + "' && '" + MSVIO_BINARY_DIR +
                            "/bin/msvio' demo --duration 5 --no-report --out d";
  const std::string eval_before = slurp(tmp.path / "d/eval.json");
  EXPECT_EQ(WEXITSTATUS(std::system((again + " > again.log 2>&1").c_str())), 2);
  EXPECT_NE(slurp(tmp.path / "again.log").find("--force"), std::string::npos) << slurp(tmp.path / "again.log");
  EXPECT_EQ(slurp(tmp.path / "d/eval.json"), eval_before);
  ASSERT_EQ(std::system((again + " --force > again.log 2>&1").c_str()), 0) << slurp(tmp.path / "again.log");
  EXPECT_EQ(slurp(tmp.path / "d/eval.json"), eval_before);  // deterministic: the same result
  std::ofstream(tmp.path / "d/notes.txt") << "mine\n";
  EXPECT_EQ(WEXITSTATUS(std::system((again + " --force > again.log 2>&1").c_str())), 2);
  EXPECT_EQ(slurp(tmp.path / "d/notes.txt"), "mine\n");
}

}  // namespace
}  // namespace msvio
