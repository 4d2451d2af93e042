// msvio: multi-sensor visual-inertial odometry — command-line entry point.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "commands.h"

namespace msvio::cli {

const std::vector<Registrar>& registrars() {
  static const std::vector<Registrar> kRegistrars = {
      // Subcommands, in --help order.
      &registerDemoCommand,
      &registerRunCommand,
      &registerConfigCommand,
      &registerEvalCommand,
      &registerSimCommand,
  };
  return kRegistrars;
}

}  // namespace msvio::cli

int main(int argc, char** argv) {
  CLI::App root{"msvio — multi-sensor visual-inertial odometry.\n"
                "Run `msvio <command> --help` for the options of each command."};
  root.set_version_flag("--version", "msvio 0.1.0");
  root.require_subcommand(1);
  std::string log_level = "info";
  root.add_option("--log-level", log_level, "trace, debug, info, warn, error, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();

  std::vector<msvio::cli::Command> commands;
  for (auto reg : msvio::cli::registrars()) commands.push_back(reg(root));

  try {
    root.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help / --version exit 0; every usage error (unknown option, missing or non-existent
    // file, value out of range) is bad input: 2, the code each command documents, instead of
    // CLI11's own codes (105 for a failed check, 106 for a missing option, ...).
    return root.exit(e) == 0 ? 0 : 2;
  }
  spdlog::set_level(spdlog::level::from_str(log_level));
  try {
    for (const auto& c : commands) {
      if (!c.app->parsed()) continue;
      const int rc = c.run();
      // A report or table on stdout is an output too: `msvio ... > /dev/full` is a failure.
      if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
        std::fprintf(stderr, "msvio: error: writing to standard output failed\n");
        return rc == 0 ? 1 : rc;
      }
      return rc;
    }
  } catch (const std::exception& e) {
    // Library code reports bad input through Status; this is the last line of defence.
    std::fprintf(stderr, "msvio: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
