#pragma once
/// @file Where a published state comes from (thesis 4.4, Fig. 4.6).

#include <array>

#include "msvio/core/params.h"

namespace msvio {

/// The sliding window (the primary estimator) or the auxiliary UKF (4.3).
enum class OdometrySource { kWindow, kAux };
constexpr std::array<EnumName<OdometrySource>, 2> enumNames(OdometrySource) {
  return {{{OdometrySource::kWindow, "primary"}, {OdometrySource::kAux, "aux"}}};
}

}  // namespace msvio
