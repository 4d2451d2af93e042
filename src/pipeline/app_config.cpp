// The visitor templates of io/config.h are instantiated for AppConfig once, here, rather than
// in every program and test that loads a configuration file.
#include "msvio/pipeline/app_config.h"

#include "msvio/io/config.h"

namespace msvio {

Status loadAppConfig(const std::string& path, AppConfig& config) { return loadOptionsFile(path, config); }

std::string dumpAppConfig(const AppConfig& config) { return dumpOptions(config); }

}  // namespace msvio
