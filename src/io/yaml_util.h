#pragma once
/// @file Private helpers for reading YAML with messages that name file, line and key.
/// yaml-cpp marks are 0-based; messages use 1-based lines as editors show them.

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "msvio/core/status.h"

namespace msvio::io_detail {

/// The largest YAML file read (configuration, sensor.yaml, camchain, scenario): 8 MiB, ~650x
/// config/default.yaml with every key documented. yaml-cpp's node tree takes tens of times a
/// file's size in memory, so a larger file is refused before it is parsed.
constexpr std::uintmax_t kMaxYamlFileBytes = std::uintmax_t{8} << 20;

/// Parses a YAML file. Accepts the OpenCV-style "%YAML:1.0" first line of EuRoC files.
/// Errors: missing/unreadable file, a file over kMaxYamlFileBytes ("X: is N bytes, more than
/// the 8388608 bytes (8 MiB) a YAML file may have"), or a syntax error with its line and column.
Result<YAML::Node> loadYamlFile(const std::string& path);

/// Parses YAML text; `source` names it in error messages.
Result<YAML::Node> loadYamlString(const std::string& text, const std::string& source);

/// "file:line" of a node (1-based line), or just "file" when the node has no mark.
std::string where(const std::string& file, const YAML::Node& node);

/// A short printable form of a node for error messages ("'abc'", "a sequence", "a map").
std::string describeNode(const YAML::Node& node);

/// Readers of one key of a YAML map. They return Ok and leave `out` unchanged when the key is
/// absent and not `required`; otherwise an error "file:line: key 'k': expected ..., got ...".
Status readDouble(const YAML::Node& map, const char* key, const std::string& file, bool required,
                  double& out);
Status readInt(const YAML::Node& map, const char* key, const std::string& file, bool required,
               long long& out);
Status readString(const YAML::Node& map, const char* key, const std::string& file, bool required,
                  std::string& out);
/// A sequence of numbers; `expected_size` < 0 accepts any length.
Status readDoubleList(const YAML::Node& map, const char* key, const std::string& file, bool required,
                      int expected_size, std::vector<double>& out);
/// An OpenCV/EuRoC matrix {rows: 4, cols: 4, data: [16 numbers row-major]}.
Status readMatrix4(const YAML::Node& map, const char* key, const std::string& file, bool required,
                   Eigen::Matrix4d& out);

/// Decoders of a single node (no key lookup); `what` names it in messages.
bool decodeDouble(const YAML::Node& node, double& out);
bool decodeInt(const YAML::Node& node, long long& out);

}  // namespace msvio::io_detail
