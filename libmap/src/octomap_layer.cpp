#include "gridwalk/map/octomap_layer.hpp"

#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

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
  cloud.reserve(static_cast<std::size_t>(c.width_px) * c.height_px);
  const Eigen::Matrix3f R = f.X_WC.linear().cast<float>();
  const Eigen::Vector3f t = f.X_WC.translation().cast<float>();
  for (int v = 0; v < f.depth_m.rows; ++v) {
    const float* row = f.depth_m[v];
    for (int u = 0; u < f.depth_m.cols; ++u) {
      const float z = row[u];
      if (!std::isfinite(z) || z < min_depth_m) continue;
      const Eigen::Vector3f p_C(static_cast<float>((u - c.cx_px) / c.fx_px) * z,
                                static_cast<float>((v - c.cy_px) / c.fy_px) * z, z);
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

namespace {

// OctoMap reads a tree by recursing on what the file says, with no bound on the depth and no
// check of the stream: a malformed file recurses until the stack overflows. Its structure is
// checked here first, without allocating anything.
struct TreeCheck {
  const std::string& bytes;
  std::size_t at;
  bool binary;  // .bt: two bytes of 2-bit child codes; .ot: a 4-byte value, one byte of child bits
  long nodes = 0;
  bool node(int depth) {
    if (depth > 16) return false;  // an OcTree has 16 levels
    ++nodes;
    if (binary) {
      if (at + 2 > bytes.size()) return false;
      const unsigned bits = static_cast<unsigned char>(bytes[at]) |
                            static_cast<unsigned>(static_cast<unsigned char>(bytes[at + 1])) << 8;
      at += 2;
      for (int i = 0; i < 8; ++i) {
        const unsigned code = (bits >> (2 * i)) & 3u;
        if (code == 3u && !node(depth + 1)) return false;
        if (code != 0u && code != 3u) ++nodes;  // a leaf
      }
    } else {
      if (at + 5 > bytes.size()) return false;
      const unsigned children = static_cast<unsigned char>(bytes[at + 4]);
      at += 5;
      for (int i = 0; i < 8; ++i)
        if (((children >> i) & 1u) && !node(depth + 1)) return false;
    }
    return true;
  }
};

// The header of a .bt or .ot file, read token by token as OctoMap's readHeader reads it: the
// first line "# Octomap OcTree [binary ]file", then "id", "res", "size" and comment tokens up to
// the token "data" and the end of its line. Returns the offset of the tree data.
std::size_t check_header(const std::string& bytes, const std::string& path, bool binary) {
  const std::string magic = binary ? "# Octomap OcTree binary file" : "# Octomap OcTree file";
  if (bytes.compare(0, magic.size(), magic) != 0)
    throw InputError(std::string("not a readable OctoMap ") + (binary ? ".bt" : ".ot") +
                     " file: " + path + " (no '" + magic + "' first line)");
  std::istringstream s(bytes);
  std::string line;
  std::getline(s, line);
  std::string id, token;
  double res = -1;
  auto skip_line = [&s] {
    char c;
    do {
      c = static_cast<char>(s.get());
    } while (s.good() && c != '\n');
  };
  while (s.good()) {
    token.clear();
    s >> token;
    if (token == "data") {
      skip_line();
      if (!binary && id != "OcTree")
        throw InputError("not a readable OctoMap .ot file of an OcTree: " + path + " (id " +
                         (id.empty() ? std::string("missing") : id) + ")");
      if (binary && id.empty())
        throw InputError("not a readable OctoMap .bt file: " + path + " (no id in the header)");
      if (!(res > 0 && std::isfinite(res)))
        throw InputError("OctoMap file " + path + ": res = " + format_number(res) +
                         " (expected a positive resolution)");
      const std::streamoff at = s.good() ? static_cast<std::streamoff>(s.tellg())
                                         : static_cast<std::streamoff>(bytes.size());
      return static_cast<std::size_t>(at);
    }
    if (token.compare(0, 1, "#") == 0) {
      skip_line();
    } else if (token == "id") {
      s >> id;
    } else if (token == "res") {
      if (!(s >> res)) res = -1;
    } else if (token == "size") {
      unsigned long size = 0;
      s >> size;
    } else {
      skip_line();
    }
  }
  throw InputError("OctoMap file " + path + " has no 'data' line (truncated header)");
}

}  // namespace

OctoMapLayer OctoMapLayer::load(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError("file not found: " + path);
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext != ".bt" && ext != ".ot")
    throw InputError("OctoMap file must end in .bt or .ot: " + path);
  const bool binary = ext == ".bt";
  const std::string bytes = read_file(path);
  const std::size_t data = check_header(bytes, path, binary);
  if (data < bytes.size()) {  // (an empty tree has no data)
    // .ot: after the header, the tree's value and children, node by node.
    TreeCheck check{bytes, data, binary};
    if (!check.node(0))
      throw InputError("OctoMap file " + path +
                       " is malformed (its tree is truncated or deeper than 16 levels)");
  }
  OctoMapLayer layer(0.1, -1);
  std::string said;  // what OctoMap printed on stderr, quoted in the error
  if (binary) {
    bool ok = false;
    {
      const StderrCapture capture;
      std::istringstream in(bytes);
      ok = layer.tree_->readBinary(in);
      said = capture.text();
    }
    if (!ok)
      throw InputError("not a readable OctoMap .bt file: " + path +
                       (said.empty() ? std::string() : " (OctoMap: " + said + ")"));
  } else {
    std::unique_ptr<octomap::AbstractOcTree> t;
    {
      const StderrCapture capture;
      std::istringstream in(bytes);
      t.reset(octomap::AbstractOcTree::read(in));
      said = capture.text();
    }
    auto* tree = dynamic_cast<octomap::OcTree*>(t.get());
    if (!tree)
      throw InputError("not a readable OctoMap .ot file of an OcTree: " + path +
                       (said.empty() ? std::string() : " (OctoMap: " + said + ")"));
    t.release();
    layer.tree_.reset(tree);
  }
  return layer;
}

void write_octree(const std::string& path, const GridMap& map) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext != ".bt" && ext != ".ot")
    throw InputError("OctoMap output must end in .bt or .ot: " + path);
  octomap::OcTree tree(map.resolution());
  map.for_each_known([&](const Eigen::Vector3d& c, Occupancy o) {
    tree.updateNode(octomap::point3d(static_cast<float>(c.x()), static_cast<float>(c.y()),
                                     static_cast<float>(c.z())),
                    o == Occupancy::kOccupied, false);
  });
  tree.updateInnerOccupancy();
  write_file_atomically(path, [&](const std::string& tmp) {
    return ext == ".bt" ? tree.writeBinary(tmp) : tree.write(tmp);
  });
}

}  // namespace gridwalk::map
