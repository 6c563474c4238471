#pragma once
/// @file
/// Output files that appear whole or not at all: written to a temporary file in the same
/// folder, flushed, then renamed over the destination.

#include <functional>
#include <string>
#include <string_view>

namespace gridwalk {

/// Calls `write(tmp_path)` to produce the file at a temporary path beside `path` that keeps the
/// extension of `path` (writers that choose the format by extension still work), then renames it
/// to `path`. If `write` throws or returns false, the temporary file is removed, `path` is left
/// untouched and InputError names `path`.
/// @throws InputError when the folder cannot be written or the writer fails.
void write_file_atomically(const std::string& path,
                           const std::function<bool(const std::string& tmp_path)>& write);

/// Writes `bytes` to `path` atomically (see write_file_atomically).
void write_bytes_atomically(const std::string& path, std::string_view bytes);

/// Reads a whole file. @throws InputError naming `path` when it is missing or unreadable.
std::string read_file(const std::string& path);

}  // namespace gridwalk
