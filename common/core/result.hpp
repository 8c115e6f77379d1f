// Error values for functions that read outside input.
//
// Library code never exits the process and never throws across a room's
// public interface for bad *input*: it returns `Result<T>` (a value or an
// `Error`) or `Status` (= Result<void>). Programmer errors (violated
// preconditions) are asserts. Messages name the input and the problem, e.g.
//   "rig.yaml: cam0.intrinsics: expected 4 values, got 3".
#pragma once

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace omnislam {

/// What went wrong, in words a user can act on: name the input (file, topic,
/// key, line, byte offset) and the problem.
struct Error {
  std::string message;

  /// Prefixes the message with where it happened ("file.yaml: " + message).
  Error& context(const std::string& where) {
    message = where + ": " + message;
    return *this;
  }
};

/// A value or an error. Minimal std::expected-like type (C++23 has one).
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}  // NOLINT(implicit)
  Result(Error error) : v_(std::move(error)) {}  // NOLINT(implicit)

  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & { assert(ok()); return std::get<0>(v_); }
  const T& value() const& { assert(ok()); return std::get<0>(v_); }
  T&& value() && { assert(ok()); return std::get<0>(std::move(v_)); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

  const Error& error() const { assert(!ok()); return std::get<1>(v_); }
  Error& error() { assert(!ok()); return std::get<1>(v_); }
  /// The error message, or "" when ok (handy in test output).
  std::string message() const { return ok() ? std::string() : error().message; }

 private:
  std::variant<T, Error> v_;
};

template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT(implicit)

  bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  const Error& error() const { assert(!ok_); return error_; }
  Error& error() { assert(!ok_); return error_; }
  std::string message() const { return ok_ ? std::string() : error_.message; }

 private:
  Error error_;
  bool ok_ = true;
};

using Status = Result<void>;

inline Status ok_status() { return {}; }

/// Convenience: `return fail("cam0: width must be > 0");`
inline Error fail(std::string message) { return Error{std::move(message)}; }

}  // namespace omnislam
