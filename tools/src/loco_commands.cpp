// gridwalk pattern.
#include <cmath>
#include <iomanip>
#include <memory>
#include <sstream>

#include "cli_util.hpp"
#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/loco/pattern_generator.hpp"
#include "gridwalk/loco/robot_model.hpp"
#include "gridwalk/loco/walk_plan.hpp"

namespace gridwalk::tools {
namespace {

using namespace gridwalk::loco;

struct PatternArgs {
  std::string steps, out, robot, model = "time-varying";
  bool no_compensation = false;
};

PreviewModel parse_model(const std::string& text) {
  if (text == "time-varying") return PreviewModel::kTimeVarying;
  if (text == "fixed") return PreviewModel::kFixedGains;
  if (text == "rescheduled") return PreviewModel::kRescheduled;
  throw InputError("preview-model = " + text + " (expected time-varying, fixed or rescheduled)");
}

std::string pattern_csv_header(const RobotModel& model) {
  std::ostringstream out;
  out << std::setprecision(9);
  out << "t,base_x,base_y,base_z,base_qx,base_qy,base_qz,base_qw";
  for (const JointInfo& j : model.joints()) out << ',' << j.name;
  out << ",com_x,com_y,com_z,com_plan_x,com_plan_y,com_plan_z,zmp_ref_x,zmp_ref_y,zmp_cart_x,zmp_"
         "cart_y,"
         "zmp_multibody_x,zmp_multibody_y,support_margin_m,support\n";
  return out.str();
}

int run_pattern(const PatternArgs& a) {
  const WalkPlan plan = load_walk_plan(a.steps);
  if (a.out.size() < 4 || a.out.substr(a.out.size() - 4) != ".csv")
    throw InputError("--out = " + a.out + " (expected a .csv file)");
  RobotModel model = RobotModel::load(a.robot.empty() ? default_robot_path() : a.robot);
  PatternOptions o;
  o.preview.model = parse_model(a.model);
  o.com_compensation = !a.no_compensation;
  PatternGenerator generator(model, o);
  const double t0 = now_s();
  const Pattern pattern = generator.generate(plan);
  const double compute_ms = 1000 * (now_s() - t0);
  const double t1 = now_s();
  const MultibodyZmp mb = multibody_zmp(model, pattern, generator.sole());
  const double evaluation_ms = 1000 * (now_s() - t1);

  // The other preview models on the same references, for comparison.
  nlohmann::json by_model;
  for (PreviewModel m :
       {PreviewModel::kFixedGains, PreviewModel::kRescheduled, PreviewModel::kTimeVarying}) {
    if (m == o.preview.model) {
      by_model[preview_model_name(m)] = pattern.zmp_error_max_m;
      continue;
    }
    std::vector<Eigen::Vector2d> ref;
    std::vector<double> z, zdd;
    for (const PatternSample& s : pattern.samples) {
      ref.push_back(s.zmp_ref);
      z.push_back(s.z);
      zdd.push_back(s.zdd);
    }
    PreviewOptions po = o.preview;
    po.model = m;
    by_model[preview_model_name(m)] =
        max_zmp_error(run_preview_control(po, ref, z, zdd), ref, z, zdd, po.gravity);
  }

  const std::string csv = pattern_csv_header(model);
  std::ostringstream rows;
  rows << std::setprecision(9);
  const double g = o.preview.gravity;
  for (std::size_t k = 0; k < pattern.samples.size(); ++k) {
    const PatternSample& s = pattern.samples[k];
    const Eigen::Quaterniond q(s.posture.X_WB.linear());
    const Eigen::Vector3d b = s.posture.X_WB.translation();
    rows << s.t << ',' << b.x() << ',' << b.y() << ',' << b.z() << ',' << q.x() << ',' << q.y()
         << ',' << q.z() << ',' << q.w();
    for (int j = 0; j < model.num_joints(); ++j) rows << ',' << s.posture.q[j];
    model.set_posture(s.posture);
    const Eigen::Vector3d c = model.com();
    rows << ',' << c.x() << ',' << c.y() << ',' << c.z() << ',' << s.com_plan.x[0] << ','
         << s.com_plan.y[0] << ',' << s.z << ',' << s.zmp_ref.x() << ',' << s.zmp_ref.y() << ','
         << cart_table_zmp(s.com_plan.x[0], s.com_plan.x[2], s.z, s.zdd, g) << ','
         << cart_table_zmp(s.com_plan.y[0], s.com_plan.y[2], s.z, s.zdd, g) << ',' << mb.zmp[k].x()
         << ',' << mb.zmp[k].y() << ',' << mb.margin[k] << ','
         << (s.support == Support::kDouble ? "double"
             : s.support == Support::kLeft ? "left"
                                           : "right")
         << '\n';
  }
  write_bytes_atomically(a.out, csv + rows.str());
  print_json({{"steps", a.steps},
              {"out", a.out},
              {"robot", model.source()},
              {"samples", pattern.samples.size()},
              {"dt_s", pattern.dt},
              {"duration_s", pattern.samples.back().t},
              {"preview_model", preview_model_name(o.preview.model)},
              {"com_compensation", o.com_compensation},
              {"zmp_error_max_m", pattern.zmp_error_max_m},
              {"zmp_error_max_m_by_preview_model", by_model},
              {"multibody_zmp_error_max_m", mb.error_max_m},
              {"min_support_margin_m", mb.min_margin_m},
              {"compute_ms", compute_ms},
              {"evaluation_ms", evaluation_ms}});
  return 0;
}

}  // namespace

void add_loco_commands(CLI::App& app) {
  auto a = std::make_shared<PatternArgs>();
  CLI::App* sub = app.add_subcommand(
      "pattern", "the whole-body walking pattern of a step file, checked on the multibody model");
  sub->add_option("--steps", a->steps, "step file (YAML)")->required();
  sub->add_option("--out", a->out, "whole-body trajectory at 5 ms (CSV)")->required();
  sub->add_option("--robot", a->robot, "robot URDF (default: the project's gridwalker)");
  sub->add_option("--preview-model", a->model, "time-varying, fixed or rescheduled")
      ->capture_default_str();
  sub->add_flag("--no-compensation", a->no_compensation,
                "do not compensate the upper body's CoM shift");
  set_command(sub, [a] { return run_pattern(*a); });
}

}  // namespace gridwalk::tools
