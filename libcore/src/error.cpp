#include "gridwalk/core/error.hpp"

#include <sstream>

namespace gridwalk {

void FieldErrors::add(const std::string& field, const std::string& value,
                      const std::string& expected) {
  items_.push_back(field + " = " + value + " (expected " + expected + ")");
}

std::string FieldErrors::message() const {
  std::string out;
  for (size_t i = 0; i < items_.size(); ++i) {
    if (i > 0) out += "; ";
    out += items_[i];
  }
  return out;
}

void FieldErrors::throw_if_any(const std::string& what) const {
  if (!items_.empty()) throw InputError(what + ": " + message());
}

std::string format_number(double value) {
  std::ostringstream s;
  s.precision(10);
  s << value;
  return s.str();
}

}  // namespace gridwalk
