#pragma once
/// @file Shared by the libFuzzer targets (fuzz/README.md): the readers under test take file
/// paths, so each input is written to a file in a per-process scratch folder first.

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace msvio::fuzz {

/// A scratch folder for this process, created on first use (removed by scripts/fuzz.sh).
inline const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    const char* base = std::getenv("MSVIO_FUZZ_TMP");
    std::filesystem::path d =
        std::filesystem::path(base ? base : "/tmp") / ("msvio_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

/// Writes `size` bytes to `path` (truncating); aborts when that fails, since every later
/// verdict would be about a stale file.
inline void writeBytes(const std::filesystem::path& path, const uint8_t* data, size_t size) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
}

inline void writeText(const std::filesystem::path& path, const std::string& text) {
  writeBytes(path, reinterpret_cast<const uint8_t*>(text.data()), text.size());
}

/// Fails the run (a finding): an invariant of the reader does not hold.
#define MSVIO_FUZZ_CHECK(cond)                                                          \
  do {                                                                                  \
    if (!(cond)) {                                                                      \
      std::fprintf(stderr, "%s:%d: invariant failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                     \
    }                                                                                   \
  } while (0)

}  // namespace msvio::fuzz
