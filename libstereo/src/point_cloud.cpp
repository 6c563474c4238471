#include "gridwalk/stereo/point_cloud.hpp"

#include <pcl/io/pcd_io.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <vector>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/core/stderr_capture.hpp"

namespace gridwalk::stereo {

pcl::PointCloud<pcl::PointXYZ> to_point_cloud(const RangeImage& range) {
  pcl::PointCloud<pcl::PointXYZ> cloud(static_cast<std::uint32_t>(range.p_C.cols),
                                       static_cast<std::uint32_t>(range.p_C.rows));
  bool dense = true;
  for (int y = 0; y < range.p_C.rows; ++y) {
    const cv::Vec3f* row = range.p_C[y];
    for (int x = 0; x < range.p_C.cols; ++x) {
      pcl::PointXYZ& p = cloud.at(x, y);
      p.x = row[x][0];
      p.y = row[x][1];
      p.z = row[x][2];
      dense = dense && std::isfinite(p.z);
    }
  }
  cloud.is_dense = dense;
  return cloud;
}

void write_pcd_binary(const std::string& path, const pcl::PointCloud<pcl::PointXYZ>& cloud) {
  if (std::filesystem::path(path).extension() != ".pcd")
    throw InputError("point cloud output must end in .pcd: " + path);
  write_file_atomically(
      path, [&](const std::string& tmp) { return pcl::io::savePCDFileBinary(tmp, cloud) == 0; });
}

namespace {

// PCL's reader trusts the header (an empty file crashes it): the header is checked here first,
// and for binary data that the file holds all the points it announces.
void check_pcd(const std::string& bytes, const std::string& path) {
  auto bad = [&](const std::string& why) {
    throw InputError("cannot read PCD " + path + " (" + why + ")");
  };
  std::size_t at = 0;
  std::vector<std::string> fields;
  std::vector<long> sizes, counts;
  std::vector<std::string> types;
  long width = -1, height = -1, points = -1;
  std::string data;
  long last_rank = -1;
  while (at < bytes.size() && data.empty()) {
    std::size_t end = bytes.find('\n', at);
    if (end == std::string::npos) end = bytes.size();
    std::string line = bytes.substr(at, end - at);
    at = std::min(bytes.size(), end + 1);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find('\0') != std::string::npos) bad("a NUL byte in the header");
    if (line.empty()) bad("an empty line in the header");
    if (line[0] == '#') continue;
    for (const char ch : line)
      if (static_cast<unsigned char>(ch) < 0x20 || static_cast<unsigned char>(ch) > 0x7e)
        if (ch != '\t') bad("a byte that is not ASCII text in the header");
    std::istringstream in(line);
    std::string key, v;
    in >> key;
    // PCL reads the header keys once each, in this order; anything else it misreads.
    static const std::vector<std::string> kOrder = {"VERSION", "FIELDS", "SIZE",   "TYPE",
                                                    "COUNT",   "WIDTH",  "HEIGHT", "VIEWPOINT",
                                                    "POINTS",  "DATA"};
    const auto slot = std::find(kOrder.begin(), kOrder.end(), key);
    if (slot == kOrder.end()) bad("unknown header line '" + line.substr(0, 40) + "'");
    const long rank = static_cast<long>(slot - kOrder.begin());
    if (rank <= last_rank) bad("header line " + key + " repeated or out of order");
    last_rank = rank;
    std::vector<std::string> values;
    while (in >> v) values.push_back(v);
    auto number = [&](std::size_t i) {
      if (i >= values.size()) bad(key + ": missing value");
      const char* b = values[i].c_str();
      char* e = nullptr;
      const long n = std::strtol(b, &e, 10);
      if (e == b || *e != '\0' || n < 0)
        bad(key + " = " + values[i] + " (expected an integer >= 0)");
      return n;
    };
    if (key == "VERSION" || key == "VIEWPOINT") {
      continue;
    } else if (key == "FIELDS") {
      fields = values;
    } else if (key == "SIZE") {
      for (std::size_t i = 0; i < values.size(); ++i) sizes.push_back(number(i));
    } else if (key == "TYPE") {
      types = values;
    } else if (key == "COUNT") {
      for (std::size_t i = 0; i < values.size(); ++i) counts.push_back(number(i));
    } else if (key == "WIDTH") {
      width = number(0);
    } else if (key == "HEIGHT") {
      height = number(0);
    } else if (key == "POINTS") {
      points = number(0);
    } else if (key == "DATA") {
      if (values.empty()) bad("DATA: missing value");
      data = values[0];
    } else {
      bad("unknown header line '" + line.substr(0, 40) + "'");
    }
  }
  if (data.empty()) bad(bytes.empty() ? "empty file" : "no DATA line");
  if (fields.empty()) bad("no FIELDS");
  if (counts.empty()) counts.assign(fields.size(), 1);
  if (sizes.size() != fields.size() || types.size() != fields.size() ||
      counts.size() != fields.size())
    bad("FIELDS, SIZE, TYPE and COUNT differ in length");
  long point_bytes = 0;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (sizes[i] != 1 && sizes[i] != 2 && sizes[i] != 4 && sizes[i] != 8)
      bad("SIZE of " + fields[i] + " = " + std::to_string(sizes[i]) + " (expected 1, 2, 4 or 8)");
    if (types[i] != "I" && types[i] != "U" && types[i] != "F")
      bad("TYPE of " + fields[i] + " = " + types[i] + " (expected I, U or F)");
    if (types[i] == "F" && sizes[i] < 4)
      bad("TYPE F of " + fields[i] + " with SIZE " + std::to_string(sizes[i]));
    if (counts[i] < 1 || counts[i] > 4096)
      bad("COUNT of " + fields[i] + " = " + std::to_string(counts[i]) + " (expected 1 to 4096)");
    point_bytes += sizes[i] * counts[i];
  }
  // The reader fills pcl::PointXYZ: x, y and z, each once, one 4-byte float.
  for (const char* name : {"x", "y", "z"}) {
    const long n = std::count(fields.begin(), fields.end(), std::string(name));
    if (n != 1) bad("FIELDS " + std::string(n ? "repeat " : "lack ") + name);
    const std::size_t i = static_cast<std::size_t>(
        std::find(fields.begin(), fields.end(), std::string(name)) - fields.begin());
    if (types[i] != "F" || sizes[i] != 4 || counts[i] != 1)
      bad(std::string("field ") + name + " is not one 4-byte float (TYPE F, SIZE 4, COUNT 1)");
  }
  if (width < 1 || height < 1) bad("WIDTH and HEIGHT must be >= 1");
  if (width > (1L << 31) / height) bad("WIDTH x HEIGHT too large");
  if (points < 0) points = width * height;
  if (points != width * height)
    bad("POINTS = " + std::to_string(points) +
        " (WIDTH x HEIGHT = " + std::to_string(width * height) + ")");
  const long left = static_cast<long>(bytes.size() - at);
  if (data == "binary") {
    if (points > left / std::max(1L, point_bytes))
      bad("truncated: " + std::to_string(points) + " points of " + std::to_string(point_bytes) +
          " bytes need more than the " + std::to_string(left) + " bytes after the header");
  } else if (data == "binary_compressed") {
    if (left < 8) bad("truncated compressed data");
    std::uint32_t packed = 0, unpacked = 0;
    std::memcpy(&packed, bytes.data() + at, 4);
    std::memcpy(&unpacked, bytes.data() + at + 4, 4);
    if (static_cast<long>(packed) > left - 8) bad("truncated compressed data");
    if (static_cast<long>(unpacked) != points * point_bytes)
      bad("compressed data of " + std::to_string(unpacked) + " bytes for " +
          std::to_string(points) + " points");
  } else if (data == "ascii") {
    // PCL indexes each line's values without checking how many there are.
    long total = 0;
    for (const long c : counts) total += c;
    long lines = 0;
    std::size_t p = at;
    while (p < bytes.size() && lines < points) {
      std::size_t end = bytes.find('\n', p);
      if (end == std::string::npos) end = bytes.size();
      const std::string row = bytes.substr(p, end - p);
      p = end + 1;
      if (row.find('\0') != std::string::npos) bad("a NUL byte in the ascii data");
      std::istringstream values(row);
      std::string v;
      long n = 0;
      while (values >> v) {
        const char* b = v.c_str();
        char* e = nullptr;
        std::strtod(b, &e);
        if (e == b || *e != '\0')
          bad("ascii point " + std::to_string(lines) + ": '" + v.substr(0, 20) +
              "' is not a number");
        ++n;
      }
      if (n == 0) continue;
      if (n != total)
        bad("ascii point " + std::to_string(lines) + " has " + std::to_string(n) + " values (" +
            std::to_string(total) + " expected)");
      ++lines;
    }
    if (lines < points)
      bad("truncated: " + std::to_string(lines) + " of " + std::to_string(points) +
          " ascii points");
  } else {
    bad("DATA = " + data + " (expected ascii, binary or binary_compressed)");
  }
  // PCL's header reader goes on past DATA: a line of the data that starts with a header key
  // (FIELDS, SIZE, ... as a prefix of its first word) replaces the header's (the fuzzer's
  // heap overflows: the data read as 28-byte points, or as none).
  if (data != "ascii") {
    static const char* kKeys[] = {"VERSION", "FIELDS", "COLUMNS",   "SIZE",   "TYPE", "COUNT",
                                  "WIDTH",   "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
    for (std::size_t p = at; p < bytes.size();) {
      std::size_t end = bytes.find('\n', p);
      if (end == std::string::npos) end = bytes.size();
      const std::size_t word = bytes.find_first_of("\t\r ", p);
      const std::size_t word_end = std::min(end, word == std::string::npos ? end : word);
      const std::string first = bytes.substr(p, std::min<std::size_t>(word_end - p, 16));
      for (const char* k : kKeys)
        if (first.rfind(k, 0) == 0)
          bad("the " + data + " data holds a line starting '" + first +
              "', which PCL reads as a header line");
      p = end + 1;
    }
  }
}

}  // namespace

