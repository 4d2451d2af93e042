#include "msvio/io/config.h"

#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

#include "yaml_util.h"

namespace msvio::config_detail {

std::string where(const std::string& source, const YAML::Node& node) {
  return io_detail::where(source, node);
}

std::string describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Sequence:
      return fmt::format("a list of {}", node.size());
    default:
      return io_detail::describeNode(node);
  }
}

Result<YAML::Node> loadFile(const std::string& path) { return io_detail::loadYamlFile(path); }

std::string decodeBool(const YAML::Node& n, bool& out) {
  if (n.IsScalar() && YAML::convert<bool>::decode(n, out)) return "";
  return "expected true or false, got " + describe(n);
}

std::string decodeInteger(const YAML::Node& n, long long lo, unsigned long long hi, long long& out_signed,
                          unsigned long long& out_unsigned, bool is_unsigned) {
  if (!n.IsScalar()) return "expected an integer, got " + describe(n);
  if (is_unsigned) {
    long long probe = 0;
    if (io_detail::decodeInt(n, probe) && probe < 0) return fmt::format("value {} must be >= 0", probe);
    if (!YAML::convert<unsigned long long>::decode(n, out_unsigned))
      return "expected an integer, got " + describe(n);
    if (out_unsigned > hi) return fmt::format("value {} is out of range [0, {}]", out_unsigned, hi);
    return "";
  }
  if (!io_detail::decodeInt(n, out_signed)) return "expected an integer, got " + describe(n);
  if (out_signed < lo || static_cast<unsigned long long>(std::max(out_signed, 0LL)) > hi) {
    return fmt::format("value {} is out of range [{}, {}]", out_signed, lo, hi);
  }
  return "";
}

std::string decodeDouble(const YAML::Node& n, double& out) {
  if (io_detail::decodeDouble(n, out)) return "";
  return "expected a number, got " + describe(n);
}

std::string decodeString(const YAML::Node& n, std::string& out) {
  if (!n.IsScalar()) return "expected a string, got " + describe(n);
  out = n.Scalar();
  return "";
}

std::string decodeDoubleList(const YAML::Node& n, std::vector<double>& out) {
  if (!n.IsSequence()) return "expected a list of numbers, got " + describe(n);
  out.clear();
  out.reserve(n.size());
  for (size_t i = 0; i < n.size(); ++i) {
    double v = 0;
    if (!io_detail::decodeDouble(n[i], v))
      return fmt::format("element {}: expected a number, got {}", i, describe(n[i]));
    out.push_back(v);
  }
  return "";
}

std::string decodeStringList(const YAML::Node& n, std::vector<std::string>& out) {
  if (!n.IsSequence()) return "expected a list of strings, got " + describe(n);
  out.clear();
  for (size_t i = 0; i < n.size(); ++i) {
    if (!n[i].IsScalar()) return fmt::format("element {}: expected a string, got {}", i, describe(n[i]));
    out.push_back(n[i].Scalar());
  }
  return "";
}

std::string decodeMatrix(const YAML::Node& n, int rows, int cols, std::vector<double>& out) {
  const size_t size = static_cast<size_t>(rows * cols);
  const std::string shape = fmt::format("{}x{}", rows, cols);
  if (!n.IsSequence()) return fmt::format("expected a {} matrix as a list, got {}", shape, describe(n));
  out.clear();
  out.reserve(size);
  const bool nested = n.size() > 0 && n[0].IsSequence();
  if (!nested) {
    if (n.size() != size) {
      return fmt::format("expected {} numbers (a {} matrix, row-major) or {} nested rows, got {}", size,
                         shape, rows, describe(n));
    }
    return decodeDoubleList(n, out);
  }
  if (n.size() != static_cast<size_t>(rows)) {
    return fmt::format("expected {} rows of {} numbers, got {} rows", rows, cols, n.size());
  }
  for (size_t r = 0; r < n.size(); ++r) {
    const YAML::Node row = n[r];
    if (!row.IsSequence() || row.size() != static_cast<size_t>(cols)) {
      return fmt::format("row {}: expected a list of {} numbers, got {}", r, cols, describe(row));
    }
    for (size_t c = 0; c < row.size(); ++c) {
      double v = 0;
      if (!io_detail::decodeDouble(row[c], v)) {
        return fmt::format("row {} element {}: expected a number, got {}", r, c, describe(row[c]));
      }
      out.push_back(v);
    }
  }
  return "";
}

