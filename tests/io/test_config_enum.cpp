// Enum Options fields (core/params.h, EnumName): read and written as their names, constrained
// to them, with errors that name the file, line, key and the allowed values.
#include <gtest/gtest.h>

#include <array>

#include "io_test_util.h"
#include "msvio/io/config.h"

namespace msvio {
namespace {

using testing_io::contains;

enum class Strategy { kDogleg, kLevenbergMarquardt, kSteepest };
constexpr std::array<EnumName<Strategy>, 3> enumNames(Strategy) {
  return {
      {{Strategy::kDogleg, "dogleg"}, {Strategy::kLevenbergMarquardt, "lm"}, {Strategy::kSteepest, "sd"}}};
}

struct EnumOptions {
  Strategy strategy = Strategy::kDogleg;
  int iterations = 3;
  template <class V>
  void visitFields(V& v) {
    v("strategy", strategy, "trust-region strategy");
    v("iterations", iterations, "[-] iterations");
  }
};

struct Outer {
  EnumOptions solver;
  template <class V>
  void visitFields(V& v) {
    v.section("solver", solver, "solver options");
  }
};

TEST(ConfigEnum, NamesAndValuesConvertBothWays) {
  EXPECT_STREQ(enumName(Strategy::kLevenbergMarquardt), "lm");
  EXPECT_EQ(enumName(static_cast<Strategy>(7)), nullptr);
  Strategy s = Strategy::kDogleg;
  EXPECT_TRUE(parseEnum("sd", s));
  EXPECT_EQ(s, Strategy::kSteepest);
  EXPECT_FALSE(parseEnum("bfgs", s));
  EXPECT_EQ(s, Strategy::kSteepest);  // unchanged
  EXPECT_EQ(enumConstraint<Strategy>().describe(), "one of {dogleg, lm, sd}");
}

TEST(ConfigEnum, LoadsTheNameAndRejectsOthersListingTheAllowedValues) {
  Outer o;
  ASSERT_TRUE(loadOptions(YAML::Load("solver:\n  strategy: lm\n"), o, "a.yaml").ok());
  EXPECT_EQ(o.solver.strategy, Strategy::kLevenbergMarquardt);

  Status s = loadOptions(YAML::Load("solver:\n  iterations: 4\n  strategy: bfgs\n"), o, "b.yaml");
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(
      contains(s.message(), "b.yaml:3: key 'solver.strategy': value 'bfgs' must be one of {dogleg, lm, sd}"))
      << s.message();
  EXPECT_EQ(o.solver.strategy, Strategy::kLevenbergMarquardt);  // unchanged on error
  EXPECT_EQ(o.solver.iterations, 3);

  s = loadOptions(YAML::Load("solver:\n  strategy: [lm]\n"), o, "c.yaml");
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(contains(s.message(), "c.yaml:2: key 'solver.strategy': expected a string")) << s.message();
}

TEST(ConfigEnum, DumpWritesTheNameWithTheAllowedValuesAndRoundTrips) {
  Outer o;
  o.solver.strategy = Strategy::kSteepest;
  const std::string text = dumpOptions(o);
  EXPECT_TRUE(contains(text, "  # trust-region strategy (one of {dogleg, lm, sd})\n  strategy: \"sd\"\n"))
      << text;
  Outer back;
  ASSERT_TRUE(loadOptions(YAML::Load(text), back, "dump").ok());
  EXPECT_EQ(back.solver.strategy, Strategy::kSteepest);
  EXPECT_EQ(dumpOptions(back), text);
}

TEST(ConfigEnum, ValidationRejectsAValueWithoutAName) {
  Outer o;
  EXPECT_TRUE(validateOptions(o).ok());
  o.solver.strategy = static_cast<Strategy>(7);
  const Status s = validateOptions(o);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(contains(s.message(), "parameter 'solver.strategy': value 7 is not one of {dogleg, lm, sd}"))
      << s.message();
}

}  // namespace
}  // namespace msvio
