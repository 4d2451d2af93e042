// OdometryStateMachine (odom/odometry_fsm.h, thesis 4.4.1, Table 4.1, Figs. 4.7-4.8): every
// transition on scripted inputs, its actions and its event.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "msvio/odom/odometry_fsm.h"

namespace msvio {
namespace {

constexpr Timestamp kMs = 1'000'000;

struct Script {
  OdometryFsmOptions o;
  OdometryStateMachine fsm{o};
  std::vector<std::string> events;
  FsmInput in;
  Script() {
    fsm.setEventSink([this](Timestamp, const std::string& e) { events.push_back(e); });
    in.range_m = 0.06;
    in.aux_running = true;
  }
  /// Steps every 10 ms for `ms`; returns the actions OR-ed together.
  FsmActions run(int ms) {
    FsmActions all;
    for (int k = 0; k < ms / 10; ++k) {
      in.t_ns += 10 * kMs;
      const FsmActions a = fsm.step(in);
      all.restart_primary |= a.restart_primary;
      all.start_aux |= a.start_aux;
      all.stop_aux |= a.stop_aux;
      all.changed |= a.changed;
      in.primary_failed = false;
    }
    return all;
  }
  static SourceAgreement agree(double dv, double droll = 0.0, double dpitch = 0.0) { return {dv, droll, dpitch}; }
};

TEST(OdometryFsm, StartsAtRestOnTheAuxiliaryClamped) {
  Script s;
  EXPECT_EQ(s.fsm.state(), OdometryState::kRest);
  EXPECT_EQ(s.fsm.activeSource(), OdometrySource::kAux);
  EXPECT_TRUE(s.fsm.auxClamped());
  EXPECT_FALSE(s.fsm.primaryEnabled());
  EXPECT_FALSE(s.run(2000).changed);  // on the ground, still
  // Vibration below the thresholds does not take off.
  s.in.gyro_norm_rad_s = 0.5;
  EXPECT_FALSE(s.run(500).changed);
}

TEST(OdometryFsm, TakeoffByRangeOrByAngularRate) {
  for (int by_rate = 0; by_rate < 2; ++by_rate) {
    Script s;
    if (by_rate) {
      s.in.gyro_norm_rad_s = 0.7;
    } else {
      s.in.range_m = 0.3;
    }
    const FsmActions a = s.run(10);
    EXPECT_TRUE(a.changed);
    EXPECT_EQ(s.fsm.state(), OdometryState::kNonIdeal);
    EXPECT_EQ(s.fsm.activeSource(), OdometrySource::kAux);
    EXPECT_FALSE(s.fsm.auxClamped());
    EXPECT_TRUE(s.fsm.primaryEnabled());
    EXPECT_TRUE(s.fsm.auxEnabled());
    ASSERT_EQ(s.events.size(), 1u);
    EXPECT_NE(s.events[0].find(by_rate ? "angular rate" : "range 0.300 m"), std::string::npos) << s.events[0];
    EXPECT_NE(s.events[0].find("rest -> non-ideal"), std::string::npos);
  }
}

TEST(OdometryFsm, NominalOnlyWhenThePrimaryAgreesWithTheAuxiliary) {
  Script s;
  s.in.range_m = 1.0;
  s.run(10);
  s.in.primary_tracking = true;
  // Velocity, roll and pitch each block the switch on their own.
  for (const SourceAgreement& g : {Script::agree(0.2), Script::agree(0.0, 0.05), Script::agree(0.0, 0.0, 0.05)}) {
    s.in.agreement = g;
    EXPECT_FALSE(s.run(500).changed);
  }
  s.in.agreement = Script::agree(0.05, 0.01, 0.01);
  const FsmActions a = s.run(10);
  EXPECT_TRUE(a.stop_aux);
  EXPECT_EQ(s.fsm.state(), OdometryState::kNominal);
  EXPECT_EQ(s.fsm.activeSource(), OdometrySource::kWindow);
  EXPECT_FALSE(s.fsm.auxEnabled());
  EXPECT_NE(s.events.back().find("the primary is safe"), std::string::npos);
}

TEST(OdometryFsm, ReinitializesThePrimaryAfterTheTimeout) {
  Script s;
  s.in.range_m = 1.0;
  s.run(10);
  s.in.primary_tracking = true;
  s.in.agreement = Script::agree(0.5);  // a wrong initialization (Fig. 4.8, point A)
  EXPECT_FALSE(s.run(2990).restart_primary);
  FsmActions a = s.run(30);
  EXPECT_TRUE(a.restart_primary);
  EXPECT_FALSE(a.changed);
  EXPECT_EQ(s.fsm.state(), OdometryState::kNonIdeal);
  EXPECT_NE(s.events.back().find("re-initializing"), std::string::npos);
  // The primary is uninitialized for a while, then comes back right (point C).
  s.in.primary_tracking = false;
  s.in.agreement.reset();
  EXPECT_FALSE(s.run(1000).changed);
  s.in.primary_tracking = true;
  s.in.agreement = Script::agree(0.02);
  a = s.run(10);
  EXPECT_EQ(s.fsm.state(), OdometryState::kNominal);
}

TEST(OdometryFsm, LandsBeforeThePrimaryIsReady) {
  Script s;
  s.in.range_m = 0.5;
  s.run(10);
  s.in.range_m = 0.1;
  s.in.gyro_norm_rad_s = 0.3;  // still moving: no rest
  EXPECT_FALSE(s.run(1000).changed);
  s.in.gyro_norm_rad_s = 0.02;
  EXPECT_FALSE(s.run(490).changed);  // dwell
  const FsmActions a = s.run(20);
  EXPECT_TRUE(a.restart_primary);
  EXPECT_EQ(s.fsm.state(), OdometryState::kRest);
  EXPECT_TRUE(s.fsm.auxClamped());
}

TEST(OdometryFsm, LandingFromNominalGoesThroughPreRest) {
  Script s;
  s.in.range_m = 1.0;
  s.run(10);
  s.in.primary_tracking = true;
  s.in.agreement = Script::agree(0.0);
  s.run(10);
  ASSERT_EQ(s.fsm.state(), OdometryState::kNominal);
  s.in.aux_running = false;  // stopped in nominal
  s.in.range_m = 0.15;
  FsmActions a = s.run(10);
  EXPECT_TRUE(a.start_aux);
  EXPECT_EQ(s.fsm.state(), OdometryState::kPreRest);
  EXPECT_EQ(s.fsm.activeSource(), OdometrySource::kWindow);
  EXPECT_FALSE(s.run(100).changed);  // waiting for the auxiliary UKF
  s.in.aux_running = true;
  a = s.run(10);
  EXPECT_TRUE(a.restart_primary);  // stopped at rest: no Fig. 4.9 divergence
  EXPECT_EQ(s.fsm.state(), OdometryState::kRest);
  EXPECT_EQ(s.fsm.activeSource(), OdometrySource::kAux);
}

TEST(OdometryFsm, AFailureInFlightGoesThroughPreNonIdeal) {
  Script s;
  s.in.range_m = 1.0;
  s.run(10);
  s.in.primary_tracking = true;
  s.in.agreement = Script::agree(0.0);
  s.run(10);
  ASSERT_EQ(s.fsm.state(), OdometryState::kNominal);
  s.in.aux_running = false;
  s.in.primary_failed = true;
  s.in.primary_tracking = false;
  FsmActions a = s.run(10);
  EXPECT_TRUE(a.start_aux);
  EXPECT_EQ(s.fsm.state(), OdometryState::kPreNonIdeal);
  EXPECT_EQ(s.fsm.activeSource(), OdometrySource::kWindow);  // the primary's dead reckoning
  s.in.aux_running = true;
  s.run(10);
  EXPECT_EQ(s.fsm.state(), OdometryState::kNonIdeal);
  EXPECT_EQ(s.fsm.activeSource(), OdometrySource::kAux);
  EXPECT_EQ(s.fsm.transitions(), 4);
  // Every transition was an event.
  EXPECT_EQ(s.events.size(), 4u);
}

TEST(OdometryFsm, OptionsValidateAndNameTheStates) {
  OdometryFsmOptions o;
  EXPECT_TRUE(validateOptions(o).ok());
  o.max_tilt_diff_rad = -1.0;
  EXPECT_FALSE(validateOptions(o).ok());
  EXPECT_STREQ(toString(OdometryState::kPreNonIdeal), "pre-nonideal");
  EXPECT_STREQ(enumName(OdometrySource::kAux), "aux");
}

}  // namespace
}  // namespace msvio
