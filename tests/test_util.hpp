#pragma once
/// \file
/// Shared helpers of the kinematics and dynamics tests: a seeded random generator, central finite
/// differences, a sampler of regular Delta configurations, and an *independent* implementation of
/// the geometry of SPEC.md §2 (written from the thesis's definitions, not from the library's
/// code), used as the reference.
#include <Eigen/Dense>
#include <array>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <type_traits>

#include "mpm/kinematics/kinematics.hpp"
#include "mpm/model/model.hpp"

namespace mpm_test {

constexpr double kPi = 3.14159265358979323846;

// ------------------------------------------------------------------------------------------
// Random numbers: always seeded, so every run sees the same samples.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : gen_(seed) {}
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(gen_); }
  Eigen::Vector3d uniform3(double lo, double hi) { return {uniform(lo, hi), uniform(lo, hi), uniform(lo, hi)}; }
  // Component i uniform in [lo_i, hi_i], drawn in the order 0, 1, 2.
  Eigen::Vector3d uniform3(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) v[i] = uniform(lo[i], hi[i]);
    return v;
  }
  template <int N>
  Eigen::Matrix<double, N, 1> uniformN(double lo, double hi) {
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v[i] = uniform(lo, hi);
    return v;
  }

 private:
  std::mt19937_64 gen_;
};

// ------------------------------------------------------------------------------------------
// Central finite differences (fourth-order five-point stencil):
//   f'(x) ≈ (-f(x+2h) + 8 f(x+h) - 8 f(x-h) + f(x-2h)) / (12 h), truncation O(h^4).
template <class F>
auto central_diff(F&& f, double h) {
  using T = std::decay_t<decltype(f(0.0))>;
  const T fm2 = f(-2 * h), fm1 = f(-h), fp1 = f(h), fp2 = f(2 * h);
  const T out = (fm2 - fp2 + 8.0 * (fp1 - fm1)) / (12.0 * h);
  return out;
}
// Plain scalar version.
template <class F>
double central_diff_scalar(F&& f, double h) {
  return (f(-2 * h) - 8.0 * f(-h) + 8.0 * f(h) - f(2 * h)) / (12.0 * h);
}

// Relative error |x - ref| / max(|ref|, floor) in the Frobenius norm.
template <class A, class B>
double rel_err(const A& x, const B& ref, double floor = 1e-12) {
  return (x - ref).norm() / std::max(ref.norm(), floor);
}

// v in scientific notation with `digits` digits after the point (for RecordProperty).
inline std::string sci(double v, int digits) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*e", digits, v);
  return buf;
}

// ------------------------------------------------------------------------------------------
// Configurations.
inline mpm::Vector5 make_q(double l, double r, const Eigen::Vector3d& th) {
  mpm::Vector5 q;
  q << l, r, th;
  return q;
}

inline mpm::BasePose random_base(Rng& rng) { return {rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-kPi, kPi)}; }

// Full kinematic analysis at (base, q): FK, J, derivatives, indices; false if FK fails.
inline bool analyse(const mpm::Model& m, mpm::Data& data, const mpm::BasePose& base, const mpm::Vector5& q) {
  if (mpm::kinematic_analysis(m, data, base, q) != mpm::FkFailure::none) return false;
  mpm::jacobian_derivatives(m, data, base, q);
  return true;
}

// Random well-conditioned, reachable Delta configuration: repeats th = draw() until delta_fk
// assembles at th, near_singular(th, platform) is false, and delta_fk also assembles at the 8
// corners th + (+-margin, +-margin, +-margin) (room for finite-difference stencils). The test
// brings its own draw and its own test of conditioning (the library's delta_jacobians or the
// independent Geo below, with its own thresholds).
template <class Draw, class NearSingular>
Eigen::Vector3d random_regular_theta(const mpm::Model& m, Draw&& draw, NearSingular&& near_singular,
                                     double margin = 1e-2) {
  for (;;) {
    const Eigen::Vector3d th = draw();
    const mpm::DeltaFkResult fk = mpm::delta_fk(m, th);
    if (!fk.ok) continue;
    if (near_singular(th, fk.platform)) continue;
    bool ok = true;
    for (int c = 0; c < 8 && ok; ++c) {
      Eigen::Vector3d d;
      for (int i = 0; i < 3; ++i) d[i] = (c >> i & 1) ? margin : -margin;
      ok = mpm::delta_fk(m, th + d).ok;
    }
    if (ok) return th;
  }
}

