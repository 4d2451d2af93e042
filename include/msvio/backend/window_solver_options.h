#pragma once
/// @file Parameters of the native window solver (window_solver.h).

#include <array>

#include "msvio/core/params.h"

namespace msvio {

/// Trust-region strategy of either solver (C.2).
enum class TrustRegionStrategy {
  kDogleg,              ///< Powell's dogleg
  kLevenbergMarquardt,  ///< Levenberg–Marquardt
};
constexpr std::array<EnumName<TrustRegionStrategy>, 2> enumNames(TrustRegionStrategy) {
  return {{{TrustRegionStrategy::kDogleg, "dogleg"}, {TrustRegionStrategy::kLevenbergMarquardt, "lm"}}};
}

/// Parameters of WindowSolver (defaults = Ceres' Solver::Options defaults).
struct WindowSolverOptions {
  TrustRegionStrategy trust_region = TrustRegionStrategy::kDogleg;  ///< dogleg or Levenberg–Marquardt
  int max_iterations = 8;               ///< step attempts (accepted or not), as Ceres counts them [-]
  double function_tolerance = 1e-6;     ///< stop when |Δcost| <= this · cost [-]
  double gradient_tolerance = 1e-10;    ///< stop when max |gradient| <= this [-]
  double parameter_tolerance = 1e-8;    ///< stop when |δ| <= this · (|x| + this) [-]
  double initial_radius = 1e4;          ///< initial trust-region radius [-]
  double max_radius = 1e16;             ///< [-]
  double min_relative_decrease = 1e-3;  ///< steps with a smaller actual/model ratio are rejected [-]
  double min_diagonal = 1e-6;           ///< clamp of the scaled diagonal in the damping [-]
  double max_diagonal = 1e32;           ///< [-]
  /// Wall-clock limit [s], 0 = none (a limit makes results depend on machine load).
  double max_time_s = 0.0;
};

}  // namespace msvio
