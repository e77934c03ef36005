// Status values returned by every fallible call of the aimppi API.
//
// A Status carries a code and a short message that names the offending field
// or input and the violated constraint. The message lives in a fixed inline
// buffer so that creating, copying or returning a Status never allocates: a
// planning cycle that fails still allocates nothing.
//
// Thread-safety: a Status is a plain value; distinct objects may be used from
// distinct threads.
#pragma once

#include <cstddef>
#include <cstdio>
#include <string_view>

namespace aimppi {

enum class StatusCode {
  kOk = 0,
  kInvalidOption,   // an options struct violates a documented constraint
  kInvalidInput,    // NaN/infinite values, inconsistent sizes, missing data
  kEmptyInput,      // a required sequence (route, history, map) is empty
  kOversizedInput,  // more agents/points than the capacity sized at setup
  kModelError,      // a weight file is missing, truncated or mismatched
  kIoError,         // a file could not be read or written
  kBudgetExceeded,  // the cycle exceeded its time budget and degraded
  kInternal,        // a bug: please report it
  kBusy,            // the object is in use by another thread (Planner::plan, reset)
};

// Name of a code, e.g. "invalid_option".
std::string_view to_string(StatusCode code);

class Status {
 public:
  static constexpr std::size_t kMaxMessage = 191;

  Status() = default;
  Status(StatusCode code, std::string_view message) : code_(code) { set_message(message); }

  // printf-style constructor for messages naming a value, e.g.
  // Status::format(StatusCode::kInvalidOption, "mppi.samples = %d: must be >= 1", n).
  template <typename... Args>
  static Status format(StatusCode code, const char* fmt, Args... args) {
    Status s;
    s.code_ = code;
    if constexpr (sizeof...(Args) == 0) {
      s.set_message(fmt);
    } else {
      std::snprintf(s.message_, sizeof(s.message_), fmt, args...);
    }
    return s;
  }

  static Status ok() { return Status(); }

  bool is_ok() const { return code_ == StatusCode::kOk; }
  explicit operator bool() const { return is_ok(); }
  StatusCode code() const { return code_; }
  std::string_view message() const { return std::string_view(message_); }

 private:
  void set_message(std::string_view m) {
    const std::size_t n = m.size() < kMaxMessage ? m.size() : kMaxMessage;
    for (std::size_t i = 0; i < n; ++i) message_[i] = m[i];
    message_[n] = '\0';
  }

  StatusCode code_ = StatusCode::kOk;
  char message_[kMaxMessage + 1] = {};
};

}  // namespace aimppi
