#include "csv_util.h"

#include <charconv>
#include <cmath>
#include <limits>

namespace msvio::io_detail {

namespace {
bool isBlank(char c) { return c == ' ' || c == '\t'; }
}  // namespace

std::string_view trim(std::string_view s) {
  size_t b = 0, e = s.size();
  while (b < e && isBlank(s[b])) ++b;
  while (e > b && isBlank(s[e - 1])) --e;
  return s.substr(b, e - b);
}

bool isCommentOrBlank(std::string_view line) {
  const std::string_view t = trim(line);
  return t.empty() || t.front() == '#';
}

size_t splitFields(std::string_view line, char delim, std::string_view* out, size_t max_fields) {
  size_t n = 0;
  if (delim == ' ') {
    size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && isBlank(line[i])) ++i;
      if (i >= line.size()) break;
      const size_t start = i;
      while (i < line.size() && !isBlank(line[i])) ++i;
      if (n < max_fields) out[n] = line.substr(start, i - start);
      ++n;
    }
    return n;
  }
  size_t start = 0;
  while (true) {
    const size_t pos = line.find(delim, start);
    const std::string_view field =
        line.substr(start, pos == std::string_view::npos ? std::string_view::npos : pos - start);
    if (n < max_fields) out[n] = trim(field);
    ++n;
    if (pos == std::string_view::npos) break;
    start = pos + 1;
  }
  return n;
}

bool parseInt64(std::string_view s, int64_t& out) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

NumberParse parseDouble(std::string_view s, double& out) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return NumberParse::kMalformed;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out, std::chars_format::general);
  if (r.ptr != s.data() + s.size()) return NumberParse::kMalformed;
  if (r.ec == std::errc::result_out_of_range) return NumberParse::kNonFinite;
  if (r.ec != std::errc()) return NumberParse::kMalformed;
  return std::isfinite(out) ? NumberParse::kOk : NumberParse::kNonFinite;
}

bool parseSecondsToNs(std::string_view s, int64_t& out) {
  constexpr int64_t kMaxSec = std::numeric_limits<int64_t>::max() / 1'000'000'000 - 1;
  s = trim(s);
  if (s.empty()) return false;
  const size_t dot = s.find('.');
  const std::string_view whole = s.substr(0, dot);
  const std::string_view frac = dot == std::string_view::npos ? std::string_view() : s.substr(dot + 1);
  if (whole.empty() && frac.empty()) return false;
  int64_t sec = 0;
  for (char c : whole) {
    if (c < '0' || c > '9') return false;
    sec = sec * 10 + (c - '0');
    if (sec > kMaxSec) return false;  // keeps sec * 1e9 + ns in range
  }
  int64_t ns = 0;
  int64_t scale = 100'000'000;
  bool round_up = false;
  for (size_t i = 0; i < frac.size(); ++i) {
    const char c = frac[i];
    if (c < '0' || c > '9') return false;
    if (i < 9) {
      ns += (c - '0') * scale;
      scale /= 10;
    } else if (i == 9) {
      round_up = c >= '5';
    }
  }
  out = sec * 1'000'000'000 + ns + (round_up ? 1 : 0);
  return true;
}

}  // namespace msvio::io_detail
