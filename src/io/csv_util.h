#pragma once
/// @file Private, allocation-free helpers for the line-oriented dataset files (EuRoC data.csv,
/// TUM *.txt): a line reader that reuses one buffer, a field splitter into string_views and
/// exact number parsers.

#include <cstdint>
#include <fstream>
#include <string>
#include <string_view>

namespace msvio::io_detail {

/// Reads a text file line by line into one reused buffer; strips a trailing '\r'.
class LineReader {
 public:
  explicit LineReader(const std::string& path) : in_(path, std::ios::binary) { buffer_.reserve(256); }
  bool isOpen() const { return in_.is_open(); }
  /// Next line (valid until the following call); false at end of file or on a read error.
  bool next(std::string_view& line) {
    if (!std::getline(in_, buffer_)) return false;
    ++line_number_;
    if (!buffer_.empty() && buffer_.back() == '\r') buffer_.pop_back();
    line = buffer_;
    return true;
  }
  /// 1-based number of the line last returned.
  int lineNumber() const { return line_number_; }
  /// True when reading stopped because of an I/O error rather than the end of the file.
  bool failed() const { return in_.bad(); }

 private:
  std::ifstream in_;
  std::string buffer_;
  int line_number_ = 0;
};

/// Removes leading and trailing blanks (space, tab).
std::string_view trim(std::string_view s);

/// True for a line that carries no data: empty, blank, or a '#' comment.
bool isCommentOrBlank(std::string_view line);

/// Splits `line` at `delim` (',' for CSV) or, when delim == ' ', at runs of blanks. Stores at
/// most `max_fields` trimmed fields in `out` and returns the total number of fields found.
size_t splitFields(std::string_view line, char delim, std::string_view* out, size_t max_fields);

/// Parses a whole field as a signed 64-bit integer (a leading '+' is allowed).
bool parseInt64(std::string_view s, int64_t& out);

enum class NumberParse { kOk, kMalformed, kNonFinite };

/// Parses a whole field as a double ("nan", "inf" parse as kNonFinite).
NumberParse parseDouble(std::string_view s, double& out);

/// Parses decimal seconds ("1305031102.175304") into nanoseconds exactly, without going through
/// a double; more than 9 decimals are rounded half up. Rejects signs, exponents and garbage.
bool parseSecondsToNs(std::string_view s, int64_t& out);

}  // namespace msvio::io_detail
