#pragma once
// Shared helpers for the io tests: a per-test temporary folder and small file writers.

#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace msvio::testing_io {

namespace fs = std::filesystem;

/// The real EuRoC excerpt (tests run from the repository root).
inline std::string eurocStatic() {
  return std::string(MSVIO_SOURCE_DIR) + "/../shared/data/euroc_v101_static";
}

/// A fresh folder under the system temp dir, named after the running test; removed on destruction.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() / ("msvio_io_" + std::string(info->test_suite_name()) + "_" +
                                         info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }
  std::string str(const std::string& rel = "") const {
    return rel.empty() ? path_.string() : (path_ / rel).string();
  }

 private:
  fs::path path_;
};

inline void writeFile(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
}

inline std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

inline bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

inline void put32(std::string& s, uint32_t v) {
  for (int k = 3; k >= 0; --k) s.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}

/// One PNG chunk: length, type, data, CRC over type and data.
inline std::string chunk(const char* type, const std::string& data) {
  std::string c;
  put32(c, static_cast<uint32_t>(data.size()));
  const std::string body = std::string(type, 4) + data;
  c += body;
  put32(c, static_cast<uint32_t>(
               crc32(0L, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size()))));
  return c;
}

/// A small, well-formed PNG file whose IHDR claims `w` x `h` 8-bit grey pixels, with an IDAT
/// of a few compressed bytes (far from enough for that size): ~74 bytes.
inline std::string pngClaiming(uint32_t w, uint32_t h) {
  std::string ihdr;
  put32(ihdr, w);
  put32(ihdr, h);
  ihdr += std::string("\x08\x00\x00\x00\x00", 5);
  const std::vector<uint8_t> raw(16, 0);
  uLongf n = compressBound(raw.size());
  std::vector<uint8_t> z(n);
  compress(z.data(), &n, raw.data(), raw.size());
  return std::string("\x89PNG\r\n\x1a\n", 8) + chunk("IHDR", ihdr) +
         chunk("IDAT", std::string(z.begin(), z.begin() + static_cast<long>(n))) + chunk("IEND", "");
}

}  // namespace msvio::testing_io
