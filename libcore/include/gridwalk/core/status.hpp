#pragma once
/// @file
/// The result of a per-frame operation: per-frame code paths return a Status, they do not throw.

#include <string>
#include <utility>

namespace gridwalk {

/// Success, or a failure with a message that names the input and the offending value.
class [[nodiscard]] Status {
 public:
  static Status ok() { return Status(); }
  static Status error(std::string message) { return Status(std::move(message)); }

  bool is_ok() const { return !failed_; }
  explicit operator bool() const { return !failed_; }
  const std::string& message() const { return message_; }

 private:
  Status() = default;
  explicit Status(std::string message) : failed_(true), message_(std::move(message)) {}
  bool failed_ = false;
  std::string message_;
};

}  // namespace gridwalk
