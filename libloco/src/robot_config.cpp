#include "gridwalk/loco/robot_config.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include "gridwalk/core/error.hpp"
#include "yaml_node.hpp"

namespace gridwalk::loco {
namespace {

using detail::Node;

std::string word(const Node& n, const std::string& key, const std::string& fallback) {
  const YAML::Node v = n.yaml()[key];
  if (!v) return fallback;
  if (!v.IsScalar()) throw InputError(n.where() + "." + key + " (expected a name)");
  return v.as<std::string>();
}

LegJoints leg_of(const Node& legs, const std::string& side, const LegJoints& fallback) {
  if (!legs.has(side)) return fallback;
  const Node n(legs.yaml()[side], legs.where() + "." + side, {"joints", "sole", "sole_offset"});
  LegJoints out = fallback;
  if (n.has("joints")) {
    const YAML::Node j = n.yaml()["joints"];
    if (!j.IsSequence())
      throw InputError(n.where() + ".joints (expected a list of six joint names)");
    if (j.size() != 6)
      throw InputError(n.where() + ".joints: " + std::to_string(j.size()) +
                       " joints (a leg needs six, from the root to the foot: three at the hip, "
                       "the knee, two at the ankle)");
    for (std::size_t i = 0; i < 6; ++i) {
      if (!j[i].IsScalar())
        throw InputError(n.where() + ".joints[" + std::to_string(i) + "] (expected a name)");
      out.joints[i] = j[i].as<std::string>();
    }
  }
  out.sole_link = word(n, "sole", out.sole_link);
  if (n.has("sole_offset"))
    out.X_LinkSole = Eigen::Translation3d(n.vector3("sole_offset", "[x, y, z] in m"));
  return out;
}

}  // namespace

RobotConfig RobotConfig::defaults() {
  RobotConfig c;
  c.source = "(defaults)";
  const PatternOptions p;
  const PlannerOptions q;
  c.left_leg = p.left_leg;
  c.right_leg = p.right_leg;
  c.camera_left_link = p.camera_link;
  c.camera_right_link = "CAMERA_R_OPTICAL";
  c.chest_pitch_joint = p.chest_pitch_joint;
  c.chest_yaw_joint = p.chest_yaw_joint;
  c.neck_pitch_joint = p.neck_pitch_joint;
  c.neck_yaw_joint = p.neck_yaw_joint;
  c.standard_upper = p.standard_upper;
  c.folded_arms = q.folded_arms;
  c.lowest_waist_drop_m = q.lowest_waist_drop_m;
  c.lowest_chest_pitch_rad = q.lowest_chest_pitch_rad;
  c.max_step_out_m = q.max_step_out_m;
  // The physics' servo defaults (sim::PhysicsOptions; a test keeps them equal).
  c.kp_leg = 10000;
  c.kd_leg = 100;
  c.kp_body = 600;
  c.kd_body = 12;
  c.stabilizer_gain = 0.5;
  c.stabilizer_damping = 0.05;
  return c;
}

RobotConfig RobotConfig::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("robot configuration " + path + ": cannot be read");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), path);
}

