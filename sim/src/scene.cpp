#include "gridwalk/sim/scene.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"

namespace gridwalk::sim {
namespace {

// Strict reading of one YAML map: every key must be known, every number finite.
class Fields {
 public:
  Fields(const YAML::Node& node, std::string where, std::set<std::string> known)
      : node_(node), where_(std::move(where)) {
    if (!node.IsMap()) throw InputError(where_ + " (expected a map of keys)");
    for (const auto& kv : node) {
      const std::string key = kv.first.as<std::string>();
      if (!known.count(key)) throw InputError(where_ + "." + key + ": unknown key");
    }
  }
  double number(const std::string& key, const double* fallback = nullptr) const {
    const YAML::Node v = node_[key];
    if (!v) {
      if (fallback) return *fallback;
      throw InputError(where_ + "." + key + ": missing");
    }
    double d;
    try {
      d = v.as<double>();
    } catch (const YAML::Exception&) {
      throw InputError(where_ + "." + key + " = " + dump(v) + " (expected a number)");
    }
    if (!std::isfinite(d))
      throw InputError(where_ + "." + key + " = " + dump(v) + " (expected a finite number)");
    return d;
  }
  Eigen::Vector3d vector3(const std::string& key) const {
    const YAML::Node v = node_[key];
    if (!v) throw InputError(where_ + "." + key + ": missing");
    if (!v.IsSequence() || v.size() != 3)
      throw InputError(where_ + "." + key + " = " + dump(v) + " (expected [x, y, z])");
    Eigen::Vector3d out;
    for (int i = 0; i < 3; ++i) {
      try {
        out[i] = v[i].as<double>();
      } catch (const YAML::Exception&) {
        throw InputError(where_ + "." + key + " = " + dump(v) + " (expected three numbers)");
      }
      if (!std::isfinite(out[i]))
        throw InputError(where_ + "." + key + " = " + dump(v) + " (expected finite numbers)");
    }
    return out;
  }
  const std::string& where() const { return where_; }

 private:
  static std::string dump(const YAML::Node& v) {
    YAML::Emitter e;
    e << YAML::Flow << v;
    return e.c_str();
  }
  YAML::Node node_;
  std::string where_;
};

void require(bool ok, const std::string& where, const std::string& key, double value,
             const std::string& expected) {
  if (!ok)
    throw InputError(where + "." + key + " = " + format_number(value) + " (expected " + expected +
                     ")");
}

}  // namespace

double Box::surface_distance(const Eigen::Vector3d& p) const {
  if (contains(p)) {
    const Eigen::Vector3d to_min = p - min, to_max = max - p;
    return std::min(to_min.minCoeff(), to_max.minCoeff());
  }
  const Eigen::Vector3d clamped = p.cwiseMax(min).cwiseMin(max);
  return (p - clamped).norm();
}

bool Box::contains(const Eigen::Vector3d& p) const {
  return (p.array() >= min.array()).all() && (p.array() <= max.array()).all();
}

std::vector<Box> Gate::parts() const {
  const double y0 = board_center_y - 0.5 * board_width, y1 = board_center_y + 0.5 * board_width;
  const double oy0 = opening_center_y - 0.5 * opening_width,
               oy1 = opening_center_y + 0.5 * opening_width;
  const double oz0 = opening_bottom, oz1 = opening_bottom + opening_height;
  const double x0 = x, x1 = x + thickness;
  std::vector<Box> out;
  auto add = [&](double ya, double yb, double za, double zb) {
    if (yb - ya > 1e-9 && zb - za > 1e-9)
      out.push_back({Eigen::Vector3d(x0, ya, za), Eigen::Vector3d(x1, yb, zb)});
  };
  add(y0, oy0, 0.0, board_height);   // right of the opening (seen from -x: y is to the left)
  add(oy1, y1, 0.0, board_height);   // left of the opening
  add(oy0, oy1, oz1, board_height);  // above
  add(oy0, oy1, 0.0, oz0);           // below
  return out;
}

std::vector<Box> Scene::solids() const {
  std::vector<Box> out = boxes;
  for (const Gate& g : gates) {
    for (const Box& b : g.parts()) out.push_back(b);
  }
  return out;
}

double Scene::surface_distance(const Eigen::Vector3d& p) const {
  double d = floor ? std::abs(p.z()) : std::numeric_limits<double>::infinity();
  for (const Box& b : solids()) d = std::min(d, b.surface_distance(p));
  return d;
}

bool Scene::inside_solid(const Eigen::Vector3d& p) const {
  if (floor && p.z() < 0) return true;
  for (const Box& b : solids()) {
    if (b.contains(p)) return true;
  }
  return false;
}

namespace {
Scene scene_of(const YAML::Node& root, const std::string& source);
}  // namespace

Scene parse_scene(const std::string& yaml_text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw InputError("scene " + source + ": not YAML (line " + std::to_string(e.mark.line + 1) +
                     ": " + e.msg + ")");
  }
  if (!root || root.IsNull()) throw InputError("scene " + source + " is empty");
  try {
    return scene_of(root, source);
  } catch (const YAML::Exception& e) {
    // A value of the wrong kind (a map used as a key, say) that the checks above let through.
    throw InputError("scene " + source + ": line " + std::to_string(e.mark.line + 1) + ": " +
                     e.msg);
  }
}

