#pragma once
// A collision mesh's bounds in its own frame (assimp reads the file: COLLADA, STL, OBJ, PLY and
// the other formats URDFs name), and where a URDF's mesh URI points.

#include <Eigen/Core>
#include <string>

namespace gridwalk::loco::detail {

struct MeshBounds {
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();
  std::size_t vertices = 0;
};

/// The file a URDF's `<mesh filename>` names: `package://NAME/REST` is REST under the first
/// folder named NAME, or holding a package.xml that names NAME, among the URDF's folder and its
/// parents, then the ROS_PACKAGE_PATH folders; `file://PATH` and plain paths are PATH (relative
/// ones to the URDF's folder). Empty when none is found; `looked` lists where it looked.
std::string resolve_mesh_path(const std::string& uri, const std::string& urdf_path,
                              std::string* looked);

/// Every vertex of the mesh file, through its nodes' transforms, in the file's frame (the
/// COLLADA up axis ignored: URDF meshes are in their link's frame as they are), scaled.
/// @throws InputError naming the file when it cannot be read or holds no vertex.
MeshBounds mesh_bounds(const std::string& path, const Eigen::Vector3d& scale);

}  // namespace gridwalk::loco::detail
