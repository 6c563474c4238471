#pragma once
/// @file
/// ZMP preview control on the cart-table model (Kajita et al. 2003, ref. 24 of the paper), with a
/// centre-of-mass height that changes over time.

#include <Eigen/Core>
#include <vector>

namespace gridwalk::loco {

/// How the controller models the height z of the mass point.
enum class PreviewModel {
  kFixedGains,   //!< gains for one height (the first sample's), as in Kajita 2003
  kRescheduled,  //!< Kajita's gains recomputed for the current height at every sample
  kTimeVarying,  //!< exact finite-horizon LQ with C_k = [1, 0, -z_k / (g + z''_k)] over the preview
};
const char* preview_model_name(PreviewModel m);

struct PreviewOptions {
  double dt = 0.005;       //!< control period T [s]
  double preview_s = 1.6;  //!< preview horizon [s]
  double q = 1.0;          //!< weight of the ZMP error
  double r = 1e-6;         //!< weight of the jerk
  double gravity = 9.81;   //!< [m/s^2]
  PreviewModel model = PreviewModel::kTimeVarying;
  /// @throws InputError naming every bad field.
  void validate() const;
};

/// Position, velocity and acceleration of the mass point along x and y.
struct CartState {
  Eigen::Vector3d x = Eigen::Vector3d::Zero();  //!< [m, m/s, m/s^2]
  Eigen::Vector3d y = Eigen::Vector3d::Zero();
  // The controller's memory at this sample, so that a run can continue from it exactly: the jerk
  // applied up to it (time-varying model) and the summed ZMP error before it (Kajita's servo).
  Eigen::Vector2d jerk = Eigen::Vector2d::Zero();
  Eigen::Vector2d error_sum = Eigen::Vector2d::Zero();
};

/// The ZMP of the cart-table with a moving height: p = c - z / (g + z'') c''.
inline double cart_table_zmp(double c, double cdd, double z, double zdd, double g) {
  return c - z / (g + zdd) * cdd;
}

/// Runs the controller over a whole reference: zmp_ref[k] (x, y) and the height z[k], z''[k] at
/// t = k dt, k = 0..K-1. The preview past the end repeats the last sample. The first state is
/// `initial` (a state an earlier run returned: the run continues it exactly), or at rest above
/// zmp_ref[0]. Returns the mass point's state at every sample.
std::vector<CartState> run_preview_control(const PreviewOptions& options,
                                           const std::vector<Eigen::Vector2d>& zmp_ref,
                                           const std::vector<double>& z,
                                           const std::vector<double>& zdd,
                                           const CartState* initial = nullptr);

/// The largest distance between the reference and the cart-table ZMP of the states (with the true
/// moving height) [m].
double max_zmp_error(const std::vector<CartState>& states,
                     const std::vector<Eigen::Vector2d>& zmp_ref, const std::vector<double>& z,
                     const std::vector<double>& zdd, double gravity);

}  // namespace gridwalk::loco