// ------------------------------------------------------------------------------------------
// Independent Delta geometry (SPEC.md §2, thesis eq. 3.8–3.11):
//   phi_i = i pi/2 (i = 1..3), e_i = e[cos phi_i, sin phi_i, 0], c_i = u[cos phi_i, sin phi_i, 0],
//   b_i = b[cos th cos phi_i, cos th sin phi_i, sin th], loop closure |p + c_i - e_i - b_i| = a.
struct Geo {
  double a, b, e, u, d, h, r, l_b;
  explicit Geo(const mpm::Model& m)
      : a(m.geometry.a),
        b(m.geometry.b),
        e(m.geometry.e),
        u(m.geometry.u),
        d(m.geometry.d),
        h(m.geometry.h),
        r(m.geometry.r),
        l_b(m.geometry.l_b) {}

  // limb = 0..2 stands for i = 1..3.
  static double phi(int limb) { return (limb + 1) * kPi / 2; }
  Eigen::Vector3d ei(int limb) const { return e * Eigen::Vector3d(std::cos(phi(limb)), std::sin(phi(limb)), 0); }
  Eigen::Vector3d ci(int limb) const { return u * Eigen::Vector3d(std::cos(phi(limb)), std::sin(phi(limb)), 0); }
  Eigen::Vector3d bi(int limb, double th) const {
    return b * Eigen::Vector3d(std::cos(th) * std::cos(phi(limb)), std::cos(th) * std::sin(phi(limb)), std::sin(th));
  }
  Eigen::Vector3d dbi(int limb, double th) const {  // d b_i / d th
    return b * Eigen::Vector3d(-std::sin(th) * std::cos(phi(limb)), -std::sin(th) * std::sin(phi(limb)), std::cos(th));
  }
  // Upper-link vector C_i - B_i = p + c_i - e_i - b_i.
  Eigen::Vector3d link(int limb, const Eigen::Vector3d& p, double th) const {
    return p + ci(limb) - ei(limb) - bi(limb, th);
  }
  // Sphere centre s_i = e_i + b_i - c_i (P lies on the sphere of radius a about it).
  Eigen::Vector3d centre(int limb, double th) const { return ei(limb) + bi(limb, th) - ci(limb); }
  // max_i | |link_i| - a |.
  double loop_residual(const Eigen::Vector3d& p, const Eigen::Vector3d& th) const {
    double m = 0;
    for (int i = 0; i < 3; ++i) m = std::max(m, std::abs(link(i, p, th[i]).norm() - a));
    return m;
  }
  // Differentiating |link_i|^2 = a^2: link_i . pdot = (link_i . db_i/dth) thdot_i, i.e.
  // A pdot = B thdot with A rows link_i^T and B_ii = link_i . db_i.
  Eigen::Matrix3d A(const Eigen::Vector3d& p, const Eigen::Vector3d& th) const {
    Eigen::Matrix3d M;
    for (int i = 0; i < 3; ++i) M.row(i) = link(i, p, th[i]).transpose();
    return M;
  }
  Eigen::Vector3d B(const Eigen::Vector3d& p, const Eigen::Vector3d& th) const {
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) v[i] = link(i, p, th[i]).dot(dbi(i, th[i]));
    return v;
  }
  // Near a singularity: normalised |det A| / a^3 < det_min or min |B_ii| / (a b) < b_min.
  bool near_singular(const Eigen::Vector3d& p, const Eigen::Vector3d& th, double det_min, double b_min) const {
    return std::abs(A(p, th).determinant()) / (a * a * a) < det_min || B(p, th).cwiseAbs().minCoeff() / (a * b) < b_min;
  }
  // Circumcentre and circumradius of the three sphere centres.
  void circle(const Eigen::Vector3d& th, Eigen::Vector3d& cc, double& radius) const {
    const Eigen::Vector3d s0 = centre(0, th[0]), s1 = centre(1, th[1]), s2 = centre(2, th[2]);
    const Eigen::Vector3d a1 = s1 - s0, a2 = s2 - s0, n = a1.cross(a2);
    cc = s0 + (a1.squaredNorm() * a2 - a2.squaredNorm() * a1).cross(n) / (2 * n.squaredNorm());
    const double la = (s1 - s2).norm(), lb = a1.norm(), lc = a2.norm();
    radius = la * lb * lc / (2 * n.norm());  // R = abc / (4 area), area = |n| / 2
  }
  double circumradius(const Eigen::Vector3d& th) const {
    Eigen::Vector3d cc;
    double R;
    circle(th, cc, R);
    return R;
  }
  // Unit normal of the plane of the centres with a positive z component.
  Eigen::Vector3d up_normal(const Eigen::Vector3d& th) const {
    Eigen::Vector3d n = (centre(1, th[1]) - centre(0, th[0])).cross(centre(2, th[2]) - centre(0, th[0]));
    if (n.z() < 0) n = -n;
    return n.normalized();
  }
  // World pose of P: b = [x_m - l_b cos phi, y_m - l_b sin phi, h], p_w = b + R(phi) p.
  Eigen::Vector4d world(double xm, double ym, double ph, const Eigen::Vector3d& p) const {
    const double c = std::cos(ph), s = std::sin(ph);
    return {xm - l_b * c + c * p.x() - s * p.y(), ym - l_b * s + s * p.x() + c * p.y(), h + p.z(), ph};
  }
};

