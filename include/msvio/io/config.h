#pragma once
/// @file YAML configuration driven by the Options visitor framework (core/params.h).
///
/// One `visitFields` list per Options struct gives, with no per-module code:
///   - loadOptions / loadOptionsFile: read every key present, check its type and constraint,
///     reject unknown keys (typos) — each error as "file:line: key 'a.b.c': what" — then run
///     validateOptions (cross-field checks). Keys that are absent keep their current value, so
///     loading a file over the defaults gives the effective configuration.
///   - dumpOptions: the effective configuration as YAML, each field preceded by its doc, unit
///     and constraint as a comment; loading the dump gives back identical values.
///
/// Value syntax: bool true/false; integers; doubles (also .nan/.inf, rejected by the finiteness
/// check); strings; fixed-size Eigen matrices as a flat row-major list of rows*cols numbers or
/// as nested lists [[row 0], [row 1], ...]; std::vector<double> and std::vector<std::string> as
/// lists; nested Options structs as maps (an empty `section:` keeps the defaults); enums with
/// names (core/params.h, EnumName) as one of their names.

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "msvio/core/params.h"
#include "msvio/core/status.h"

namespace msvio {

namespace config_detail {

/// "file:line" of a node (1-based), or "file" when it has no mark.
std::string where(const std::string& source, const YAML::Node& node);
/// Short description of a node for messages: "'abc'", "a list of 3", "a map", "no value".
std::string describe(const YAML::Node& node);
/// Parses a config file (missing file and syntax errors with line are errors).
Result<YAML::Node> loadFile(const std::string& path);

// Decoders: empty string on success, else why the node does not fit.
std::string decodeBool(const YAML::Node& n, bool& out);
std::string decodeInteger(const YAML::Node& n, long long lo, unsigned long long hi, long long& out_signed,
                          unsigned long long& out_unsigned, bool is_unsigned);
std::string decodeDouble(const YAML::Node& n, double& out);
std::string decodeString(const YAML::Node& n, std::string& out);
std::string decodeDoubleList(const YAML::Node& n, std::vector<double>& out);
std::string decodeStringList(const YAML::Node& n, std::vector<std::string>& out);
/// A rows x cols matrix, flat row-major or nested; `out` receives rows*cols values row-major.
std::string decodeMatrix(const YAML::Node& n, int rows, int cols, std::vector<double>& out);

// Formatters for dumpOptions (round-trip exact).
std::string formatDouble(double x);
std::string formatString(const std::string& s);
std::string formatDoubleList(const std::vector<double>& v);
std::string formatStringList(const std::vector<std::string>& v);
/// Row-major values of a rows x cols matrix: flat list for vectors, nested lists otherwise.
std::string formatMatrix(const std::vector<double>& row_major, int rows, int cols);

/// "unknown key 'a.b' ... (did you mean 'a.c'?)" for every key of `map` not in `known`.
void reportUnknownKeys(const YAML::Node& map, const std::vector<const char*>& known,
                       const std::string& prefix, const std::string& source,
                       std::vector<std::string>& errors);
/// Joins errors into one Status, in file order ("source:line: ..." sorted by line; at most 20).
Status joinErrors(std::vector<std::string> errors, const std::string& source);

/// Options structs may define `void keysLoaded(const std::vector<std::string>& keys)`: after a
/// file is read over them, it is called with the names of the keys the file set in that
/// section, for settings whose meaning depends on whether the user gave them (ImuOptions' noise
/// overrides the dataset's only when set in a file).
template <typename T, typename = void>
struct HasKeysLoaded : std::false_type {};
template <typename T>
struct HasKeysLoaded<T, std::void_t<decltype(std::declval<T&>().keysLoaded(std::declval<const std::vector<std::string>&>()))>>
    : std::true_type {};

/// Reads each field present in a YAML map into an Options struct.
class LoadVisitor {
 public:
  LoadVisitor(const YAML::Node& map, const std::string& source, std::string prefix,
              std::vector<std::string>& errors)
      : map_(map), source_(source), prefix_(std::move(prefix)), errors_(errors) {}

  template <typename F>
  void operator()(const char* name, F& value, const char* /*doc*/, const Constraint& c = {}) {
    known_.push_back(name);
    const YAML::Node n = map_[name];
    if (!n.IsDefined()) return;
    std::string why = decode(n, value, c);
    if (!why.empty()) {
      errors_.push_back(fmt::format("{}: key '{}{}': {}", where(source_, n), prefix_, name, why));
    } else {
      loaded_.emplace_back(name);
    }
  }

