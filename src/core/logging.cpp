#include "msvio/core/logging.h"

#include <spdlog/sinks/stdout_color_sinks.h>

namespace msvio {

std::shared_ptr<spdlog::logger> getLogger(const std::string& name) {
  if (auto existing = spdlog::get(name)) return existing;
  auto logger = spdlog::stderr_color_mt(name);
  logger->set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");
  return logger;
}

}  // namespace msvio
