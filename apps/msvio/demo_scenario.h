#pragma once
/// @file The default scenario of `msvio demo`: scenarios/euroc_room.yaml, embedded in the
/// binary at build time, so the demo runs from any working directory and after installation.

#include <string>

#include "msvio/core/status.h"
#include "msvio/sim/scenario.h"

namespace msvio::cli {

/// The embedded scenario's YAML text and the repository path it was generated from.
const char* embeddedDemoScenarioYaml();
const char* embeddedDemoScenarioSource();

/// `path` non-empty: loads that scenario file (relative to the working directory). Empty: writes
/// the embedded scenario to `dir`/scenario.yaml (so the demo's output records what it ran) and
/// loads it from there. Errors: the folder cannot be written, or the scenario does not parse.
Result<sim::Scenario> loadDemoScenario(const std::string& path, const std::string& dir);

}  // namespace msvio::cli
