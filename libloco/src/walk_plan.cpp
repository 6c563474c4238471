#include "gridwalk/loco/walk_plan.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "yaml_node.hpp"

namespace gridwalk::loco {
using detail::Node;

namespace {
WalkPlan parse_root(const YAML::Node& root, const std::string& source);
}  // namespace

WalkPlan parse_walk_plan(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError("step file " + source + ": not YAML (line " + std::to_string(e.mark.line + 1) +
                     ": " + e.msg + ")");
  }
  if (!root || root.IsNull()) throw InputError("step file " + source + " is empty");
  try {
    return parse_root(root, source);
  } catch (const YAML::Exception& e) {
    // A value of the wrong kind (a list where a word belongs, say) deep in the file.
    throw InputError("step file " + source + ": line " + std::to_string(e.mark.line + 1) + ": " +
                     e.msg);
  }
}

namespace {

WalkPlan parse_root(const YAML::Node& root, const std::string& source) {
  const Node top(root, "step file " + source,
                 {"start", "defaults", "steps", "motions", "stand_before", "stand_after",
                  "step_height", "view_control"});
  WalkPlan plan;
  plan.stand_before_s = top.positive("stand_before", plan.stand_before_s, true);
  plan.stand_after_s = top.positive("stand_after", plan.stand_after_s, true);
  plan.step_height = top.positive("step_height", plan.step_height, true);
  if (top.has("view_control")) {
    const YAML::Node v = root["view_control"];
    bool on = true;
    if (!v.IsScalar() || !YAML::convert<bool>::decode(v, on))
      throw InputError(top.where() + ".view_control: expected true or false");
    plan.view_control = on;
  }
  if (root["start"]) {
    const Node s(root["start"], top.where() + ".start",
                 {"left", "right", "waist_height", "posture"});
    if (s.has("left")) plan.left_start = s.vector3("left");
    if (s.has("right")) plan.right_start = s.vector3("right");
    if (s.has("waist_height")) plan.waist_height = s.positive("waist_height", 0);
    plan.posture = s.joints("posture");
  }
  double ss = 0.7, ds = 0.1;
  if (root["defaults"]) {
    const Node d(root["defaults"], top.where() + ".defaults", {"single_support", "double_support"});
    ss = d.positive("single_support", ss);
    ds = d.positive("double_support", ds);
  }
  const YAML::Node steps = root["steps"];
  if (!steps) throw InputError(top.where() + ".steps: missing");
  if (!steps.IsSequence()) throw InputError(top.where() + ".steps (expected a list)");
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const Node n(steps[i], top.where() + ".steps[" + std::to_string(i) + "]",
                 {"foot", "to", "waist_height", "single_support", "double_support", "upper_body"});
    StepSpec st;
    if (!n.has("foot")) throw InputError(n.where() + ".foot: missing");
    if (!steps[i]["foot"].IsScalar())
      throw InputError(n.where() + ".foot (expected left or right)");
    const std::string foot = steps[i]["foot"].as<std::string>();
    if (foot == "left")
      st.foot = Foot::kLeft;
    else if (foot == "right")
      st.foot = Foot::kRight;
    else
      throw InputError(n.where() + ".foot = " + foot + " (expected left or right)");
    st.to = n.vector3("to");
    st.waist_height =
        n.has("waist_height") ? n.positive("waist_height", 0) : -1;  // -1: keep the previous
    st.single_support_s = n.positive("single_support", ss);
    st.double_support_s = n.positive("double_support", ds);
    st.upper_body = n.joints("upper_body");
    plan.steps.push_back(st);
  }
  if (const YAML::Node motions = root["motions"]) {
    if (!motions.IsSequence()) throw InputError(top.where() + ".motions (expected a list)");
    for (std::size_t i = 0; i < motions.size(); ++i) {
      const Node n(motions[i], top.where() + ".motions[" + std::to_string(i) + "]",
                   {"start", "duration", "joints"});
      UpperBodyMotion m;
      m.start_s = n.positive("start", 0, true);
      m.duration_s = n.positive("duration", 1);
      m.joints = n.joints("joints");
      if (m.joints.empty()) throw InputError(n.where() + ".joints: missing");
      plan.motions.push_back(m);
    }
  }
  return plan;
}

}  // namespace

WalkPlan load_walk_plan(const std::string& path) { return parse_walk_plan(read_file(path), path); }

}  // namespace gridwalk::loco
