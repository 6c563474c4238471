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

const char* sky_name(Sky s) { return s == Sky::kTextured ? "textured" : "plain"; }

std::optional<Sky> sky_from_name(const std::string& name) {
  for (const Sky s : {Sky::kPlain, Sky::kTextured})
    if (name == sky_name(s)) return s;
  return std::nullopt;
}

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
  const double x0 = x, x1 = x + thickness;
  // Strips across y between every opening's edges; in each, the board from the floor to its top
  // less the openings that span the strip.
  std::vector<double> edges = {y0, y1};
  for (const Opening& o : openings) {
    edges.push_back(std::clamp(o.center_y - 0.5 * o.width, y0, y1));
    edges.push_back(std::clamp(o.center_y + 0.5 * o.width, y0, y1));
  }
  std::sort(edges.begin(), edges.end());
  std::vector<Box> out;
  for (std::size_t e = 0; e + 1 < edges.size(); ++e) {
    const double ya = edges[e], yb = edges[e + 1];
    if (yb - ya <= 1e-9) continue;
    const double ym = 0.5 * (ya + yb);
    std::vector<std::pair<double, double>> holes;  // z intervals of the openings over the strip
    for (const Opening& o : openings)
      if (std::abs(ym - o.center_y) < 0.5 * o.width)
        holes.emplace_back(o.bottom, o.bottom + o.height);
    std::sort(holes.begin(), holes.end());
    double z = 0;
    for (const auto& [za, zb] : holes) {
      if (za - z > 1e-9) out.push_back({Eigen::Vector3d(x0, ya, z), Eigen::Vector3d(x1, yb, za)});
      z = std::max(z, zb);
    }
    if (board_height - z > 1e-9)
      out.push_back({Eigen::Vector3d(x0, ya, z), Eigen::Vector3d(x1, yb, board_height)});
  }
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
  const Fields top(root, "scene " + source, {"boxes", "gates", "floor", "texture_seed", "sky"});
  Scene scene;
  if (const YAML::Node sky = root["sky"]) {
    const std::string name = sky.IsScalar() ? sky.as<std::string>() : std::string("(not a word)");
    const std::optional<Sky> s = sky_from_name(name);
    if (!s) throw InputError("scene " + source + ".sky = " + name + " (expected plain or textured)");
    scene.sky = *s;
  }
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
      const Fields f(
          gates[i], "scene " + source + ".gates[" + std::to_string(i) + "]",
          {"x", "thickness", "board_width", "board_height", "board_center_y", "opening_width",
           "opening_height", "opening_center_y", "opening_bottom", "openings"});
      Gate g;
      const double zero = 0.0;
      g.x = f.number("x");
      g.thickness = f.number("thickness");
      g.board_width = f.number("board_width");
      g.board_height = f.number("board_height");
      g.board_center_y = f.number("board_center_y", &zero);
      const std::string& w = f.where();
      g.openings.clear();
      const YAML::Node list = gates[i]["openings"];
      const bool single = gates[i]["opening_width"] || gates[i]["opening_height"] ||
                          gates[i]["opening_center_y"] || gates[i]["opening_bottom"];
      if (list && single)
        throw InputError(w + ": both openings and opening_* keys (give one or the other)");
      if (list) {
        if (!list.IsSequence()) throw InputError(w + ".openings: expected a list");
        for (std::size_t k = 0; k < list.size(); ++k) {
          const Fields o(list[k], w + ".openings[" + std::to_string(k) + "]",
                         {"width", "height", "center_y", "bottom"});
          Opening op;
          op.width = o.number("width");
          op.height = o.number("height");
          op.center_y = o.number("center_y");
          op.bottom = o.number("bottom", &zero);
          g.openings.push_back(op);
        }
      } else {
        Opening op;
        op.width = f.number("opening_width");
        op.height = f.number("opening_height");
        op.center_y = f.number("opening_center_y");
        op.bottom = f.number("opening_bottom");
        g.openings.push_back(op);
      }
      require(g.thickness > 0, w, "thickness", g.thickness, "> 0");
      require(g.board_width > 0, w, "board_width", g.board_width, "> 0");
      require(g.board_height > 0, w, "board_height", g.board_height, "> 0");
      for (std::size_t k = 0; k < g.openings.size(); ++k) {
        const Opening& op = g.openings[k];
        const std::string ow = list ? w + ".openings[" + std::to_string(k) + "]" : w;
        const std::string pre = list ? "" : "opening_";
        require(op.width >= 0, ow, pre + "width", op.width, ">= 0");
        require(op.height >= 0, ow, pre + "height", op.height, ">= 0");
        require(op.bottom >= 0, ow, pre + "bottom", op.bottom, ">= 0");
        require(op.bottom + op.height <= g.board_height + 1e-9, ow, pre + "height", op.height,
                "an opening inside the board: bottom + height <= board_height");
        require(
            std::abs(op.center_y - g.board_center_y) + 0.5 * op.width <= 0.5 * g.board_width + 1e-9,
            ow, pre + "width", op.width, "an opening inside the board's width");
        for (std::size_t m = 0; m < k; ++m) {
          const Opening& q = g.openings[m];
          const bool across =
              std::abs(op.center_y - q.center_y) < 0.5 * (op.width + q.width) - 1e-9;
          const bool up =
              op.bottom < q.bottom + q.height - 1e-9 && q.bottom < op.bottom + op.height - 1e-9;
          if (across && up)
            throw InputError(ow + ": overlaps openings[" + std::to_string(m) +
                             "] (openings must not overlap)");
        }
      }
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
  out << "sky: " << sky_name(s.sky) << "\n";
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
        << ", board_height: " << g.board_height << ", board_center_y: " << g.board_center_y;
    if (g.openings.size() == 1) {
      const Opening& o = g.openings[0];
      out << ", opening_width: " << o.width << ", opening_height: " << o.height
          << ", opening_center_y: " << o.center_y << ", opening_bottom: " << o.bottom;
    } else {
      out << ", openings: [";
      for (std::size_t k = 0; k < g.openings.size(); ++k) {
        const Opening& o = g.openings[k];
        out << (k ? ", " : "") << "{width: " << o.width << ", height: " << o.height
            << ", center_y: " << o.center_y << ", bottom: " << o.bottom << "}";
      }
      out << "]";
    }
    out << "}\n";
  }
  return out.str();
}

Scene paper_gate_scene() {
  Scene s;
  Gate g;
  g.x = 4.0;
  g.openings = {Opening{1.0, 1.2, 0.0, 0.0}};
  s.gates.push_back(g);
  g.x = 7.0;
  g.openings = {Opening{0.8, 1.6, 0.0, 0.0}};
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
