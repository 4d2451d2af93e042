#include "demo_scenario.h"

#include <filesystem>
#include <fstream>

#include "demo_scenario_text.h"  // generated: kDemoScenarioYaml, kDemoScenarioName

namespace msvio::cli {

const char* embeddedDemoScenarioYaml() { return kDemoScenarioYaml; }
const char* embeddedDemoScenarioSource() { return kDemoScenarioName; }

Result<sim::Scenario> loadDemoScenario(const std::string& path, const std::string& dir) {
  if (!path.empty()) return sim::loadScenario(path);
  // The scenario loader reads files; the embedded text becomes one in the output folder. The
  // default scenario references no texture, mask or trajectory file, so nothing else is needed.
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Status::Errorf("cannot create '{}': {}", dir, ec.message());
  const std::string file = (std::filesystem::path(dir) / "scenario.yaml").string();
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out << kDemoScenarioYaml;
    out.close();
    if (!out) return Status::Errorf("cannot write '{}'", file);
  }
  auto sc = sim::loadScenario(file);
  if (!sc.ok()) return sc.status().withContext(std::string("embedded ") + kDemoScenarioName);
  return sc;
}

}  // namespace msvio::cli
