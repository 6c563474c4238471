#pragma once
/// @file
/// Keeps what third-party readers print on the process's stderr (libpng, OctoMap, PCL write
/// their complaints there) while a file is read, so that the program's own error stays one line
/// and can quote them. The capture is process-wide (file descriptor 2): use it around reading
/// on one thread, not around work that other threads report from. GRIDWALK_NO_STDERR_CAPTURE=1
/// turns it off (the fuzzing runs, whose sanitizer reports go to stderr).

#include <string>

namespace gridwalk {

class StderrCapture {
 public:
  StderrCapture();
  ~StderrCapture();
  StderrCapture(const StderrCapture&) = delete;
  StderrCapture& operator=(const StderrCapture&) = delete;
  /// What was printed so far, on one line ("; " between lines), at most 300 characters.
  std::string text() const;

 private:
  int saved_fd_ = -1, capture_fd_ = -1;
};

}  // namespace gridwalk
