#pragma once
/// \file
/// The Delta's position/velocity formulas, templated on the scalar so the double kinematics and
/// the automatically differentiated dynamics share one implementation. Internal header.
#include <Eigen/Dense>
#include <cmath>

#include "mpm/model/model.hpp"

namespace mpm::detail {

// phi_i = i pi/2, i = 1..3, with exact zeros (cos(pi/2) would leave 6e-17).
inline constexpr double kDirX[3] = {0, -1, 0};
inline constexpr double kDirY[3] = {1, 0, -1};

template <class S>
using Vec3 = Eigen::Matrix<S, 3, 1>;
template <class S>
using Mat3 = Eigen::Matrix<S, 3, 3>;

/// Result codes of the sphere intersection (mirrors mpm::FkFailure).
enum class FkCode { ok, no_assembly, degenerate };

/// Closed-form FK from cos/sin of the angles: P is at distance a from the sphere centres
/// s_i = e_i + b_i - c_i, above the plane of the centres (the thesis's + root).
template <class S>
FkCode delta_fk(const Geometry& g, const Vec3<S>& c, const Vec3<S>& sn, Vec3<S>& p) {
  using std::sqrt;
  Vec3<S> s[3];
  for (int i = 0; i < 3; ++i) {
    const S rad = S(g.e - g.u) + S(g.b) * c[i];
    s[i] = Vec3<S>(rad * kDirX[i], rad * kDirY[i], S(g.b) * sn[i]);
  }
  const Vec3<S> u1 = s[1] - s[0];
  const Vec3<S> u2 = s[2] - s[0];
  Vec3<S> n = u1.cross(u2);
  const S n2 = n.squaredNorm();
  const S scale2 = u1.squaredNorm() * u2.squaredNorm();
  if (!(n2 > 1e-24 * scale2) || scale2 == 0) return FkCode::degenerate;
  // Circumcentre of the three centres (equal radii: P projects onto it).
  const Vec3<S> cc = s[0] + (u1.squaredNorm() * u2 - u2.squaredNorm() * u1).cross(n) / (2 * n2);
  const S t2 = S(g.a * g.a) - (cc - s[0]).squaredNorm();
  if (t2 < 0) return FkCode::no_assembly;
  if (n.z() < 0) n = -n;
  if (!(n.z() * n.z() > 1e-24 * n2)) return FkCode::degenerate;  // vertical plane of centres
  p = cc + sqrt(t2 / n2) * n;
  return FkCode::ok;
}

/// A (rows: upper link vectors p + c_i - e_i - b_i), diag B (B_ii = link . db_i/dth_i),
/// det A and Jp = A^{-1} diag(B) via the adjugate.
template <class S>
struct DeltaJacobians {
  Mat3<S> A;
  Vec3<S> B;
  Mat3<S> Jp;
  S det_a;
};

template <class S>
void delta_jacobians(const Geometry& g, const Vec3<S>& c, const Vec3<S>& sn, const Vec3<S>& p,
                     DeltaJacobians<S>& out) {
  for (int i = 0; i < 3; ++i) {
    const S rad = S(g.u - g.e) - S(g.b) * c[i];
    const Vec3<S> link(p.x() + rad * kDirX[i], p.y() + rad * kDirY[i], p.z() - S(g.b) * sn[i]);
    out.A.row(i) = link.transpose();
    out.B[i] = S(g.b) * (c[i] * link.z() - sn[i] * (link.x() * kDirX[i] + link.y() * kDirY[i]));
  }
  const Vec3<S> r0 = out.A.row(0).transpose(), r1 = out.A.row(1).transpose(),
                r2 = out.A.row(2).transpose();
  const Vec3<S> c0 = r1.cross(r2), c1 = r2.cross(r0), c2 = r0.cross(r1);
  out.det_a = r0.dot(c0);
  const S inv_det = S(1.0) / out.det_a;
  out.Jp.col(0) = c0 * (inv_det * out.B[0]);
  out.Jp.col(1) = c1 * (inv_det * out.B[1]);
  out.Jp.col(2) = c2 * (inv_det * out.B[2]);
}

/// b_i and db_i/dth_i of limb i in frame B.
template <class S>
void lower_link(const Geometry& g, int i, const S& c, const S& sn, Vec3<S>& bi, Vec3<S>& dbi) {
  bi = Vec3<S>(S(g.b) * c * kDirX[i], S(g.b) * c * kDirY[i], S(g.b) * sn);
  dbi = Vec3<S>(-S(g.b) * sn * kDirX[i], -S(g.b) * sn * kDirY[i], S(g.b) * c);
}

/// dJp/dth_k from A Jp = diag(B): dJp = A^{-1} (diag(dB) - dA Jp), where the rows of dA are
/// d(link_i)/dth_k = Jp e_k - delta_ik db_i and dB_i = d(link_i) . db_i - delta_ik link_i . b_i.
template <class S>
void delta_jacobian_derivative(const Geometry& g, const Vec3<S>& c, const Vec3<S>& sn,
                               const DeltaJacobians<S>& J, const Mat3<S>& A_inv, int k, Mat3<S>& dJp) {
  Mat3<S> rhs;  // diag(dB) - dA Jp
  for (int i = 0; i < 3; ++i) {
    Vec3<S> bi, dbi;
    lower_link(g, i, c[i], sn[i], bi, dbi);
    Vec3<S> dlink = J.Jp.col(k);
    if (i == k) dlink -= dbi;
    rhs.row(i) = -(dlink.transpose() * J.Jp);
    S dB = dlink.dot(dbi);
    if (i == k) dB -= J.A.row(i).dot(bi.transpose());
    rhs(i, i) += dB;
  }
  dJp = A_inv * rhs;
}

/// A^{-1} from the cross products of the rows (the adjugate), as in delta_jacobians.
template <class S>
Mat3<S> delta_A_inverse(const DeltaJacobians<S>& J) {
  const Vec3<S> r0 = J.A.row(0).transpose(), r1 = J.A.row(1).transpose(), r2 = J.A.row(2).transpose();
  Mat3<S> inv;
  inv.col(0) = r1.cross(r2);
  inv.col(1) = r2.cross(r0);
  inv.col(2) = r0.cross(r1);
  return inv * (S(1.0) / J.det_a);
}

}  // namespace mpm::detail
