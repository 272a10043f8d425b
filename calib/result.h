// Result<T, E> and Status<E>: a value or an error code, for a core built without exceptions.
// Every module defines its own `enum class Error` with a `to_string`; functions that can fail
// return Result<T, Error> (or Status<Error> when there is no value) and are [[nodiscard]].
#pragma once

#include <cassert>
#include <optional>
#include <type_traits>
#include <utility>

namespace zenith {

template <typename T, typename E>
class [[nodiscard]] Result {
  static_assert(std::is_enum_v<E>, "the error of a Result is an enum class");

 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT(google-explicit-constructor)
  Result(E error) : error_(error) {}             // NOLINT(google-explicit-constructor)

  bool ok() const { return value_.has_value(); }
  explicit operator bool() const { return ok(); }

  const T& value() const& {
    assert(ok());
    return *value_;
  }
  T& value() & {
    assert(ok());
    return *value_;
  }
  T&& value() && {
    assert(ok());
    return std::move(*value_);
  }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }

  E error() const {
    assert(!ok());
    return error_;
  }

 private:
  std::optional<T> value_;
  E error_{};
};

template <typename E>
class [[nodiscard]] Status {
  static_assert(std::is_enum_v<E>, "the error of a Status is an enum class");

 public:
  static Status success() { return Status(); }
  Status(E error) : ok_(false), error_(error) {}  // NOLINT(google-explicit-constructor)

  bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  E error() const {
    assert(!ok_);
    return error_;
  }

 private:
  Status() = default;
  bool ok_ = true;
  E error_{};
};

}  // namespace zenith
