#include <gtest/gtest.h>

#include "msvio/core/params.h"

namespace msvio {
namespace {

struct InnerOptions {
  int iterations = 8;  // [-]
  std::string strategy = "dogleg";
  template <class V>
  void visitFields(V& v) {
    v("iterations", iterations, "[-] maximum iterations", Constraint::range(1, 100));
    v("strategy", strategy, "trust-region strategy", Constraint::oneOf({"dogleg", "lm"}));
  }
};

struct OuterOptions {
  double noise = 1e-3;
  double min = 0.0, max = 1.0;
  Eigen::Vector3d gravity{0, 0, -9.81};
  bool enabled = true;
  InnerOptions solver;
  template <class V>
  void visitFields(V& v) {
    v("noise", noise, "[m/s^2] noise", Constraint::positive());
    v("min", min, "[m] lower");
    v("max", max, "[m] upper");
    v("gravity", gravity, "[m/s^2] gravity");
    v("enabled", enabled, "switch");
    v.section("solver", solver, "solver options");
  }
  Status validate() const { return min < max ? Status::Ok() : Status::Error("min must be < max"); }
};

TEST(Params, DefaultsAreValid) { EXPECT_TRUE(validateOptions(OuterOptions{}).ok()); }

TEST(Params, NamesTheBadField) {
  OuterOptions o;
  o.noise = -1;
  Status s = validateOptions(o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("'noise'"), std::string::npos) << s.message();

  o = OuterOptions{};
  o.solver.strategy = "bfgs";
  s = validateOptions(o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("'solver.strategy'"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("dogleg, lm"), std::string::npos) << s.message();

  o = OuterOptions{};
  o.gravity.x() = std::nan("");
  s = validateOptions(o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("not finite"), std::string::npos) << s.message();
}

TEST(Params, CrossFieldValidate) {
  OuterOptions o;
  o.min = 2.0;
  const Status s = validateOptions(o);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "min must be < max");
}

TEST(Params, ConstraintDescribe) {
  EXPECT_EQ(Constraint::positive().describe(), "> 0");
  EXPECT_EQ(Constraint::range(1, 2).describe(), "in [1, 2]");
  EXPECT_EQ(Constraint::oneOf({"a", "b"}).describe(), "one of {a, b}");
}

}  // namespace
}  // namespace msvio
