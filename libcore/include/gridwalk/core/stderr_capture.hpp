#pragma once
/// @file
/// Keeps what third-party readers print on the process's stderr (libpng, OctoMap, PCL write
/// their complaints there) while a file is read, so that the program's own error stays one line
/// and can quote them. The capture is process-wide (file descriptor 2): use it around reading
/// on one thread at a time (captures on other threads wait; see stderr_mutex()).
/// GRIDWALK_NO_STDERR_CAPTURE=1 turns it off (the fuzzing runs, whose sanitizer reports go to
/// stderr).

#include <mutex>
#include <string>

namespace gridwalk {

/// Held by a StderrCapture for its lifetime: threads that print to stderr (progress lines) take
/// it too, so that their lines neither vanish into another thread's capture nor appear in its
/// quoted text, and two captures never interleave their redirections.
std::recursive_mutex& stderr_mutex();

class StderrCapture {
 public:
  StderrCapture();
  ~StderrCapture();
  StderrCapture(const StderrCapture&) = delete;
  StderrCapture& operator=(const StderrCapture&) = delete;
  /// What was printed so far, on one line ("; " between lines), at most 300 characters.
  std::string text() const;

 private:
  std::unique_lock<std::recursive_mutex> lock_;
  int saved_fd_ = -1, capture_fd_ = -1;
};

}  // namespace gridwalk
