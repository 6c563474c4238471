#pragma once
// Shared by the fuzz targets: the readers take file paths, so each input is written to a file of
// this process first. Bad input must end in gridwalk::InputError; anything else (another
// exception, a crash, a sanitizer report) is a bug that libFuzzer reports.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>

#include "gridwalk/core/error.hpp"

namespace gridwalk::fuzz {

inline std::string input_file(const std::uint8_t* data, std::size_t size, const char* extension) {
  const std::string path = "/tmp/gridwalk_fuzz_" + std::to_string(::getpid()) + extension;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

inline std::string input_text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// Runs the reader; bad input is expected and says so in an InputError.
template <typename F>
int expect_input_error_only(F&& read) {
  try {
    read();
  } catch (const gridwalk::InputError&) {
  }
  return 0;
}

}  // namespace gridwalk::fuzz