// The sampler of the kinematics tests: th uniform in the joint box of m (drawn th[0], th[1], th[2]),
// the conditioning judged by the independent geometry (Geo::near_singular with the given thresholds).
inline Eigen::Vector3d random_regular_theta_in_limits(const mpm::Model& m, Rng& rng, double det_min, double b_min) {
  const Geo g(m);
  const Eigen::Vector3d lo = m.limits.q_min.tail<3>(), hi = m.limits.q_max.tail<3>();
  return random_regular_theta(
      m, [&] { return rng.uniform3(lo, hi); },
      [&](const Eigen::Vector3d& th, const Eigen::Vector3d& p) { return g.near_singular(p, th, det_min, b_min); });
}

// ------------------------------------------------------------------------------------------
// The unicycle ODE of the differential-drive base, written out from the no-slip conditions:
// left wheel at +d/2, right wheel at -d/2 on Y_M, contact velocities r*qd_L and r*qd_R:
//   v = r (qd_L + qd_R) / 2, omega = r (qd_R - qd_L) / d,
//   xdot = v cos phi, ydot = v sin phi, phidot = omega.
// Rates qd(t) = qd0 + qdd t; classic RK4 with n steps.
inline Eigen::Vector3d rk4_unicycle(double r, double d, const Eigen::Vector3d& start, double qd0L, double qd0R,
                                    double qddL, double qddR, double T, int n) {
  auto f = [&](double t, const Eigen::Vector3d& s) {
    const double wl = qd0L + qddL * t, wr = qd0R + qddR * t;
    const double v = 0.5 * r * (wl + wr), om = r / d * (wr - wl);
    return Eigen::Vector3d(v * std::cos(s[2]), v * std::sin(s[2]), om);
  };
  // Kahan-compensated accumulation of the steps, so that round-off does not grow with n.
  Eigen::Vector3d s = start, comp = Eigen::Vector3d::Zero();
  const double hh = T / n;
  for (int k = 0; k < n; ++k) {
    const double t = k * hh;
    const Eigen::Vector3d k1 = f(t, s);
    const Eigen::Vector3d k2 = f(t + hh / 2, s + hh / 2 * k1);
    const Eigen::Vector3d k3 = f(t + hh / 2, s + hh / 2 * k2);
    const Eigen::Vector3d k4 = f(t + hh, s + hh * k3);
    const Eigen::Vector3d y = hh / 6 * (k1 + 2 * k2 + 2 * k3 + k4) - comp;
    const Eigen::Vector3d sum = s + y;
    comp = (sum - s) - y;
    s = sum;
  }
  return s;
}

// Scalar root of a continuous function by bisection on [lo, hi] with a sign change (or with
// a predicate that is true at lo and false at hi): ~ machine precision in x.
template <class Pred>
double bisect_predicate(Pred&& pred_true_at_lo, double lo, double hi, int iters = 200) {
  for (int k = 0; k < iters; ++k) {
    const double mid = 0.5 * (lo + hi);
    if (mid == lo || mid == hi) break;
    if (pred_true_at_lo(mid))
      lo = mid;
    else
      hi = mid;
  }
  return 0.5 * (lo + hi);
}
template <class F>
double bisect_root(F&& f, double lo, double hi, int iters = 200) {
  const bool neg_lo = f(lo) < 0;
  return bisect_predicate([&](double x) { return (f(x) < 0) == neg_lo; }, lo, hi, iters);
}

}  // namespace mpm_test