namespace {

Scene scene_of(const YAML::Node& root, const std::string& source) {
  const Fields top(root, "scene " + source, {"boxes", "gates", "floor", "texture_seed"});
  Scene scene;
  if (root["floor"]) {
    try {
      scene.floor = root["floor"].as<bool>();
    } catch (const YAML::Exception&) {
      throw InputError("scene " + source + ".floor: expected true or false");
    }
  }
  if (root["texture_seed"]) {
    const double s = top.number("texture_seed");
    require(s >= 0 && s < 4294967296.0 && s == std::floor(s), top.where(), "texture_seed", s,
            "an integer >= 0");
    scene.texture_seed = static_cast<std::uint32_t>(s);
  }
  if (const YAML::Node boxes = root["boxes"]) {
    if (!boxes.IsSequence()) throw InputError("scene " + source + ".boxes: expected a list");
    for (size_t i = 0; i < boxes.size(); ++i) {
      const Fields f(boxes[i], "scene " + source + ".boxes[" + std::to_string(i) + "]",
                     {"min", "max"});
      Box b{f.vector3("min"), f.vector3("max")};
      for (int a = 0; a < 3; ++a) {
        if (!(b.max[a] > b.min[a])) {
          throw InputError(f.where() + ".max = [" + format_number(b.max.x()) + ", " +
                           format_number(b.max.y()) + ", " + format_number(b.max.z()) +
                           "] (expected above min on every axis)");
        }
      }
      scene.boxes.push_back(b);
    }
  }
  if (const YAML::Node gates = root["gates"]) {
    if (!gates.IsSequence()) throw InputError("scene " + source + ".gates: expected a list");
    for (size_t i = 0; i < gates.size(); ++i) {
      const Fields f(gates[i], "scene " + source + ".gates[" + std::to_string(i) + "]",
                     {"x", "thickness", "board_width", "board_height", "board_center_y",
                      "opening_width", "opening_height", "opening_center_y", "opening_bottom"});
      Gate g;
      const double zero = 0.0;
      g.x = f.number("x");
      g.thickness = f.number("thickness");
      g.board_width = f.number("board_width");
      g.board_height = f.number("board_height");
      g.board_center_y = f.number("board_center_y", &zero);
      g.opening_width = f.number("opening_width");
      g.opening_height = f.number("opening_height");
      g.opening_center_y = f.number("opening_center_y");
      g.opening_bottom = f.number("opening_bottom");
      const std::string& w = f.where();
      require(g.thickness > 0, w, "thickness", g.thickness, "> 0");
      require(g.board_width > 0, w, "board_width", g.board_width, "> 0");
      require(g.board_height > 0, w, "board_height", g.board_height, "> 0");
      require(g.opening_width >= 0, w, "opening_width", g.opening_width, ">= 0");
      require(g.opening_height >= 0, w, "opening_height", g.opening_height, ">= 0");
      require(g.opening_bottom >= 0, w, "opening_bottom", g.opening_bottom, ">= 0");
      require(g.opening_bottom + g.opening_height <= g.board_height + 1e-9, w, "opening_height",
              g.opening_height,
              "an opening inside the board: opening_bottom + opening_height <= board_height");
      require(std::abs(g.opening_center_y - g.board_center_y) + 0.5 * g.opening_width <=
                  0.5 * g.board_width + 1e-9,
              w, "opening_width", g.opening_width, "an opening inside the board's width");
      scene.gates.push_back(g);
    }
  }
  return scene;
}

}  // namespace

