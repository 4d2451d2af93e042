#pragma once
/// @file Parameters of the gauge prior (factors/gauge_prior.h, thesis 4.2.3).

#include "msvio/core/params.h"

namespace msvio {

/// Parameters of the gauge prior.
struct GaugePriorOptions {
  double sigma_position = 0.01;  ///< σ_x0 = σ_y0 = σ_z0 [m] (4.5)
  double sigma_yaw = 1e-4;       ///< σ_ψ0 [rad] (4.6)

  template <class V>
  void visitFields(V& v) {
    v("sigma_position", sigma_position, "[m] gauge prior standard deviation of the first position",
      Constraint::positive());
    v("sigma_yaw", sigma_yaw, "[rad] gauge prior standard deviation of the first yaw",
      Constraint::positive());
  }
};

}  // namespace msvio
