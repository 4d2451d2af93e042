#pragma once
/// @file Per-module parameter structs, listed once.
///
/// Every module's Options struct lists its fields exactly once in a member template
///
///   template <class V> void visitFields(V& v) {
///     v("acc_noise_density", acc_noise_density, "[m/s^2/sqrt(Hz)] accelerometer white noise",
///       Constraint::positive());
///     v.section("solver", solver, "trust-region solver");   // nested Options struct
///   }
///
/// and that one list drives validation (validateOptions below), YAML load and dump
/// (io/config.h), and printing. Cross-field checks go in an optional
/// `Status validate() const` member, which validateOptions calls after the field checks.
/// Supported field types: bool, integral types, double, std::string, fixed-size Eigen
/// matrices/vectors, std::vector<double>, std::vector<std::string>, nested Options structs, and
/// enums that declare their names (see EnumName below): such a field reads and writes the name as
/// a string and is implicitly constrained to its names, e.g. "one of {dogleg, lm}".

#include <array>
#include <cmath>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "msvio/core/status.h"

namespace msvio {

/// A constraint on a scalar field (applied elementwise to vectors and matrices).
struct Constraint {
  enum class Kind { kNone, kPositive, kNonNegative, kRange, kOneOf };
  Kind kind = Kind::kNone;
  double lo = 0.0;
  double hi = 0.0;
  std::vector<std::string> choices;

  static Constraint none() { return {}; }
  static Constraint positive() { return {Kind::kPositive, 0, 0, {}}; }
  static Constraint nonNegative() { return {Kind::kNonNegative, 0, 0, {}}; }
  /// Inclusive range [lo, hi].
  static Constraint range(double lo, double hi) { return {Kind::kRange, lo, hi, {}}; }
  static Constraint oneOf(std::vector<std::string> c) { return {Kind::kOneOf, 0, 0, std::move(c)}; }

  /// Empty when `x` satisfies the constraint, else why not.
  std::string checkNumber(double x) const;
  std::string checkString(const std::string& s) const;
  /// Human-readable form, e.g. "> 0" or "one of {dogleg, lm}".
  std::string describe() const;
};

/// One value of an enum Options field and its configuration name. An enum becomes a field type
/// by declaring, in its namespace, a function found by argument-dependent lookup that lists every
/// value once:
///
///   enum class TrustRegion { kDogleg, kLevenbergMarquardt };
///   constexpr std::array<EnumName<TrustRegion>, 2> enumNames(TrustRegion) {
///     return {{{TrustRegion::kDogleg, "dogleg"}, {TrustRegion::kLevenbergMarquardt, "lm"}}};
///   }
template <typename E>
struct EnumName {
  E value;
  const char* name;
};

namespace detail {
template <typename E, typename = void>
struct HasEnumNames : std::false_type {};
template <typename E>
struct HasEnumNames<E, std::void_t<decltype(enumNames(std::declval<E>()))>> : std::is_enum<E> {};
}  // namespace detail

/// The configuration name of `value` (nullptr when it is not a listed value).
template <typename E>
const char* enumName(E value) {
  for (const auto& e : enumNames(E{})) {
    if (e.value == value) return e.name;
  }
  return nullptr;
}

/// The value named `name`; false (and `out` unchanged) when no value has that name.
template <typename E>
bool parseEnum(const std::string& name, E& out) {
  for (const auto& e : enumNames(E{})) {
    if (name == e.name) {
      out = e.value;
      return true;
    }
  }
  return false;
}

/// "one of {names}" for an enum field: its constraint in messages and dumps.
template <typename E>
Constraint enumConstraint() {
  std::vector<std::string> names;
  for (const auto& e : enumNames(E{})) names.emplace_back(e.name);
  return Constraint::oneOf(std::move(names));
}

namespace detail {
template <typename T, typename = void>
struct HasVisitFields : std::false_type {};
struct NullVisitor {
  template <typename F>
  void operator()(const char*, F&, const char*, const Constraint& = {}) {}
  template <typename S>
  void section(const char*, S&, const char*) {}
};
template <typename T>
struct HasVisitFields<T, std::void_t<decltype(std::declval<T&>().visitFields(std::declval<NullVisitor&>()))>>
    : std::true_type {};

template <typename T, typename = void>
struct HasValidate : std::false_type {};
template <typename T>
struct HasValidate<T, std::void_t<decltype(std::declval<const T&>().validate())>> : std::true_type {};

template <typename T>
struct IsEigenMatrix : std::is_base_of<Eigen::MatrixBase<T>, T> {};
}  // namespace detail

/// Visitor that checks every field against its constraint and that numbers are finite.
class ValidateVisitor {
 public:
  template <typename F>
  void operator()(const char* name, F& value, const char* /*doc*/, const Constraint& c = {}) {
    if (!status_.ok()) return;
    std::string why;
    if constexpr (std::is_same_v<F, bool>) {
      (void)value;
    } else if constexpr (std::is_arithmetic_v<F>) {
      why = c.checkNumber(static_cast<double>(value));
    } else if constexpr (std::is_same_v<F, std::string>) {
      why = c.checkString(value);
    } else if constexpr (detail::HasEnumNames<F>::value) {
      if (enumName(value) == nullptr) {
        why = fmt::format("value {} is not {}", static_cast<long long>(value), enumConstraint<F>().describe());
      }
    } else if constexpr (std::is_same_v<F, std::vector<double>>) {
      for (double x : value) {
        if (why.empty()) why = c.checkNumber(x);
      }
    } else if constexpr (std::is_same_v<F, std::vector<std::string>>) {
      for (const auto& s : value) {
        if (why.empty()) why = c.checkString(s);
      }
    } else if constexpr (detail::IsEigenMatrix<F>::value) {
      for (Eigen::Index i = 0; i < value.size(); ++i) {
        if (why.empty()) why = c.checkNumber(static_cast<double>(value.data()[i]));
      }
    } else {
      static_assert(sizeof(F) == 0, "unsupported Options field type");
    }
    if (!why.empty()) status_ = Status::Errorf("parameter '{}{}': {}", prefix_, name, why);
  }

  template <typename S>
  void section(const char* name, S& sub, const char* /*doc*/) {
    if (!status_.ok()) return;
    const std::string saved = prefix_;
    prefix_ += std::string(name) + ".";
    sub.visitFields(*this);
    if (status_.ok()) {
      if constexpr (detail::HasValidate<S>::value) {
        status_ = sub.validate().withContext("parameter section '" + prefix_.substr(0, prefix_.size() - 1) + "'");
      }
    }
    prefix_ = saved;
  }

  const Status& status() const { return status_; }

 private:
  std::string prefix_;
  Status status_;
};

/// Checks every field constraint, then the struct's own validate() if it has one.
/// The message names the offending field, e.g. "parameter 'imu.acc_noise_density': must be > 0".
template <typename Options>
Status validateOptions(const Options& options) {
  static_assert(detail::HasVisitFields<Options>::value, "Options must define visitFields()");
  ValidateVisitor v;
  // visitFields is non-const so that the same list serves loading; validation only reads.
  const_cast<Options&>(options).visitFields(v);
  if (!v.status().ok()) return v.status();
  if constexpr (detail::HasValidate<Options>::value) return options.validate();
  return Status::Ok();
}

}  // namespace msvio
