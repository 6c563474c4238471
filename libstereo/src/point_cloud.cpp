#include "gridwalk/stereo/point_cloud.hpp"

#include <pcl/io/pcd_io.h>

#include <cmath>
#include <filesystem>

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

pcl::PointCloud<pcl::PointXYZ> read_pcd(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError("file not found: " + path);
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::PCDReader reader;
  int status = 0;
  std::string said;
  {
    const StderrCapture capture;  // PCL prints its complaints on stderr
    try {
      status = reader.read(path, cloud);
    } catch (const std::exception& e) {  // PCL throws on some malformed headers
      status = -1;
      said = e.what();
    }
    if (said.empty()) said = capture.text();
  }
  if (status != 0)
    throw InputError("cannot read PCD " + path +
                     (said.empty() ? std::string() : " (" + said + ")"));
  return cloud;
}

}  // namespace gridwalk::stereo
