#include "yaml_util.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

namespace msvio::io_detail {

namespace {

std::string yamlErrorMessage(const std::string& source, const YAML::Exception& e) {
  if (e.mark.is_null()) return fmt::format("{}: YAML error: {}", source, e.msg);
  return fmt::format("{}:{}:{}: YAML syntax error: {}", source, e.mark.line + 1, e.mark.column + 1, e.msg);
}

Status keyError(const std::string& file, const YAML::Node& node, const char* key, const std::string& what) {
  return Status::Errorf("{}: key '{}': {}", where(file, node), key, what);
}

Status missingKey(const std::string& file, const YAML::Node& map, const char* key) {
  return Status::Errorf("{}: required key '{}' is missing", where(file, map), key);
}

}  // namespace

Result<YAML::Node> loadYamlString(const std::string& text, const std::string& source) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return Status::Error(yamlErrorMessage(source, e));
  }
}

Result<YAML::Node> loadYamlFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    return Status::Errorf("{}: is a folder, not a YAML file", path);
  auto tooLarge = [&](const std::string& is) {
    return Status::Errorf("{}: is {} the {} bytes (8 MiB) a YAML file may have", path, is, kMaxYamlFileBytes);
  };
  if (std::filesystem::is_regular_file(path, ec)) {
    const std::uintmax_t size = std::filesystem::file_size(path, ec);
    if (!ec && size > kMaxYamlFileBytes) return tooLarge(fmt::format("{} bytes, more than", size));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Errorf("{}: cannot open file", path);
  // Read with the cap also where no size is known (a FIFO, /dev/zero), or the file grew.
  std::string text;
  char chunk[65536];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    text.append(chunk, static_cast<size_t>(in.gcount()));
    if (text.size() > kMaxYamlFileBytes) return tooLarge("longer than");
  }
  if (in.bad()) return Status::Errorf("{}: read error", path);
  // OpenCV FileStorage writes "%YAML:1.0", which is not a valid YAML directive. Turn it into a
  // comment of the same length so that line numbers stay exact.
  if (text.rfind("%YAML:", 0) == 0) text[0] = '#';
  return loadYamlString(text, path);
}

std::string where(const std::string& file, const YAML::Node& node) {
  const YAML::Mark m = node.Mark();
  if (m.is_null()) return file;
  return fmt::format("{}:{}", file, m.line + 1);
}

std::string describeNode(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null:
      return "no value";
    case YAML::NodeType::Scalar:
      return fmt::format("'{}'", node.Scalar());
    case YAML::NodeType::Sequence:
      return fmt::format("a sequence of {}", node.size());
    case YAML::NodeType::Map:
      return "a map";
    default:
      return "nothing";
  }
}

bool decodeDouble(const YAML::Node& node, double& out) {
  if (!node.IsScalar()) return false;
  return YAML::convert<double>::decode(node, out);
}

bool decodeInt(const YAML::Node& node, long long& out) {
  if (!node.IsScalar()) return false;
  return YAML::convert<long long>::decode(node, out);
}

Status readDouble(const YAML::Node& map, const char* key, const std::string& file, bool required,
                  double& out) {
  const YAML::Node n = map[key];
  if (!n.IsDefined()) return required ? missingKey(file, map, key) : Status::Ok();
  double v = 0;
  if (!decodeDouble(n, v)) return keyError(file, n, key, "expected a number, got " + describeNode(n));
  if (!std::isfinite(v)) return keyError(file, n, key, "value is not finite");
  out = v;
  return Status::Ok();
}

Status readInt(const YAML::Node& map, const char* key, const std::string& file, bool required,
               long long& out) {
  const YAML::Node n = map[key];
  if (!n.IsDefined()) return required ? missingKey(file, map, key) : Status::Ok();
  long long v = 0;
  if (!decodeInt(n, v)) return keyError(file, n, key, "expected an integer, got " + describeNode(n));
  out = v;
  return Status::Ok();
}

Status readString(const YAML::Node& map, const char* key, const std::string& file, bool required,
                  std::string& out) {
  const YAML::Node n = map[key];
  if (!n.IsDefined()) return required ? missingKey(file, map, key) : Status::Ok();
  if (!n.IsScalar()) return keyError(file, n, key, "expected a string, got " + describeNode(n));
  out = n.Scalar();
  return Status::Ok();
}

Status readDoubleList(const YAML::Node& map, const char* key, const std::string& file, bool required,
                      int expected_size, std::vector<double>& out) {
  const YAML::Node n = map[key];
  if (!n.IsDefined()) return required ? missingKey(file, map, key) : Status::Ok();
  if (!n.IsSequence()) return keyError(file, n, key, "expected a list of numbers, got " + describeNode(n));
  if (expected_size >= 0 && n.size() != static_cast<size_t>(expected_size)) {
    return keyError(file, n, key, fmt::format("expected {} numbers, got {}", expected_size, n.size()));
  }
  std::vector<double> values;
  values.reserve(n.size());
  for (size_t i = 0; i < n.size(); ++i) {
    double v = 0;
    if (!decodeDouble(n[i], v)) {
      return keyError(file, n[i], key,
                      fmt::format("element {}: expected a number, got {}", i, describeNode(n[i])));
    }
    if (!std::isfinite(v)) return keyError(file, n[i], key, fmt::format("element {} is not finite", i));
    values.push_back(v);
  }
  out = std::move(values);
  return Status::Ok();
}

Status readMatrix4(const YAML::Node& map, const char* key, const std::string& file, bool required,
                   Eigen::Matrix4d& out) {
  const YAML::Node n = map[key];
  if (!n.IsDefined()) return required ? missingKey(file, map, key) : Status::Ok();
  if (!n.IsMap()) return keyError(file, n, key, "expected a map {rows, cols, data}, got " + describeNode(n));
  const std::string rows_key = std::string(key) + ".rows";
  const std::string cols_key = std::string(key) + ".cols";
  const std::string data_key = std::string(key) + ".data";
  long long dims[2] = {0, 0};
  const char* dim_names[2] = {"rows", "cols"};
  const std::string* dim_keys[2] = {&rows_key, &cols_key};
  for (int i = 0; i < 2; ++i) {
    const YAML::Node d = n[dim_names[i]];
    if (!d.IsDefined()) return missingKey(file, n, dim_keys[i]->c_str());
    if (!decodeInt(d, dims[i])) {
      return keyError(file, d, dim_keys[i]->c_str(), "expected an integer, got " + describeNode(d));
    }
  }
  if (dims[0] != 4 || dims[1] != 4) {
    return keyError(file, n, key,
                    fmt::format("expected a 4x4 matrix, got rows={} cols={}", dims[0], dims[1]));
  }
  const YAML::Node d = n["data"];
  if (!d.IsDefined()) return missingKey(file, n, data_key.c_str());
  if (!d.IsSequence() || d.size() != 16) {
    return keyError(file, d, data_key.c_str(), "expected a list of 16 numbers, got " + describeNode(d));
  }
  for (size_t i = 0; i < 16; ++i) {
    double v = 0;
    if (!decodeDouble(d[i], v) || !std::isfinite(v)) {
      return keyError(file, d[i], data_key.c_str(),
                      fmt::format("element {}: expected a finite number, got {}", i, describeNode(d[i])));
    }
    out(static_cast<Eigen::Index>(i / 4), static_cast<Eigen::Index>(i % 4)) = v;
  }
  return Status::Ok();
}

}  // namespace msvio::io_detail