pcl::PointCloud<pcl::PointXYZ> read_pcd(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError("file not found: " + path);
  check_pcd(read_file(path), path);
  pcl::PCLPointCloud2 blob;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int version = 0;
  pcl::PCDReader reader;
  int status = 0;
  std::string said;
  {
    const StderrCapture capture;  // PCL prints its complaints on stderr
    try {
      status = reader.read(path, blob, origin, orientation, version);
    } catch (const std::exception& e) {  // PCL throws on some malformed headers
      status = -1;
      said = e.what();
    }
    if (said.empty()) said = capture.text();
  }
  if (status != 0)
    throw InputError("cannot read PCD " + path +
                     (said.empty() ? std::string() : " (" + said + ")"));
  // PCL's conversion trusts the blob's sizes; a header PCL read differently from check_pcd can
  // leave fewer bytes than they say (a heap overflow once, found by fuzzing).
  const std::uint64_t rows = blob.height, row_step = blob.row_step;
  const std::uint64_t need = rows * row_step;
  if (row_step < static_cast<std::uint64_t>(blob.width) * blob.point_step ||
      blob.data.size() < need)
    throw InputError("cannot read PCD " + path + ": PCL reads its header as " +
                     std::to_string(blob.width) + " x " + std::to_string(blob.height) +
                     " points of " + std::to_string(blob.point_step) + " bytes, and " +
                     std::to_string(blob.data.size()) + " bytes of data");
  for (const pcl::PCLPointField& f : blob.fields) {
    const std::uint64_t size = pcl::getFieldSize(f.datatype);
    if (static_cast<std::uint64_t>(f.offset) + size * std::max<std::uint32_t>(1, f.count) >
        blob.point_step)
      throw InputError("cannot read PCD " + path + ": field " + f.name + " lies outside its " +
                       std::to_string(blob.point_step) + "-byte point");
  }
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::fromPCLPointCloud2(blob, cloud);
  cloud.sensor_origin_ = origin;
  cloud.sensor_orientation_ = orientation;
  return cloud;
}

}  // namespace gridwalk::stereo
