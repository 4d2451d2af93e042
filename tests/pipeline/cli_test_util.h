#pragma once
// Running the `msvio` binary from a test: fork + exec (no shell in between, so a signal that
// ends it is seen as such), stdout and stderr captured in files, and the checks every
// bad-input case makes on a run's output folder.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "msvio/io/trajectory_io.h"

namespace msvio::test {

namespace fs = std::filesystem;

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

inline std::string msvioBinary() { return std::string(MSVIO_BINARY_DIR) + "/bin/msvio"; }

/// How a child process ended, and what it printed.
struct Exec {
  int code = -1;    ///< exit status; -1 when a signal ended it
  int signal = 0;   ///< the signal that ended it; 0 when it exited
  std::string out;  ///< stdout
  std::string err;  ///< stderr
};

struct SpawnOptions {
  rlim_t max_file_bytes = RLIM_INFINITY;  ///< RLIMIT_FSIZE; SIGXFSZ is ignored, so writes fail with EFBIG
  std::string stdout_path;                ///< empty: <log_base>.out; "/dev/full" to make stdout fail
};

/// Starts `msvio args...` with stdout/stderr in log_base + ".out" / ".err".
inline pid_t spawnMsvio(const std::vector<std::string>& args, const std::string& log_base,
                        const SpawnOptions& opt = {}) {
  std::vector<std::string> all = {msvioBinary()};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string out = opt.stdout_path.empty() ? log_base + ".out" : opt.stdout_path, err = log_base + ".err";
  const pid_t pid = ::fork();
  if (pid == 0) {
    // Child: only async-signal-safe calls until exec.
    const int fo = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int fe = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fo < 0 || fe < 0) ::_exit(126);
    ::dup2(fo, 1);
    ::dup2(fe, 2);
    if (opt.max_file_bytes != RLIM_INFINITY) {
      ::signal(SIGXFSZ, SIG_IGN);
      const rlimit lim{opt.max_file_bytes, opt.max_file_bytes};
      ::setrlimit(RLIMIT_FSIZE, &lim);
    }
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

inline Exec waitMsvio(pid_t pid, const std::string& log_base, const SpawnOptions& opt = {}) {
  Exec e;
  int status = 0;
  if (::waitpid(pid, &status, 0) != pid) {
    ADD_FAILURE() << "waitpid failed";
    return e;
  }
  if (WIFEXITED(status)) e.code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) e.signal = WTERMSIG(status);
  if (opt.stdout_path.empty()) e.out = slurp(log_base + ".out");
  e.err = slurp(log_base + ".err");
  return e;
}

inline Exec runMsvio(const std::vector<std::string>& args, const std::string& log_base, const SpawnOptions& opt = {}) {
  return waitMsvio(spawnMsvio(args, log_base, opt), log_base, opt);
}

/// Staging folders a run left next to `out` (`<out>.msvio-partial-*`).
inline std::vector<fs::path> stagingFolders(const fs::path& out) {
  std::vector<fs::path> found;
  const std::string prefix = out.filename().string() + ".msvio-partial-";
  for (const auto& e : fs::directory_iterator(out.parent_path())) {
    if (e.path().filename().string().rfind(prefix, 0) == 0) found.push_back(e.path());
  }
  return found;
}

/// The files of a finished `msvio run`.
inline std::set<std::string> runFiles() {
  return {"trajectory_keyframes.tum", "trajectory_imu.tum", "covariance_keyframes.txt", "states.csv", "timing.csv",
          "segments.csv", "summary.json"};
}

/// A failed run leaves nothing: no output folder, no staging folder.
inline void expectNoOutputs(const fs::path& out) {
  EXPECT_FALSE(fs::exists(out)) << out;
  EXPECT_TRUE(stagingFolders(out).empty()) << out;
}

/// Whether `text` has a line that is not a '#' comment.
inline bool hasDataLine(const std::string& text) {
  for (size_t i = 0; i < text.size(); i = text.find('\n', i) + 1) {
    if (text[i] != '#' && text[i] != '\n') return true;
    if (text.find('\n', i) == std::string::npos) break;
  }
  return false;
}

/// A run's folder holds exactly its files, each complete and readable: the summary parses,
/// the trajectories and covariances read without a malformed line. Returns the summary.
/// final_stream: the run publishes the final stream (auxiliary estimator or rest mode), so
/// odometry.csv is among its files.
inline nlohmann::json expectValidRun(const fs::path& out, bool final_stream = false) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(out)) names.insert(e.path().filename().string());
  std::set<std::string> expected = runFiles();
  if (final_stream) expected.insert("odometry.csv");
  EXPECT_EQ(names, expected) << out;
  EXPECT_TRUE(stagingFolders(out).empty()) << out;
  nlohmann::json summary;
  try {
    summary = nlohmann::json::parse(slurp(out / "summary.json"));
  } catch (const std::exception& e) {
    ADD_FAILURE() << out / "summary.json" << ": " << e.what();
  }
  for (const char* tum : {"trajectory_keyframes.tum", "trajectory_imu.tum"}) {
    const std::string text = slurp(out / tum);
    EXPECT_EQ(text.rfind("# ", 0), 0u) << tum << " has no header";
    EXPECT_TRUE(text.empty() || text.back() == '\n') << tum << " ends inside a line";
    if (!hasDataLine(text)) continue;  // header only (no state): the readers want rows
    io::ReadReport report;
    auto t = io::readTumTrajectory((out / tum).string(), &report);
    EXPECT_TRUE(t.ok()) << t.status().message();
    EXPECT_EQ(report.rows_malformed, 0u) << tum;
  }
  if (hasDataLine(slurp(out / "covariance_keyframes.txt"))) {
    io::ReadReport report;
    auto cov = io::readCovariance((out / "covariance_keyframes.txt").string(), &report);
    EXPECT_TRUE(cov.ok()) << cov.status().message();
    EXPECT_EQ(report.rows_malformed, 0u);
  }
  const std::string states = slurp(out / "states.csv");
  EXPECT_EQ(states.rfind("#timestamp", 0), 0u) << "states.csv has no header";
  EXPECT_TRUE(states.empty() || states.back() == '\n') << "states.csv ends inside a line";
  if (hasDataLine(states)) {
    io::ReadReport report;
    auto st = io::readEurocGroundTruth((out / "states.csv").string(), &report);
    EXPECT_TRUE(st.ok()) << st.status().message();
    EXPECT_EQ(report.rows_malformed, 0u) << "states.csv";
  }
  return summary;
}

inline std::vector<std::string> readLines(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

/// Replaces `path` (possibly a hard link into another dataset) by a new file.
inline void writeLines(const fs::path& path, const std::vector<std::string>& lines) {
  fs::remove(path);
  std::ofstream out(path);
  for (const auto& l : lines) out << l << '\n';
}

/// A copy of the dataset folder `from`: every file hard-linked (cheap; rewrite a file only
/// through writeLines or after fs::remove, never in place).
inline fs::path linkCopy(const fs::path& from, const fs::path& to) {
  fs::remove_all(to);
  fs::create_directories(to);
  for (const auto& e : fs::recursive_directory_iterator(from)) {
    const fs::path dst = to / fs::relative(e.path(), from);
    if (e.is_directory()) {
      fs::create_directories(dst);
      continue;
    }
    std::error_code ec;
    fs::create_hard_link(e.path(), dst, ec);
    if (ec) fs::copy_file(e.path(), dst);  // e.g. protected_hardlinks and a file of another user

  }
  return to;
}

}  // namespace msvio::test
