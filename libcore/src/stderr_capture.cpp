#include "gridwalk/core/stderr_capture.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>

namespace gridwalk {

std::recursive_mutex& stderr_mutex() {
  static std::recursive_mutex m;
  return m;
}

StderrCapture::StderrCapture() : lock_(stderr_mutex()) {
  // The fuzzing runs keep stderr: a sanitizer's report must not vanish into the capture.
  if (const char* off = std::getenv("GRIDWALK_NO_STDERR_CAPTURE"); off && *off) return;
  std::cerr.flush();
  std::fflush(stderr);
  char name[] = "/tmp/gridwalk_stderr_XXXXXX";
  capture_fd_ = ::mkstemp(name);
  if (capture_fd_ < 0) return;  // nothing captured: the library's lines show, nothing is lost
  ::unlink(name);
  saved_fd_ = ::dup(2);
  if (saved_fd_ < 0 || ::dup2(capture_fd_, 2) < 0) {
    ::close(capture_fd_);
    capture_fd_ = -1;
  }
}

StderrCapture::~StderrCapture() {
  std::cerr.flush();
  std::fflush(stderr);
  if (saved_fd_ >= 0) {
    ::dup2(saved_fd_, 2);
    ::close(saved_fd_);
  }
  if (capture_fd_ >= 0) ::close(capture_fd_);
}

std::string StderrCapture::text() const {
  std::cerr.flush();
  std::fflush(stderr);
  if (capture_fd_ < 0) return {};
  std::string all;
  char buffer[512];
  for (off_t at = 0;;) {
    const ssize_t n = ::pread(capture_fd_, buffer, sizeof buffer, at);
    if (n <= 0) break;
    all.append(buffer, static_cast<std::size_t>(n));
    at += n;
    if (all.size() > 4096) break;
  }
  std::string line;
  for (const char c : all) {
    if (c == '\n' || c == '\r') {
      const bool separated = line.size() >= 2 && line.compare(line.size() - 2, 2, "; ") == 0;
      if (!line.empty() && !separated) line += "; ";
    } else {
      line += c;
    }
  }
  while (!line.empty() && (line.back() == ' ' || line.back() == ';')) line.pop_back();
  if (line.size() > 300) line = line.substr(0, 297) + "...";
  return line;
}

}  // namespace gridwalk
