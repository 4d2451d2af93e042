#pragma once
/// @file Parameters of marginalization (marginalization.h, thesis 3.6).

#include "msvio/core/params.h"

namespace msvio {

/// Parameters of marginalization.
struct MarginalizationOptions {
  /// ε of (3.207)-(3.208): eigenvalues of Ã (and of H_mm) at or below it are treated as zero.
  double eigenvalue_threshold = 1e-8;

  template <class V>
  void visitFields(V& v) {
    v("eigenvalue_threshold", eigenvalue_threshold, "[-] eigenvalues <= this are dropped (thesis 3.207)",
      Constraint::positive());
  }
};

}  // namespace msvio