RobotConfig RobotConfig::parse(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError("robot configuration " + source + ": not YAML (line " +
                     std::to_string(e.mark.line + 1) + ": " + e.msg + ")");
  }
  if (!root || root.IsNull()) throw InputError("robot configuration " + source + " is empty");
  RobotConfig c = defaults();
  c.source = source;
  try {
    const std::string where = "robot configuration " + source;
    const Node n(root, where,
                 {"robot", "legs", "cameras", "trunk", "neck", "standard_upper", "folded_arms",
                  "lowest", "steps", "servo", "stabilizer", "soles"});
    if (n.has("legs")) {
      const Node legs(root["legs"], where + ": legs", {"left", "right"});
      c.left_leg = leg_of(legs, "left", c.left_leg);
      c.right_leg = leg_of(legs, "right", c.right_leg);
    }
    // Two names under one key: {left, right} or {pitch, yaw}.
    auto names = [&](const char* key, const char* a, const char* b, std::string* va,
                     std::string* vb) {
      if (!n.has(key)) return;
      const Node t(root[key], where + ": " + key, {a, b});
      *va = word(t, a, *va);
      *vb = word(t, b, *vb);
    };
    if (n.has("cameras")) {
      const Node t(root["cameras"], where + ": cameras",
                   {"left", "right", "width", "height", "vfov_deg", "hfov_deg"});
      c.camera_left_link = word(t, "left", c.camera_left_link);
      c.camera_right_link = word(t, "right", c.camera_right_link);
      const bool w = t.has("width"), h = t.has("height");
      if (w != h) throw InputError(t.where() + ": width and height go together (the images' [px])");
      auto pixels = [&](const char* key) {
        const double v = t.number(key);
        if (!(v >= 16 && v <= 8192 && v == std::floor(v)))
          throw InputError(t.where() + "." + key + " = " + format_number(v) +
                           " (expected a whole number of pixels, 16 to 8192)");
        return static_cast<int>(v);
      };
      if (w) {
        c.camera_width_px = pixels("width");
        c.camera_height_px = pixels("height");
      }
      if (t.has("vfov_deg") && t.has("hfov_deg"))
        throw InputError(t.where() + ": vfov_deg or hfov_deg, not both");
      for (const char* key : {"vfov_deg", "hfov_deg"}) {
        if (!t.has(key)) continue;
        const double v = t.number(key);
        if (!(v > 1 && v < 170))
          throw InputError(t.where() + "." + key + " = " + format_number(v) +
                           " (expected 1 to 170 deg)");
        if (std::string(key) == "vfov_deg") {
          c.camera_vfov_deg = v;
        } else {
          if (!w)
            throw InputError(t.where() +
                             ".hfov_deg needs the images' width and height (the "
                             "vertical field of view is found from them)");
          c.camera_vfov_deg =
              2 * std::atan(std::tan(v * M_PI / 360) * c.camera_height_px / c.camera_width_px) *
              180 / M_PI;
        }
      }
    }
    names("trunk", "pitch", "yaw", &c.chest_pitch_joint, &c.chest_yaw_joint);
    names("neck", "pitch", "yaw", &c.neck_pitch_joint, &c.neck_yaw_joint);
    if (n.has("standard_upper")) c.standard_upper = n.joints("standard_upper");
    if (n.has("folded_arms")) c.folded_arms = n.joints("folded_arms");
    if (n.has("lowest")) {
      const Node l(root["lowest"], where + ": lowest", {"waist_drop", "chest_pitch"});
      c.lowest_waist_drop_m = l.positive("waist_drop", c.lowest_waist_drop_m);
      c.lowest_chest_pitch_rad = l.positive("chest_pitch", c.lowest_chest_pitch_rad, true);
    }
    if (n.has("steps")) {
      const Node st(root["steps"], where + ": steps", {"max_step_out"});
      c.max_step_out_m = st.positive("max_step_out", c.max_step_out_m, true);
    }
    if (n.has("soles")) {
      const Node so(root["soles"], where + ": soles", {"half_size", "stiffness"});
      if (so.has("half_size")) {
        c.sole_half_size = so.vector3("half_size", "[x, y, z] in m");
        if (!(c.sole_half_size.minCoeff() > 0))
          throw InputError(so.where() + ".half_size: every half size must be > 0 m");
      }
      if (so.has("stiffness")) c.sole_stiffness_n_per_m = so.positive("stiffness", 0);
    }
    if (n.has("servo")) {
      const Node s(root["servo"], where + ": servo", {"kp_leg", "kd_leg", "kp_body", "kd_body"});
      c.kp_leg = s.positive("kp_leg", c.kp_leg);
      c.kd_leg = s.positive("kd_leg", c.kd_leg);
      c.kp_body = s.positive("kp_body", c.kp_body);
      c.kd_body = s.positive("kd_body", c.kd_body);
    }
    if (n.has("stabilizer")) {
      const Node s(root["stabilizer"], where + ": stabilizer", {"gain", "damping"});
      c.stabilizer_gain = s.positive("gain", c.stabilizer_gain);
      c.stabilizer_damping = s.positive("damping", c.stabilizer_damping);
    }
  } catch (const YAML::Exception& e) {
    throw InputError("robot configuration " + source + ": line " + std::to_string(e.mark.line + 1) +
                     ": " + e.msg);
  }
  return c;
}

