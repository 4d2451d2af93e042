#include "msvio/core/params.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace msvio {

std::string Constraint::checkNumber(double x) const {
  if (!std::isfinite(x)) return fmt::format("value {} is not finite", x);
  switch (kind) {
    case Kind::kPositive:
      return x > 0.0 ? "" : fmt::format("value {} must be > 0", x);
    case Kind::kNonNegative:
      return x >= 0.0 ? "" : fmt::format("value {} must be >= 0", x);
    case Kind::kRange:
      return (x >= lo && x <= hi) ? "" : fmt::format("value {} must be in [{}, {}]", x, lo, hi);
    default:
      return "";
  }
}

std::string Constraint::checkString(const std::string& s) const {
  if (kind != Kind::kOneOf) return "";
  for (const auto& c : choices) {
    if (c == s) return "";
  }
  return fmt::format("value '{}' must be one of {{{}}}", s, fmt::join(choices, ", "));
}

std::string Constraint::describe() const {
  switch (kind) {
    case Kind::kPositive:
      return "> 0";
    case Kind::kNonNegative:
      return ">= 0";
    case Kind::kRange:
      return fmt::format("in [{}, {}]", lo, hi);
    case Kind::kOneOf:
      return fmt::format("one of {{{}}}", fmt::join(choices, ", "));
    default:
      return "";
  }
}

}  // namespace msvio
