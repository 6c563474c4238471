#pragma once
// The native map file (.gwm), shared by both layouts: 8 bytes of magic, a 32-bit version (1: the
// dense grid, 2: sparse blocks), then the layout's header and cells (little-endian, as written by
// this machine), with a CRC-32 of the cells.

#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <string>

namespace gridwalk::map::detail {

constexpr char kMapFileMagic[8] = {'G', 'W', 'D', 'G', 'M', 'A', 'P', '\n'};
constexpr std::uint32_t kDenseMapFileVersion = 1;
constexpr std::uint32_t kSparseMapFileVersion = 2;

template <typename T>
void put(std::string* out, const T& v) {
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <typename T>
bool get(const std::string& in, std::size_t* at, T* v) {
  if (*at + sizeof(T) > in.size()) return false;
  std::memcpy(v, in.data() + *at, sizeof(T));
  *at += sizeof(T);
  return true;
}

/// CRC-32 of bytes, continued from `crc` (0 to start), in chunks zlib's 32-bit length takes.
inline std::uint32_t crc32_of(const void* data, std::size_t n, std::uint32_t crc = 0) {
  uLong c = crc;
  const auto* p = static_cast<const Bytef*>(data);
  while (n > 0) {
    const std::size_t chunk = n > (std::size_t{1} << 30) ? (std::size_t{1} << 30) : n;
    c = crc32(c, p, static_cast<uInt>(chunk));
    p += chunk;
    n -= chunk;
  }
  return static_cast<std::uint32_t>(c);
}

/// The version of a map file's bytes; 0 when they are not a map file (or too short).
inline std::uint32_t map_file_version(const std::string& in) {
  if (in.size() < sizeof(kMapFileMagic) + 4 ||
      std::memcmp(in.data(), kMapFileMagic, sizeof(kMapFileMagic)) != 0)
    return 0;
  std::uint32_t v = 0;
  std::memcpy(&v, in.data() + sizeof(kMapFileMagic), 4);
  return v;
}

}  // namespace gridwalk::map::detail
