// The shipped configuration files: config/default.yaml is the dump of AppConfig's defaults and
// every preset in config/ loads and validates.
#include "msvio/pipeline/app_config.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "io_test_util.h"
#include "msvio/io/config.h"

namespace msvio {
namespace {

const std::string kConfigDir = std::string(MSVIO_SOURCE_DIR) + "/config";

TEST(AppConfig, DefaultYamlLoadsAndValidates) {
  AppConfig config;
  const Status s = loadOptionsFile(kConfigDir + "/default.yaml", config);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(dumpOptions(config), dumpOptions(AppConfig{}));
  EXPECT_TRUE(validateOptions(config).ok());
}

TEST(AppConfig, DefaultYamlIsTheDumpOfTheDefaults) {
  const std::string expected = "# msvio effective configuration (defaults)\n\n" + dumpOptions(AppConfig{});
  EXPECT_EQ(testing_io::readFile(kConfigDir + "/default.yaml"), expected)
      << "config/default.yaml is out of date: regenerate it with\n"
         "  build/bin/msvio config --dump > config/default.yaml";
}

TEST(AppConfig, EveryPresetLoads) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(kConfigDir)) {
    if (e.path().extension() != ".yaml") continue;
    AppConfig config;
    const Status s = loadOptionsFile(e.path().string(), config);
    EXPECT_TRUE(s.ok()) << s.message();
    ++n;
  }
  EXPECT_GE(n, 1);
}

TEST(AppConfig, TypoInASectionIsReported) {
  AppConfig config;
  const Status s = loadOptions(YAML::Load("dataset:\n  imu_gap_factr: 4\n"), config, "user.yaml");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(),
            "user.yaml:2: unknown key 'dataset.imu_gap_factr' (did you mean 'dataset.imu_gap_factor'?)");
  const Status t = loadOptions(YAML::Load("datset:\n  use_imu: false\n"), config, "user.yaml");
  ASSERT_FALSE(t.ok());
  EXPECT_TRUE(testing_io::contains(t.message(), "unknown key 'datset' (did you mean 'dataset'?)"))
      << t.message();
}

}  // namespace
}  // namespace msvio
