#pragma once
/// @file Parameters of the first-window bias prior (factors/bias_prior.h).

#include "msvio/core/params.h"

namespace msvio {

/// Parameters of the first-window bias prior.
struct BiasPriorOptions {
  double sigma_acc_bias = 0.2;    ///< σ_ba [m/s^2]; 0 disables the prior
  double sigma_gyro_bias = 0.05;  ///< σ_bω [rad/s]; 0 disables the prior

  template <class V>
  void visitFields(V& v) {
    v("sigma_acc_bias", sigma_acc_bias, "[m/s^2] prior std of the first accelerometer bias (0 = none)",
      Constraint::nonNegative());
    v("sigma_gyro_bias", sigma_gyro_bias, "[rad/s] prior std of the first gyroscope bias (0 = none)",
      Constraint::nonNegative());
  }
  bool enabled() const { return sigma_acc_bias > 0.0 && sigma_gyro_bias > 0.0; }
};

}  // namespace msvio
