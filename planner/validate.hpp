// Helpers for the validate() functions of the options structs: each returns
// a Status naming the field, its value and the violated constraint.
#pragma once

#include <cmath>

#include "aimppi/status.hpp"

namespace aimppi::detail {

inline Status check_range(const char* field, double value, double lo, double hi) {
  if (!std::isfinite(value) || value < lo || value > hi) {
    return Status::format(StatusCode::kInvalidOption, "%s = %g: must be finite and in [%g, %g]",
                          field, value, lo, hi);
  }
  return Status::ok();
}

inline Status check_range(const char* field, int value, int lo, int hi) {
  if (value < lo || value > hi) {
    return Status::format(StatusCode::kInvalidOption, "%s = %d: must be in [%d, %d]", field, value,
                          lo, hi);
  }
  return Status::ok();
}

inline Status check_nonnegative(const char* field, double value) {
  if (!std::isfinite(value) || value < 0.0) {
    return Status::format(StatusCode::kInvalidOption, "%s = %g: must be finite and >= 0", field,
                          value);
  }
  return Status::ok();
}

}  // namespace aimppi::detail