  template <typename S>
  void section(const char* name, S& sub, const char* /*doc*/) {
    known_.push_back(name);
    const YAML::Node n = map_[name];
    if (!n.IsDefined() || n.IsNull()) return;
    if (!n.IsMap()) {
      errors_.push_back(fmt::format("{}: key '{}{}': expected a section (map of keys), got {}",
                                    where(source_, n), prefix_, name, describe(n)));
      return;
    }
    LoadVisitor child(n, source_, prefix_ + name + ".", errors_);
    sub.visitFields(child);
    child.finish();
    if constexpr (HasKeysLoaded<S>::value) sub.keysLoaded(child.loaded());
  }

  /// Marks a key of this map as read by someone else (not reported as unknown).
  void claim(const char* name) { known_.push_back(name); }
  /// Reports the keys of this map that no field claimed.
  void finish() { reportUnknownKeys(map_, known_, prefix_, source_, errors_); }
  /// The fields (not sections) of this map that were read without error.
  const std::vector<std::string>& loaded() const { return loaded_; }

 private:
  template <typename F>
  static std::string decode(const YAML::Node& n, F& value, const Constraint& c) {
    std::string why;
    if constexpr (std::is_same_v<F, bool>) {
      why = decodeBool(n, value);
    } else if constexpr (std::is_integral_v<F>) {
      long long s = 0;
      unsigned long long u = 0;
      why = decodeInteger(n, static_cast<long long>(std::numeric_limits<F>::min()),
                          static_cast<unsigned long long>(std::numeric_limits<F>::max()), s, u,
                          std::is_unsigned_v<F>);
      if (why.empty()) {
        const F v = std::is_unsigned_v<F> ? static_cast<F>(u) : static_cast<F>(s);
        why = c.checkNumber(static_cast<double>(v));
        if (why.empty()) value = v;
      }
    } else if constexpr (std::is_floating_point_v<F>) {
      double v = 0;
      why = decodeDouble(n, v);
      if (why.empty()) why = c.checkNumber(v);
      if (why.empty()) value = static_cast<F>(v);
    } else if constexpr (std::is_same_v<F, std::string>) {
      std::string v;
      why = decodeString(n, v);
      if (why.empty()) why = c.checkString(v);
      if (why.empty()) value = std::move(v);
    } else if constexpr (detail::HasEnumNames<F>::value) {
      std::string v;
      why = decodeString(n, v);
      if (why.empty() && !parseEnum(v, value)) why = enumConstraint<F>().checkString(v);
    } else if constexpr (std::is_same_v<F, std::vector<double>>) {
      std::vector<double> v;
      why = decodeDoubleList(n, v);
      for (size_t i = 0; i < v.size() && why.empty(); ++i) {
        const std::string w = c.checkNumber(v[i]);
        if (!w.empty()) why = fmt::format("element {}: {}", i, w);
      }
      if (why.empty()) value = std::move(v);
    } else if constexpr (std::is_same_v<F, std::vector<std::string>>) {
      std::vector<std::string> v;
      why = decodeStringList(n, v);
      for (size_t i = 0; i < v.size() && why.empty(); ++i) {
        const std::string w = c.checkString(v[i]);
        if (!w.empty()) why = fmt::format("element {}: {}", i, w);
      }
      if (why.empty()) value = std::move(v);
    } else if constexpr (detail::IsEigenMatrix<F>::value) {
      static_assert(F::RowsAtCompileTime > 0 && F::ColsAtCompileTime > 0, "only fixed-size Eigen types");
      std::vector<double> v;
      why = decodeMatrix(n, F::RowsAtCompileTime, F::ColsAtCompileTime, v);
      for (size_t i = 0; i < v.size() && why.empty(); ++i) {
        const std::string w = c.checkNumber(v[i]);
        if (!w.empty()) why = fmt::format("element {}: {}", i, w);
      }
      if (why.empty()) {
        for (Eigen::Index r = 0; r < value.rows(); ++r) {
          for (Eigen::Index k = 0; k < value.cols(); ++k) {
            value(r, k) = static_cast<typename F::Scalar>(v[static_cast<size_t>(r * value.cols() + k)]);
          }
        }
      }
    } else {
      static_assert(sizeof(F) == 0, "unsupported Options field type");
    }
    return why;
  }

  const YAML::Node map_;
  const std::string& source_;
  std::string prefix_;
  std::vector<std::string>& errors_;
  std::vector<const char*> known_;
  std::vector<std::string> loaded_;
};

/// Writes each field as commented YAML.
class DumpVisitor {
 public:
  explicit DumpVisitor(int indent = 0) : indent_(indent) {}

  template <typename F>
  void operator()(const char* name, F& value, const char* doc, const Constraint& c = {}) {
    if constexpr (detail::HasEnumNames<F>::value) {
      comment(doc, c.kind == Constraint::Kind::kNone ? enumConstraint<F>() : c);
    } else {
      comment(doc, c);
    }
    out_ += pad() + name + ": " + format(value) + "\n";
  }