Scene load_scene(const std::string& path) { return parse_scene(read_file(path), path); }

std::string format_scene(const Scene& s) {
  std::ostringstream out;
  out.precision(12);
  out << "floor: " << (s.floor ? "true" : "false") << "\n";
  out << "texture_seed: " << s.texture_seed << "\n";
  out << "boxes:\n";
  if (s.boxes.empty()) out << "  []\n";
  for (const Box& b : s.boxes) {
    out << "  - {min: [" << b.min.x() << ", " << b.min.y() << ", " << b.min.z() << "], max: ["
        << b.max.x() << ", " << b.max.y() << ", " << b.max.z() << "]}\n";
  }
  out << "gates:\n";
  if (s.gates.empty()) out << "  []\n";
  for (const Gate& g : s.gates) {
    out << "  - {x: " << g.x << ", thickness: " << g.thickness << ", board_width: " << g.board_width
        << ", board_height: " << g.board_height << ", board_center_y: " << g.board_center_y
        << ", opening_width: " << g.opening_width << ", opening_height: " << g.opening_height
        << ", opening_center_y: " << g.opening_center_y << ", opening_bottom: " << g.opening_bottom
        << "}\n";
  }
  return out.str();
}

Scene paper_gate_scene() {
  Scene s;
  Gate g;
  g.x = 4.0;
  g.opening_width = 1.0;
  g.opening_height = 1.2;
  s.gates.push_back(g);
  g.x = 7.0;
  g.opening_width = 0.8;
  g.opening_height = 1.6;
  s.gates.push_back(g);
  g.x = 10.0;
  s.gates.push_back(g);
  return s;
}

Scene paper_gate_room() {
  Scene s = paper_gate_scene();
  s.boxes.push_back({Eigen::Vector3d(13.0, -3.0, 0.0), Eigen::Vector3d(13.2, 3.0, 3.0)});
  return s;
}

Scene paper_figure_scene() {
  // An HRP-2-sized figure at the origin, facing -x: legs, trunk, arms, head (1.54 m tall).
  Scene s;
  auto box = [&](double x0, double x1, double y0, double y1, double z0, double z1) {
    s.boxes.push_back({Eigen::Vector3d(x0, y0, z0), Eigen::Vector3d(x1, y1, z1)});
  };
  box(-0.10, 0.10, 0.04, 0.18, 0.0, 0.72);     // left leg
  box(-0.10, 0.10, -0.18, -0.04, 0.0, 0.72);   // right leg
  box(-0.14, 0.14, -0.20, 0.20, 0.72, 1.28);   // trunk
  box(-0.08, 0.08, 0.20, 0.30, 0.70, 1.26);    // left arm
  box(-0.08, 0.08, -0.30, -0.20, 0.70, 1.26);  // right arm
  box(-0.11, 0.11, -0.10, 0.10, 1.28, 1.54);   // head
  return s;
}

}  // namespace gridwalk::sim