std::string formatDouble(double x) {
  if (std::isnan(x)) return ".nan";
  if (std::isinf(x)) return x > 0 ? ".inf" : "-.inf";
  std::string s = fmt::format("{}", x);  // shortest representation that reads back exactly
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

std::string formatString(const std::string& s) {
  std::string out = "\"";
  for (unsigned char ch : s) {
    switch (ch) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (ch < 0x20 || ch == 0x7f) {
          out += fmt::format("\\x{:02x}", ch);
        } else {
          out += static_cast<char>(ch);
        }
    }
  }
  return out + "\"";
}

std::string formatDoubleList(const std::vector<double>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + formatDouble(v[i]);
  return s + "]";
}

std::string formatStringList(const std::vector<std::string>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + formatString(v[i]);
  return s + "]";
}

std::string formatMatrix(const std::vector<double>& row_major, int rows, int cols) {
  if (rows == 1 || cols == 1) return formatDoubleList(row_major);
  std::string s = "[";
  for (int r = 0; r < rows; ++r) {
    s += r ? ", [" : "[";
    for (int c = 0; c < cols; ++c)
      s += (c ? ", " : "") + formatDouble(row_major[static_cast<size_t>(r * cols + c)]);
    s += "]";
  }
  return s + "]";
}

namespace {

size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace

void reportUnknownKeys(const YAML::Node& map, const std::vector<const char*>& known,
                       const std::string& prefix, const std::string& source,
                       std::vector<std::string>& errors) {
  if (!map.IsMap()) return;
  std::vector<std::pair<std::string, YAML::Mark>> seen;
  for (auto it = map.begin(); it != map.end(); ++it) {
    const YAML::Node key = it->first;
    const std::string name = key.IsScalar() ? key.Scalar() : describe(key);
    // yaml-cpp keeps duplicate keys and lookups see only the first: a silent override otherwise.
    const auto dup = std::find_if(seen.begin(), seen.end(), [&](const auto& s) { return s.first == name; });
    if (dup != seen.end()) {
      errors.push_back(fmt::format("{}: duplicate key '{}{}' (first on line {})", where(source, key), prefix,
                                   name, dup->second.line + 1));
      continue;
    }
    seen.emplace_back(name, key.Mark());
    if (std::any_of(known.begin(), known.end(), [&](const char* k) { return name == k; })) continue;
    std::string hint;
    size_t best = std::max<size_t>(2, name.size() / 3) + 1;
    for (const char* k : known) {
      const size_t d = editDistance(name, k);
      if (d < best) {
        best = d;
        hint = fmt::format(" (did you mean '{}{}'?)", prefix, k);
      }
    }
    if (hint.empty() && !known.empty()) {
      hint = fmt::format(" (known keys here: {})", fmt::join(known, ", "));
    }
    errors.push_back(fmt::format("{}: unknown key '{}{}'{}", where(source, key), prefix, name, hint));
  }
}

Status joinErrors(std::vector<std::string> errors, const std::string& source) {
  constexpr size_t kMaxListed = 20;
  // Errors are found in field order; list them in file order, which is how users read them.
  auto lineOf = [&source](const std::string& e) {
    long line = 0;
    if (e.size() > source.size() + 1 && e.compare(0, source.size(), source) == 0 && e[source.size()] == ':') {
      for (size_t i = source.size() + 1; i < e.size() && e[i] >= '0' && e[i] <= '9'; ++i)
        line = line * 10 + (e[i] - '0');
    }
    return line;
  };
  std::stable_sort(errors.begin(), errors.end(),
                   [&](const std::string& a, const std::string& b) { return lineOf(a) < lineOf(b); });
  std::string msg;
  for (size_t i = 0; i < errors.size() && i < kMaxListed; ++i) msg += (i ? "\n" : "") + errors[i];
  if (errors.size() > kMaxListed) msg += fmt::format("\n... and {} more errors", errors.size() - kMaxListed);
  return Status::Error(msg);
}

}  // namespace msvio::config_detail
