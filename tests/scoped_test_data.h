#pragma once
/// @file Removes a test's rendered dataset when the test ends. The suite renders its flights into
/// build/test_data (tens to hundreds of MB each, ~6 GB in all before this guard); a test that has
/// read what it needs leaves nothing behind. MSVIO_KEEP_TEST_DATA=1 keeps every folder for a look
/// after the run.

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>
#include <utility>

namespace msvio::test {

class ScopedTestData {
 public:
  explicit ScopedTestData(std::string dir) : dir_(std::move(dir)) {}
  ScopedTestData(const ScopedTestData&) = delete;
  ScopedTestData& operator=(const ScopedTestData&) = delete;
  ~ScopedTestData() {
    const char* keep = std::getenv("MSVIO_KEEP_TEST_DATA");
    if (keep != nullptr && *keep != '\0' && std::string(keep) != "0") return;
    // Only what the suite rendered: a folder under a test_data directory, never anything else.
    if (dir_.empty() || dir_.find("/test_data/") == std::string::npos) return;
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

 private:
  std::string dir_;
};

}  // namespace msvio::test