void RobotConfig::check(const RobotModel& model) const {
  FieldErrors e;
  const std::string robot = model.source();
  auto joint = [&](const std::string& field, const std::string& name, bool optional) {
    if (name.empty() && optional) return;
    if (model.joint_index(name) < 0) e.add(field, name, "a joint of " + robot);
  };
  auto link = [&](const std::string& field, const std::string& name) {
    if (model.link_index(name) < 0) e.add(field, name, "a link of " + robot);
  };
  for (const auto* leg : {&left_leg, &right_leg}) {
    const std::string side = leg == &left_leg ? "legs.left" : "legs.right";
    for (std::size_t i = 0; i < 6; ++i)
      joint(side + ".joints[" + std::to_string(i) + "]", leg->joints[i], false);
    if (!leg->sole_link.empty()) link(side + ".sole", leg->sole_link);
  }
  link("cameras.left", camera_left_link);
  link("cameras.right", camera_right_link);
  joint("trunk.pitch", chest_pitch_joint, true);
  joint("trunk.yaw", chest_yaw_joint, true);
  joint("neck.pitch", neck_pitch_joint, true);
  joint("neck.yaw", neck_yaw_joint, true);
  for (const auto* m : {&standard_upper, &folded_arms}) {
    const std::string field = m == &standard_upper ? "standard_upper." : "folded_arms.";
    for (const auto& [name, v] : *m) {
      const int j = model.joint_index(name);
      if (j < 0) {
        e.add(field + name, format_number(v), "a joint of " + robot);
        continue;
      }
      const JointInfo& info = model.joints()[static_cast<std::size_t>(j)];
      if (v < info.lower || v > info.upper)
        e.add(field + name, format_number(v),
              "within its limits " + format_number(info.lower) + " to " +
                  format_number(info.upper) + " rad");
    }
  }
  e.throw_if_any("robot configuration " + source + " does not fit " + robot);
}

void RobotConfig::apply(PatternOptions* p) const {
  p->left_leg = left_leg;
  p->right_leg = right_leg;
  p->standard_upper = standard_upper;
  p->camera_link = camera_left_link;
  if (camera_vfov_deg > 0) p->camera_vfov_rad = camera_vfov_deg * M_PI / 180;
  if (sole_half_size.minCoeff() > 0) p->sole_half_size = sole_half_size.head<2>();
  p->chest_pitch_joint = chest_pitch_joint;
  p->chest_yaw_joint = chest_yaw_joint;
  p->neck_pitch_joint = neck_pitch_joint;
  p->neck_yaw_joint = neck_yaw_joint;
}

void RobotConfig::apply(PatternOptions* p, const RobotModel& model) const {
  apply(p);
  const double h = PatternGenerator(model, *p).standard_posture_height();
  if (h > 0) p->standard_height_m = std::round(h * 100) / 100;
}

void RobotConfig::apply(PlannerOptions* q) const {
  q->chest_pitch_joint = chest_pitch_joint;
  q->chest_yaw_joint = chest_yaw_joint;
  q->folded_arms = folded_arms;
  q->lowest_waist_drop_m = lowest_waist_drop_m;
  q->lowest_chest_pitch_rad = lowest_chest_pitch_rad;
  q->max_step_out_m = max_step_out_m;
}

}  // namespace gridwalk::loco
