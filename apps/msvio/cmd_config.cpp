// `msvio config`: print the effective configuration or check a configuration file.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "commands.h"
#include "msvio/pipeline/app_config.h"

namespace msvio::cli {

namespace {

struct ConfigArgs {
  bool dump = false;
  std::string config_file;
  std::string check_file;
};

int runConfig(const ConfigArgs& args) {
  AppConfig config;
  if (!args.dump && args.check_file.empty()) {
    std::fprintf(stderr, "msvio config: give --dump [--config FILE] or --check FILE (see --help)\n");
    return 2;
  }
  if (!args.check_file.empty()) {
    const Status s = loadAppConfig(args.check_file, config);
    if (!s.ok()) {
      std::fprintf(stderr, "msvio config: %s\n", s.message().c_str());
      return 2;
    }
    std::printf("%s: ok\n", args.check_file.c_str());
    return 0;
  }
  if (!args.config_file.empty()) {
    const Status s = loadAppConfig(args.config_file, config);
    if (!s.ok()) {
      std::fprintf(stderr, "msvio config: %s\n", s.message().c_str());
      return 2;
    }
  }
  std::cout << "# msvio effective configuration"
            << (args.config_file.empty() ? " (defaults)" : " (defaults overlaid by " + args.config_file + ")")
            << "\n\n"
            << dumpAppConfig(config);
  return 0;
}

}  // namespace

Command registerConfigCommand(CLI::App& root) {
  auto args = std::make_shared<ConfigArgs>();
  CLI::App* app = root.add_subcommand(
      "config",
      "Print the effective configuration (--dump) or validate a configuration file (--check).\n"
      "Every key carries its unit, meaning and allowed values as a comment; unknown keys, wrong\n"
      "types and out-of-range values are errors naming file, line and key (exit code 2).");
  auto* dump =
      app->add_flag("--dump", args->dump,
                    "print the effective configuration as YAML: the defaults, overlaid by --config FILE");
  app->add_option("--config", args->config_file, "YAML file overlaid on the defaults (with --dump)")
      ->type_name("FILE")
      ->needs(dump);
  auto* check =
      app->add_option("--check", args->check_file,
                      "validate FILE (types, constraints, unknown keys); prints 'FILE: ok' or the errors");
  check->type_name("FILE");
  check->excludes(dump);
  return Command{app, [args]() { return runConfig(*args); }};
}

}  // namespace msvio::cli
