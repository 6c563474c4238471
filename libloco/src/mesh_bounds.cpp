#include "mesh_bounds.hpp"

#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

#include "gridwalk/core/error.hpp"

namespace gridwalk::loco::detail {
namespace {

namespace fs = std::filesystem;

// The <name> of a package.xml ("" when it has none).
std::string package_name(const fs::path& xml) {
  std::ifstream in(xml);
  if (!in) return "";
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string s = ss.str();
  const auto a = s.find("<name>");
  if (a == std::string::npos) return "";
  const auto b = s.find("</name>", a);
  if (b == std::string::npos) return "";
  std::string n = s.substr(a + 6, b - a - 6);
  const auto first = n.find_first_not_of(" \t\r\n");
  const auto last = n.find_last_not_of(" \t\r\n");
  return first == std::string::npos ? "" : n.substr(first, last - first + 1);
}

}  // namespace

std::string resolve_mesh_path(const std::string& uri, const std::string& urdf_path,
                              std::string* looked) {
  std::error_code ec;
  const fs::path urdf_dir = urdf_path.empty() ? fs::path(".") : fs::path(urdf_path).parent_path();
  auto exists = [&](const fs::path& p) { return fs::is_regular_file(p, ec); };
  const std::string pkg = "package://", file = "file://";
  if (uri.rfind(pkg, 0) == 0) {
    const std::string rest = uri.substr(pkg.size());
    const auto slash = rest.find('/');
    if (slash == std::string::npos || slash == 0) {
      if (looked) *looked = "(no package name in the URI)";
      return "";
    }
    const std::string name = rest.substr(0, slash), inside = rest.substr(slash + 1);
    std::vector<fs::path> roots;
    for (fs::path d = fs::absolute(urdf_dir, ec); !d.empty(); d = d.parent_path()) {
      roots.push_back(d);
      if (d == d.parent_path()) break;
    }
    if (const char* rpp = std::getenv("ROS_PACKAGE_PATH")) {
      std::stringstream ss(rpp);
      std::string item;
      while (std::getline(ss, item, ':'))
        if (!item.empty()) roots.emplace_back(item);
    }
    std::string where;
    for (const fs::path& d : roots) {
      for (const fs::path& candidate : {d / name, d}) {
        const bool is_package =
            fs::is_directory(candidate, ec) &&
            (candidate.filename() == name || package_name(candidate / "package.xml") == name);
        if (!is_package) continue;
        if (exists(candidate / inside)) return (candidate / inside).string();
        where += (where.empty() ? "" : ", ") + (candidate / inside).string();
      }
    }
    if (looked)
      *looked = where.empty() ? "no folder named " + name + " or holding its package.xml above " +
                                    urdf_dir.string() + " or in ROS_PACKAGE_PATH"
                              : where;
    return "";
  }
  fs::path p = uri.rfind(file, 0) == 0 ? fs::path(uri.substr(file.size())) : fs::path(uri);
  if (p.is_relative()) p = urdf_dir / p;
  if (exists(p)) return p.string();
  if (looked) *looked = p.string();
  return "";
}

MeshBounds mesh_bounds(const std::string& path, const Eigen::Vector3d& scale) {
  Assimp::Importer importer;
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  const aiScene* scene = importer.ReadFile(path, 0);
  if (!scene || !scene->mRootNode)
    throw InputError("mesh " + path + ": cannot be read (" + importer.GetErrorString() + ")");
  MeshBounds b;
  b.min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  b.max = -b.min;
  std::function<void(const aiNode*, const aiMatrix4x4&)> walk = [&](const aiNode* n,
                                                                    const aiMatrix4x4& parent) {
    const aiMatrix4x4 X = parent * n->mTransformation;
    for (unsigned i = 0; i < n->mNumMeshes; ++i) {
      const aiMesh* m = scene->mMeshes[n->mMeshes[i]];
      for (unsigned v = 0; v < m->mNumVertices; ++v) {
        const aiVector3D p = X * m->mVertices[v];
        const Eigen::Vector3d q = Eigen::Vector3d(p.x, p.y, p.z).cwiseProduct(scale);
        b.min = b.min.cwiseMin(q);
        b.max = b.max.cwiseMax(q);
        ++b.vertices;
      }
    }
    for (unsigned c = 0; c < n->mNumChildren; ++c) walk(n->mChildren[c], X);
  };
  walk(scene->mRootNode, aiMatrix4x4());
  if (b.vertices == 0) throw InputError("mesh " + path + ": no vertices");
  return b;
}

}  // namespace gridwalk::loco::detail
