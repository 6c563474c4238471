#pragma once
/// @file
/// Errors shared by every gridwalk library.

#include <stdexcept>
#include <string>
#include <vector>

namespace gridwalk {

/// A problem with what the user supplied: a file, a parameter, a value. The message names the
/// file or field and the offending value. Command-line tools report it on one line and exit 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Collects the problems of a configuration so that one error can name every bad field.
class FieldErrors {
 public:
  /// Records `field` with its offending `value` and what was expected.
  void add(const std::string& field, const std::string& value, const std::string& expected);
  bool empty() const { return items_.empty(); }
  /// All problems joined with "; ".
  std::string message() const;
  /// Throws InputError with message() when anything was recorded; `what` prefixes it.
  void throw_if_any(const std::string& what) const;

 private:
  std::vector<std::string> items_;
};

/// Formats a double without trailing zeros ("0.5", "1e-06", "inf").
std::string format_number(double value);

}  // namespace gridwalk