  template <typename S>
  void section(const char* name, S& sub, const char* doc) {
    if (indent_ == 0 && !out_.empty()) out_ += "\n";
    comment(doc, Constraint::none());
    DumpVisitor child(indent_ + 2);
    sub.visitFields(child);
    if (child.out_.empty()) {
      out_ += pad() + name + ": {}\n";
    } else {
      out_ += pad() + name + ":\n" + child.out_;
    }
  }

  const std::string& text() const { return out_; }

 private:
  std::string pad() const { return std::string(static_cast<size_t>(indent_), ' '); }
  void comment(const char* doc, const Constraint& c) {
    std::string line = doc ? doc : "";
    const std::string d = c.describe();
    if (!d.empty()) line += (line.empty() ? "" : " ") + std::string("(") + d + ")";
    if (!line.empty()) out_ += pad() + "# " + line + "\n";
  }
  template <typename F>
  static std::string format(const F& value) {
    if constexpr (std::is_same_v<F, bool>) {
      return value ? "true" : "false";
    } else if constexpr (std::is_integral_v<F>) {
      return fmt::format("{}", value);
    } else if constexpr (std::is_floating_point_v<F>) {
      return formatDouble(static_cast<double>(value));
    } else if constexpr (std::is_same_v<F, std::string>) {
      return formatString(value);
    } else if constexpr (detail::HasEnumNames<F>::value) {
      const char* n = enumName(value);
      return formatString(n != nullptr ? n : "");
    } else if constexpr (std::is_same_v<F, std::vector<double>>) {
      return formatDoubleList(value);
    } else if constexpr (std::is_same_v<F, std::vector<std::string>>) {
      return formatStringList(value);
    } else if constexpr (detail::IsEigenMatrix<F>::value) {
      std::vector<double> v;
      v.reserve(static_cast<size_t>(value.size()));
      for (Eigen::Index r = 0; r < value.rows(); ++r) {
        for (Eigen::Index k = 0; k < value.cols(); ++k) v.push_back(static_cast<double>(value(r, k)));
      }
      return formatMatrix(v, static_cast<int>(value.rows()), static_cast<int>(value.cols()));
    } else {
      static_assert(sizeof(F) == 0, "unsupported Options field type");
    }
  }

  int indent_;
  std::string out_;
};

}  // namespace config_detail

/// Overlays the keys of `node` (a map, or null for "nothing to change") on `opts`. Reports every
/// wrong-typed or out-of-constraint value and every unknown key as "source:line: key 'a.b': ...",
/// then runs validateOptions. On error `opts` is left unchanged. `caller_keys`: top-level keys
/// the caller reads itself (e.g. a scenario's camera list), neither loaded nor unknown here.
template <typename Options>
Status loadOptions(const YAML::Node& node, Options& opts, const std::string& source_name,
                   const std::vector<const char*>& caller_keys = {}) {
  static_assert(detail::HasVisitFields<Options>::value, "Options must define visitFields()");
  if (node.IsNull() || !node.IsDefined()) return validateOptions(opts).withContext(source_name);
  if (!node.IsMap()) {
    return Status::Errorf("{}: expected a map of keys at the top level, got {}",
                          config_detail::where(source_name, node), config_detail::describe(node));
  }
  Options loaded = opts;
  std::vector<std::string> errors;
  config_detail::LoadVisitor v(node, source_name, "", errors);
  for (const char* k : caller_keys) v.claim(k);
  loaded.visitFields(v);
  v.finish();
  if (!errors.empty()) return config_detail::joinErrors(std::move(errors), source_name);
  if constexpr (config_detail::HasKeysLoaded<Options>::value) loaded.keysLoaded(v.loaded());
  if (Status s = validateOptions(loaded); !s.ok()) return s.withContext(source_name);
  opts = std::move(loaded);
  return Status::Ok();
}

/// Loads a YAML file over `opts` (see loadOptions). Missing/unreadable file or a YAML syntax
/// error (with line and column) is an error.
template <typename Options>
Status loadOptionsFile(const std::string& path, Options& opts) {
  auto node = config_detail::loadFile(path);
  if (!node.ok()) return node.status();
  return loadOptions(*node, opts, path);
}

/// The options as commented YAML that loadOptions reads back to identical values.
template <typename Options>
std::string dumpOptions(const Options& opts) {
  config_detail::DumpVisitor v;
  const_cast<Options&>(opts).visitFields(v);  // visitFields is non-const; dumping only reads
  return v.text();
}

}  // namespace msvio
