#pragma once
/// @file Named loggers: each estimator instance logs through its own spdlog logger (no globals
/// in the library beyond spdlog's registry, which the application owns).

#include <memory>
#include <string>

#include <spdlog/spdlog.h>

namespace msvio {

/// Returns the logger `name`, creating a colored stderr logger if it does not exist yet.
std::shared_ptr<spdlog::logger> getLogger(const std::string& name);

}  // namespace msvio
