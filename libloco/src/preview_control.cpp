#include "gridwalk/loco/preview_control.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <map>

#include "gridwalk/core/error.hpp"

namespace gridwalk::loco {
namespace {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;

struct CartModel {
  Mat3 A;
  Vec3 B;
  explicit CartModel(double dt) {
    A << 1, dt, dt * dt / 2, 0, 1, dt, 0, 0, 1;
    B << dt * dt * dt / 6, dt * dt / 2, dt;
  }
};

// Kajita's preview servo for one height: the system augmented with the integrated ZMP error,
// the discrete Riccati equation solved by iteration, then the preview gains.
struct FixedGains {
  double gi = 0;           // on the integrated error
  Eigen::RowVector3d gx;   // on the state
  std::vector<double> gp;  // on the future references, j = 1..N
};

// The servo system for the output row C: the state augmented with the integrated ZMP error.
void augmented(const CartModel& m, const Eigen::RowVector3d& C, Eigen::Matrix4d* A,
               Eigen::Vector4d* B) {
  *A = Eigen::Matrix4d::Zero();
  (*A)(0, 0) = 1;
  A->block<1, 3>(0, 1) = C * m.A;
  A->block<3, 3>(1, 1) = m.A;
  (*B)(0) = C * m.B;
  B->tail<3>() = m.B;
}

// The stationary solution of the discrete Riccati equation of the servo system for output C.
Eigen::Matrix4d stationary_riccati(const CartModel& m, const Eigen::RowVector3d& C,
                                   const PreviewOptions& o) {
  Eigen::Matrix4d A;
  Eigen::Vector4d B;
  augmented(m, C, &A, &B);
  Eigen::Matrix4d Q = Eigen::Matrix4d::Zero();
  Q(0, 0) = o.q;
  Eigen::Matrix4d P = Q;
  for (int it = 0; it < 50000; ++it) {  // value iteration to the stationary solution
    const double s = o.r + B.dot(P * B);
    const Eigen::Matrix4d next =
        A.transpose() * P * A - (A.transpose() * P * B) * (B.transpose() * P * A) / s + Q;
    const double change = (next - P).cwiseAbs().maxCoeff();
    P = 0.5 * (next + next.transpose());
    if (change < 1e-13 * std::max(1.0, P.cwiseAbs().maxCoeff())) break;
  }
  return P;
}

FixedGains fixed_gains(const CartModel& m, double z, const PreviewOptions& o, int n) {
  const Eigen::RowVector3d C(1, 0, -z / o.gravity);
  Eigen::Matrix4d A;
  Eigen::Vector4d B;
  augmented(m, C, &A, &B);
  const Eigen::Matrix4d P = stationary_riccati(m, C, o);
  const double s = o.r + B.dot(P * B);
  const Eigen::RowVector4d K = (B.transpose() * P * A) / s;
  FixedGains g;
  g.gi = K(0);
  g.gx = K.tail<3>();
  const Eigen::Matrix4d Ac = A - B * K;
  Eigen::Vector4d I = Eigen::Vector4d::Zero();
  I(0) = 1;
  Eigen::Vector4d X = -Ac.transpose() * P * I;
  g.gp.resize(n);
  g.gp[0] = -g.gi;
  for (int j = 1; j < n; ++j) {
    g.gp[j] = B.dot(X) / s;
    X = Ac.transpose() * X;
  }
  return g;
}

}  // namespace

const char* preview_model_name(PreviewModel m) {
  switch (m) {
    case PreviewModel::kFixedGains:
      return "fixed";
    case PreviewModel::kRescheduled:
      return "rescheduled";
    case PreviewModel::kTimeVarying:
      return "time-varying";
  }
  return "?";
}

void PreviewOptions::validate() const {
  FieldErrors e;
  if (!(dt > 0 && dt <= 0.1)) e.add("dt", format_number(dt), "0 to 0.1 s");
  if (!(preview_s >= dt && preview_s <= 10))
    e.add("preview", format_number(preview_s), "dt to 10 s");
  if (!(q > 0) || !std::isfinite(q)) e.add("Q", format_number(q), "> 0");
  if (!(r > 0) || !std::isfinite(r)) e.add("R", format_number(r), "> 0");
  if (!(gravity > 0)) e.add("gravity", format_number(gravity), "> 0");
  e.throw_if_any("bad preview control options");
}

std::vector<CartState> run_preview_control(const PreviewOptions& o,
                                           const std::vector<Eigen::Vector2d>& ref,
                                           const std::vector<double>& z,
                                           const std::vector<double>& zdd,
                                           const CartState* initial) {
  o.validate();
  const std::size_t K = ref.size();
  if (K == 0 || z.size() != K || zdd.size() != K) {
    throw InputError("preview control: " + std::to_string(K) + " ZMP samples, " +
                     std::to_string(z.size()) + " heights, " + std::to_string(zdd.size()) +
                     " height accelerations (expected equal, > 0)");
  }
  for (std::size_t k = 0; k < K; ++k) {
    if (!(z[k] > 0) || !std::isfinite(zdd[k]) || !(o.gravity + zdd[k] > 0)) {
      throw InputError("preview control: height " + format_number(z[k]) + " m, z'' " +
                       format_number(zdd[k]) + " m/s^2 at sample " + std::to_string(k) +
                       " (expected z > 0 and g + z'' > 0)");
    }
  }
  const int N = std::max(1, static_cast<int>(std::lround(o.preview_s / o.dt)));
  const CartModel m(o.dt);
  auto at = [&](const auto& v, std::size_t i) { return v[std::min(i, K - 1)]; };
  std::vector<CartState> out(K);
  CartState s;
  s.x = Vec3(ref[0].x(), 0, 0);
  s.y = Vec3(ref[0].y(), 0, 0);
  if (initial) s = *initial;

  if (o.model == PreviewModel::kTimeVarying) {
    // Kajita's cost, q e^2 + r (du)^2 with e_k = C_k x_k - r_k, on the exact time-varying
    // output C_k = [1, 0, -z_k / (g + z''_k)]. The state is Z = (x, u_prev) and the input the
    // change of jerk du, so that every instant's ZMP error is penalised. At every sample a backward
    // Riccati recursion over the preview window gives the first input (receding horizon):
    // V_i(Z) = Z' P_i Z + 2 h_i' Z. Past the window the height and the reference are taken as
    // constant: the tail's exact cost is (Z - Z*)' P_inf (Z - Z*), Z* = (r, 0, 0, 0), with the
    // stationary P_inf of that height.
    using Mat4 = Eigen::Matrix4d;
    using Vec4 = Eigen::Vector4d;
    Mat4 F = Mat4::Zero();
    F.block<3, 3>(0, 0) = m.A;
    F.block<3, 1>(0, 3) = m.B;
    F(3, 3) = 1;
    Vec4 G;
    G.head<3>() = m.B;
    G(3) = 1;
    auto H = [&](std::size_t i) {
      Eigen::RowVector4d h = Eigen::RowVector4d::Zero();
      h(0) = 1;
      h(2) = -at(z, i) / (o.gravity + at(zdd, i));
      return h;
    };
    auto stationary = [&](const Eigen::RowVector4d& Hn) {
      const Mat4 Qn = Hn.transpose() * o.q * Hn;
      Mat4 P = Qn;
      for (int it = 0; it < 50000; ++it) {
        const Vec4 PG = P * G;
        const Mat4 next = Qn + F.transpose() * P * F -
                          (F.transpose() * PG) * (PG.transpose() * F) / (o.r + G.dot(PG));
        const double change = (next - P).cwiseAbs().maxCoeff();
        P = 0.5 * (next + next.transpose());
        if (change < 1e-13 * std::max(1.0, P.cwiseAbs().maxCoeff())) break;
      }
      return P;
    };
    std::map<long, Mat4> tails;  // P_inf by the window end's effective height, 0.1 mm steps
    // Where the height is the same over the whole window (walking at one height, standing), the
    // recursion keeps P at its stationary value for that height: the feedback is the stationary
    // one and the preview a fixed weighting of the window's references. Those are computed once
    // per height (a window's N recursion steps become N products).
    struct Steady {
      Eigen::RowVector4d Kfb;
      std::vector<double> c;  // kx = sum_i c[i - 1] r_x(k + i), i = 1..N
    };
    std::map<double, Steady> steady;
    auto steady_for = [&](const Eigen::RowVector4d& Hc) -> const Steady& {
      auto it = steady.find(Hc(2));
      if (it != steady.end()) return it->second;
      Steady st;
      const Mat4 P = stationary(Hc);
      const Vec4 PG = P * G;
      const double denom = o.r + G.dot(PG);
      st.Kfb = (PG.transpose() * F) / denom;
      const Mat4 Acl = F - G * st.Kfb;
      st.c.resize(static_cast<std::size_t>(N));
      // c_i = G' (Acl')^(i-1) (-H' q) / denom for i < N; c_N = G' (Acl')^(N-1) (-P e1) / denom.
      Eigen::RowVector4d gA = G.transpose() / denom;  // G' (Acl')^(i-1), as a row
      for (int i = 1; i <= N; ++i) {
        st.c[static_cast<std::size_t>(i - 1)] =
            i < N ? gA.dot(-Hc.transpose() * o.q) : gA.dot(-P * Vec4(1, 0, 0, 0));
        gA = gA * Acl.transpose();
      }
      return steady.emplace(Hc(2), std::move(st)).first->second;
    };
    double ux_prev = s.jerk.x(), uy_prev = s.jerk.y();
    for (std::size_t k = 0; k < K; ++k) {
      const Eigen::RowVector4d Hn = H(k + N);
      bool constant = true;
      for (int i = 1; i < N && constant; ++i) constant = H(k + i)(2) == Hn(2);
      if (constant) {
        const Steady& st = steady_for(Hn);
        double kx = 0, ky = 0;
        for (int i = 1; i <= N; ++i) {
          const Eigen::Vector2d r = at(ref, k + i);
          kx += st.c[static_cast<std::size_t>(i - 1)] * r.x();
          ky += st.c[static_cast<std::size_t>(i - 1)] * r.y();
        }
        out[k] = s;
        const Vec4 Zx(s.x[0], s.x[1], s.x[2], ux_prev), Zy(s.y[0], s.y[1], s.y[2], uy_prev);
        const double ux = ux_prev - st.Kfb.dot(Zx) - kx, uy = uy_prev - st.Kfb.dot(Zy) - ky;
        s.x = m.A * s.x + m.B * ux;
        s.y = m.A * s.y + m.B * uy;
        ux_prev = ux;
        uy_prev = uy;
        s.jerk = Eigen::Vector2d(ux, uy);
        continue;
      }
      const long key = std::lround(-Hn(2) * o.gravity * 1e4);
      auto tail = tails.find(key);
      if (tail == tails.end()) {
        Eigen::RowVector4d Hk = Eigen::RowVector4d::Zero();
        Hk(0) = 1;
        Hk(2) = -key * 1e-4 / o.gravity;
        tail = tails.emplace(key, stationary(Hk)).first;
      }
      Mat4 P = tail->second;
      const Eigen::Vector2d r_end = at(ref, k + N);
      Vec4 hx = -P * Vec4(r_end.x(), 0, 0, 0), hy = -P * Vec4(r_end.y(), 0, 0, 0);
      Eigen::RowVector4d Kfb = Eigen::RowVector4d::Zero();
      double kx = 0, ky = 0;
      for (int i = N - 1; i >= 0; --i) {
        const Vec4 PG = P * G;
        const double denom = o.r + G.dot(PG);
        Kfb = (PG.transpose() * F) / denom;
        kx = G.dot(hx) / denom;
        ky = G.dot(hy) / denom;
        if (i == 0) break;  // Z_0 is the current state: no cost to add
        const Mat4 Acl = F - G * Kfb;
        const Eigen::RowVector4d Hi = H(k + i);
        const Eigen::Vector2d r = at(ref, k + i);
        hx = -Hi.transpose() * (o.q * r.x()) + Acl.transpose() * hx;
        hy = -Hi.transpose() * (o.q * r.y()) + Acl.transpose() * hy;
        const Mat4 Pn = Hi.transpose() * o.q * Hi + F.transpose() * P * Acl;
        P = 0.5 * (Pn + Pn.transpose());
      }
      out[k] = s;
      const Vec4 Zx(s.x[0], s.x[1], s.x[2], ux_prev), Zy(s.y[0], s.y[1], s.y[2], uy_prev);
      const double ux = ux_prev - Kfb.dot(Zx) - kx, uy = uy_prev - Kfb.dot(Zy) - ky;
      s.x = m.A * s.x + m.B * ux;
      s.y = m.A * s.y + m.B * uy;
      ux_prev = ux;
      uy_prev = uy;
      s.jerk = Eigen::Vector2d(ux, uy);
    }
    return out;
  }

  // Kajita's preview servo: u = -Gi sum(e) - Gx x - sum_j Gp(j) r(k + j).
  std::map<long, FixedGains> cache;  // gains by height in 0.1 mm steps
  auto gains_for = [&](double height) -> const FixedGains& {
    const long key = std::lround(height * 1e4);
    auto it = cache.find(key);
    if (it == cache.end()) it = cache.emplace(key, fixed_gains(m, key * 1e-4, o, N)).first;
    return it->second;
  };
  double ex = s.error_sum.x(), ey = s.error_sum.y();
  for (std::size_t k = 0; k < K; ++k) {
    const FixedGains& g = gains_for(o.model == PreviewModel::kFixedGains ? z[0] : z[k]);
    const double zc = o.model == PreviewModel::kFixedGains ? z[0] : z[k];
    const Eigen::RowVector3d C(1, 0, -zc / o.gravity);
    out[k] = s;
    ex += C.dot(s.x) - ref[k].x();
    ey += C.dot(s.y) - ref[k].y();
    double px = 0, py = 0;
    for (int j = 1; j <= N; ++j) {
      px += g.gp[j - 1] * at(ref, k + j).x();
      py += g.gp[j - 1] * at(ref, k + j).y();
    }
    const double ux = -g.gi * ex - g.gx.dot(s.x) - px, uy = -g.gi * ey - g.gx.dot(s.y) - py;
    s.x = m.A * s.x + m.B * ux;
    s.y = m.A * s.y + m.B * uy;
    s.jerk = Eigen::Vector2d(ux, uy);
    s.error_sum = Eigen::Vector2d(ex, ey);
  }
  return out;
}

double max_zmp_error(const std::vector<CartState>& states, const std::vector<Eigen::Vector2d>& ref,
                     const std::vector<double>& z, const std::vector<double>& zdd, double g) {
  double worst = 0;
  for (std::size_t k = 0; k < states.size(); ++k) {
    const double px = cart_table_zmp(states[k].x[0], states[k].x[2], z[k], zdd[k], g);
    const double py = cart_table_zmp(states[k].y[0], states[k].y[2], z[k], zdd[k], g);
    worst = std::max(worst, std::hypot(px - ref[k].x(), py - ref[k].y()));
  }
  return worst;
}

}  // namespace gridwalk::loco
