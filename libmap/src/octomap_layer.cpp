#include "gridwalk/map/octomap_layer.hpp"

#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/core/stderr_capture.hpp"

namespace gridwalk::map {

OctoMapLayer::OctoMapLayer(double resolution_m, double max_range_m, bool discretize)
    : tree_(std::make_unique<octomap::OcTree>(resolution_m)),
      max_range_m_(max_range_m),
      discretize_(discretize) {}
OctoMapLayer::~OctoMapLayer() = default;
OctoMapLayer::OctoMapLayer(OctoMapLayer&&) noexcept = default;
OctoMapLayer& OctoMapLayer::operator=(OctoMapLayer&&) noexcept = default;

void OctoMapLayer::insert(const DepthFrame& f, double min_depth_m) {
  const PinholeCamera& c = f.camera;
  octomap::Pointcloud cloud;
  cloud.reserve(static_cast<std::size_t>(c.width) * c.height);
  const Eigen::Matrix3f R = f.X_WC.linear().cast<float>();
  const Eigen::Vector3f t = f.X_WC.translation().cast<float>();
  for (int v = 0; v < f.depth_m.rows; ++v) {
    const float* row = f.depth_m[v];
    for (int u = 0; u < f.depth_m.cols; ++u) {
      const float z = row[u];
      if (!std::isfinite(z) || z < min_depth_m) continue;
      const Eigen::Vector3f p_C(static_cast<float>((u - c.cx) / c.fx) * z,
                                static_cast<float>((v - c.cy) / c.fy) * z, z);
      const Eigen::Vector3f p_W = R * p_C + t;
      cloud.push_back(p_W.x(), p_W.y(), p_W.z());
    }
  }
  const Eigen::Vector3d o = f.X_WC.translation();
  tree_->insertPointCloud(cloud,
                          octomap::point3d(static_cast<float>(o.x()), static_cast<float>(o.y()),
                                           static_cast<float>(o.z())),
                          max_range_m_, false, discretize_);
}

Occupancy OctoMapLayer::occupancy_at(const Eigen::Vector3d& p) const {
  const octomap::OcTreeNode* n = tree_->search(p.x(), p.y(), p.z());
  if (!n) return Occupancy::kUnknown;
  return tree_->isNodeOccupied(n) ? Occupancy::kOccupied : Occupancy::kFree;
}

OctoMapLayer OctoMapLayer::load(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError("file not found: " + path);
  const std::string ext = std::filesystem::path(path).extension().string();
  OctoMapLayer layer(0.1, -1);
  std::string said;  // what OctoMap printed on stderr, quoted in the error
  if (ext == ".bt") {
    bool ok = false;
    {
      const StderrCapture capture;
      std::ifstream in(path, std::ios::binary);
      ok = layer.tree_->readBinary(in);
      said = capture.text();
    }
    if (!ok)
      throw InputError("not a readable OctoMap .bt file: " + path +
                       (said.empty() ? std::string() : " (OctoMap: " + said + ")"));
  } else if (ext == ".ot") {
    std::unique_ptr<octomap::AbstractOcTree> t;
    {
      const StderrCapture capture;
      t.reset(octomap::AbstractOcTree::read(path));
      said = capture.text();
    }
    auto* tree = dynamic_cast<octomap::OcTree*>(t.get());
    if (!tree)
      throw InputError("not a readable OctoMap .ot file of an OcTree: " + path +
                       (said.empty() ? std::string() : " (OctoMap: " + said + ")"));
    t.release();
    layer.tree_.reset(tree);
  } else {
    throw InputError("OctoMap file must end in .bt or .ot: " + path);
  }
  return layer;
}

void write_octree(const std::string& path, const DenseGridMap& map) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext != ".bt" && ext != ".ot")
    throw InputError("OctoMap output must end in .bt or .ot: " + path);
  const GridSpec& g = map.spec();
  octomap::OcTree tree(g.resolution);
  for (std::int64_t i = 0; i < g.cell_count(); ++i) {
    const Occupancy o = map.occupancy(i);
    if (o == Occupancy::kUnknown) continue;
    const Eigen::Vector3d c = g.center(i);
    tree.updateNode(octomap::point3d(static_cast<float>(c.x()), static_cast<float>(c.y()),
                                     static_cast<float>(c.z())),
                    o == Occupancy::kOccupied, true);
  }
  tree.updateInnerOccupancy();
  write_file_atomically(path, [&](const std::string& tmp) {
    return ext == ".bt" ? tree.writeBinary(tmp) : tree.write(tmp);
  });
}

}  // namespace gridwalk::map
