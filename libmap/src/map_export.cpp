#include "gridwalk/map/map_export.hpp"

#include <opencv2/imgproc.hpp>

#include "gridwalk/core/error.hpp"
#include "gridwalk/stereo/point_cloud.hpp"

namespace gridwalk::map {
namespace {

template <typename Colour>
cv::Mat3b slice(const GridSpec& g, int axis, int index, int scale, Colour&& colour) {
  if (axis < 0 || axis > 2)
    throw InputError("slice axis = " + std::to_string(axis) + " (expected 0, 1 or 2)");
  if (index < 0 || index >= g.size[axis]) {
    throw InputError("slice index = " + std::to_string(index) + " (expected 0 to " +
                     std::to_string(g.size[axis] - 1) + ")");
  }
  if (scale < 1 || scale > 64)
    throw InputError("slice scale = " + std::to_string(scale) + " (expected 1 to 64)");
  int rows, cols;
  if (axis == 2)
    rows = g.size.x(), cols = g.size.y();
  else if (axis == 1)
    rows = g.size.z(), cols = g.size.x();
  else
    rows = g.size.z(), cols = g.size.y();
  cv::Mat3b img(rows, cols);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      CellKey key;
      if (axis == 2)
        key = CellKey{rows - 1 - r, cols - 1 - c, index};
      else if (axis == 1)
        key = CellKey{c, index, rows - 1 - r};
      else
        key = CellKey{index, cols - 1 - c, rows - 1 - r};
      img(r, c) = colour(g.index(key));
    }
  }
  cv::Mat3b out;
  cv::resize(img, out, cv::Size(), scale, scale, cv::INTER_NEAREST);
  return out;
}

}  // namespace

cv::Vec3b occupancy_colour(std::uint32_t raw, double p_thd_pct) {
  switch (cell::state(raw)) {
    case CellState::kOutOfView:
      return {0, 170, 0};
    case CellState::kHidden:
      return {200, 60, 0};
    case CellState::kUnknown:
      return {0, 210, 230};
    case CellState::kObserved:
      break;
  }
  return cell::occupancy(raw, p_thd_pct) == Occupancy::kOccupied ? cv::Vec3b(0, 0, 230)
                                                                 : cv::Vec3b(225, 225, 225);
}

cv::Vec3b frame_label_colour(FrameLabel l) {
  switch (l) {
    case FrameLabel::kOutOfView:
      return {0, 170, 0};
    case FrameLabel::kOccupied:
      return {0, 0, 230};
    case FrameLabel::kVacant:
      return {225, 225, 225};
    case FrameLabel::kHidden:
      return {200, 60, 0};
    case FrameLabel::kUnknown:
      return {0, 210, 230};
  }
  return {0, 0, 0};
}

cv::Mat3b map_slice(const GridMap& map, int axis, int index, int scale) {
  const GridSpec g = map.bounds();
  CellReader reader(map);
  const double p_thd = map.options().p_thd_pct;
  return slice(g, axis, index, scale,
               [&](std::int64_t i) { return occupancy_colour(reader.raw(g.key(i)), p_thd); });
}

cv::Mat3b frame_label_slice(const GridSpec& spec, const std::vector<FrameLabel>& labels, int axis,
                            int index, int scale) {
  if (static_cast<std::int64_t>(labels.size()) != spec.cell_count()) {
    throw InputError("labels: " + std::to_string(labels.size()) + " (expected " +
                     std::to_string(spec.cell_count()) + ")");
  }
  return slice(spec, axis, index, scale,
               [&](std::int64_t i) { return frame_label_colour(labels[i]); });
}

void write_occupied_pcd(const std::string& path, const GridMap& map) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  map.for_each_occupied([&](const Eigen::Vector3d& c) {
    cloud.push_back(pcl::PointXYZ(static_cast<float>(c.x()), static_cast<float>(c.y()),
                                  static_cast<float>(c.z())));
  });
  cloud.width = static_cast<std::uint32_t>(cloud.size());
  cloud.height = 1;
  cloud.is_dense = true;
  stereo::write_pcd_binary(path, cloud);
}

}  // namespace gridwalk::map
