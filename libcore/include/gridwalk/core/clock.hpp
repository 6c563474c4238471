#pragma once
/// @file
/// Wall time for the measurements the summaries report.

#include <chrono>

namespace gridwalk {

/// Milliseconds on a steady clock (differences only).
inline double now_ms() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace gridwalk
