// Reading a spec message into an options struct, with every value checked against its range,
// and writing it back, from one list of fields per message (so the two cannot drift apart).
// Header only; used by the evaluation and project spec conversions.
#pragma once

#include <limits>
#include <string>
#include <type_traits>
#include <utility>

#include <fmt/format.h>

#include "common/status/status.h"

namespace ero::spec {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

// One message's fields, read from a spec (checked against their ranges) or written into one.
// The same list of fields serves both directions, so they cannot drift apart.
template <typename P>
struct Io {
  const P* in = nullptr;  // reading when set
  P* out = nullptr;       // writing when set
  std::string path;       // "evaluation.physics"; empty for the spec's top level
  Status* status = nullptr;

  template <typename T, typename V>
  void Field(const char* name, bool (P::*has)() const, V (P::*get)() const,
             void (P::*set)(V), T& value, double lo, double hi) const {
    if (out) {
      (out->*set)(static_cast<V>(value));
      return;
    }
    if (!(in->*has)()) return;
    const V v = (in->*get)();
    if constexpr (std::is_same_v<V, bool>) {
      value = v;
    } else if (lo == -kInf && hi == kInf) {
      // Checked later, where its range is known (ValidateEvaluationOptions...): a NaN passes to
      // be named there with the right range, an integer too large for the field is kept at the
      // field's largest rather than wrapped, so the message shows a value near the given one.
      if constexpr (std::is_integral_v<T>) {
        const long double wide = static_cast<long double>(v);
        value = wide > static_cast<long double>(std::numeric_limits<T>::max())
                    ? std::numeric_limits<T>::max()
                    : wide < static_cast<long double>(std::numeric_limits<T>::min())
                          ? std::numeric_limits<T>::min()
                          : static_cast<T>(v);
      } else {
        value = static_cast<T>(v);
      }
    } else {
      if (!(static_cast<double>(v) >= lo && static_cast<double>(v) <= hi)) {
        const std::string where = path.empty() ? std::string(name) : path + "." + name;
        // Integers in full ("1000000", not "1e+06").
        if constexpr (std::is_integral_v<V>) {
          Fail(fmt::format("{}: must be in [{:.0f}, {:.0f}], got {}", where, lo, hi, v));
        } else {
          Fail(fmt::format("{}: must be in [{:g}, {:g}], got {:g}", where, lo, hi,
                           static_cast<double>(v)));
        }
        return;
      }
      value = static_cast<T>(v);
    }
  }
  void Fail(std::string message) const {
    if (status->ok()) *status = InvalidArgumentError(std::move(message));
  }
};

#define ERO_FIELD(field, target, lo, hi) \
  io.Field(#field, &P::has_##field, &P::field, &P::set_##field, target, lo, hi)
// A field whose ranges another validator owns (ValidateEvaluationOptions): read as any number.
#define ERO_ANY(field, target) \
  io.Field(#field, &P::has_##field, &P::field, &P::set_##field, target, -::ero::spec::kInf, \
           ::ero::spec::kInf)
#define ERO_FLAG(field, target) \
  io.Field(#field, &P::has_##field, &P::field, &P::set_##field, target, 0, 1)

template <typename P>
Io<P> Reading(const P& in, std::string path, Status* status) {
  return Io<P>{&in, nullptr, std::move(path), status};
}
template <typename P>
Io<P> Writing(P* out, std::string path, Status* status) {
  return Io<P>{nullptr, out, std::move(path), status};
}

}  // namespace ero::spec
