// Status and Result<T>: the error type of the estimation API. A failed call
// leaves the estimator unchanged and says which field was wrong.
#ifndef DYNOJEPP_ESTIMATION_STATUS_H_
#define DYNOJEPP_ESTIMATION_STATUS_H_

#include <optional>
#include <string>
#include <utility>

namespace dynojepp {

class [[nodiscard]] Status {
 public:
  Status() = default;  // OK
  static Status Ok() { return Status(); }
  static Status Error(std::string message) {
    Status s;
    s.ok_ = false;
    s.message_ = std::move(message);
    return s;
  }
  bool ok() const { return ok_; }
  const std::string& message() const { return message_; }

 private:
  bool ok_ = true;
  std::string message_;
};

template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT: implicit on purpose
  Result(Status status) : status_(std::move(status)) {}  // NOLINT
  bool ok() const { return status_.ok() && value_.has_value(); }
  const Status& status() const { return status_; }
  const std::string& message() const { return status_.message(); }
  // Requires ok().
  const T& value() const { return *value_; }
  const T& operator*() const { return *value_; }
  const T* operator->() const { return &*value_; }

 private:
  Status status_;
  std::optional<T> value_;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_ESTIMATION_STATUS_H_
