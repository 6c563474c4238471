#include "gridwalk/loco/view_control.hpp"

#include <cmath>

#include "gridwalk/core/error.hpp"

namespace gridwalk::loco {

ViewDirection view_direction(double H, double Hc, double theta) {
  FieldErrors e;
  if (!(H > 0) || !std::isfinite(H)) e.add("H", format_number(H), "> 0");
  if (!(Hc > 0 && Hc < H)) e.add("H_c", format_number(Hc), "between 0 and H");
  if (!(theta > 0 && theta < M_PI / 2)) e.add("theta", format_number(theta), "0 to pi/2 rad");
  e.throw_if_any("view direction");
  // Eq. 9: tan(theta_l) from tan(theta_l) = H_c / D and tan(theta - theta_l) = (H - H_c) / D.
  const double t = std::tan(theta);
  const double tan_l = (-H + std::sqrt(H * H + 4 * Hc * (H - Hc) * t * t)) / (2 * (H - Hc) * t);
  ViewDirection v;
  v.theta_l = std::atan(tan_l);
  v.distance = Hc / tan_l;
  v.neck_pitch = v.theta_l - theta / 2;  // eq. 10
  return v;
}

}  // namespace gridwalk::loco
