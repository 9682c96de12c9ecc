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

// The two functions below are written in scalar arithmetic on purpose: SSE code for 3-vectors
// spends its time shuffling lanes, and the scalar form is ~25 % faster (bench_kinematics).

/// Centres s_i = e_i + b_i - c_i of the three spheres of radius a on which P lies.
template <class S>
struct SphereCentres {
  S x[3], y[3], z[3];
};

template <class S>
SphereCentres<S> sphere_centres(const Geometry& g, const Vec3<S>& c, const Vec3<S>& sn) {
  SphereCentres<S> s;
  for (int i = 0; i < 3; ++i) {
    const S rad = S(g.e - g.u) + S(g.b) * c[i];
    s.x[i] = rad * kDirX[i];
    s.y[i] = rad * kDirY[i];
    s.z[i] = S(g.b) * sn[i];
  }
  return s;
}

/// Closed-form FK from cos/sin of the angles: P is at distance a from the sphere centres
/// s_i = e_i + b_i - c_i, above the plane of the centres (the thesis's + root).
template <class S>
FkCode delta_fk(const Geometry& g, const Vec3<S>& c, const Vec3<S>& sn, Vec3<S>& p) {
  using std::sqrt;
  const SphereCentres<S> sc = sphere_centres<S>(g, c, sn);
  const S* sx = sc.x;
  const S* sy = sc.y;
  const S* sz = sc.z;
  const S u1x = sx[1] - sx[0], u1y = sy[1] - sy[0], u1z = sz[1] - sz[0];
  const S u2x = sx[2] - sx[0], u2y = sy[2] - sy[0], u2z = sz[2] - sz[0];
  S nx = u1y * u2z - u1z * u2y, ny = u1z * u2x - u1x * u2z, nz = u1x * u2y - u1y * u2x;
  const S n2 = nx * nx + ny * ny + nz * nz;
  const S l1 = u1x * u1x + u1y * u1y + u1z * u1z;
  const S l2 = u2x * u2x + u2y * u2y + u2z * u2z;
  const S scale2 = l1 * l2;
  if (!(n2 > 1e-24 * scale2) || scale2 == 0) return FkCode::degenerate;
  // Circumcentre of the three centres (equal radii: P projects onto it): s_0 + w x n / (2 n2).
  const S wx = l1 * u2x - l2 * u1x, wy = l1 * u2y - l2 * u1y, wz = l1 * u2z - l2 * u1z;
  const S k = S(0.5) / n2;
  const S tx = (wy * nz - wz * ny) * k, ty = (wz * nx - wx * nz) * k, tz = (wx * ny - wy * nx) * k;
  const S t2 = S(g.a * g.a) - (tx * tx + ty * ty + tz * tz);
  if (t2 < 0) return FkCode::no_assembly;
  if (nz < 0) {
    nx = -nx;
    ny = -ny;
    nz = -nz;
  }
  if (!(nz * nz > 1e-24 * n2)) return FkCode::degenerate;  // vertical plane of centres
  const S h = sqrt(t2 / n2);
  p = Vec3<S>(sx[0] + tx + h * nx, sy[0] + ty + h * ny, sz[0] + tz + h * nz);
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
void delta_jacobians(const Geometry& g, const Vec3<S>& c, const Vec3<S>& sn, const Vec3<S>& p, DeltaJacobians<S>& out) {
  S r[3][3];
  for (int i = 0; i < 3; ++i) {
    const S rad = S(g.u - g.e) - S(g.b) * c[i];
    r[i][0] = p.x() + rad * kDirX[i];
    r[i][1] = p.y() + rad * kDirY[i];
    r[i][2] = p.z() - S(g.b) * sn[i];
    for (int j = 0; j < 3; ++j) out.A(i, j) = r[i][j];
    out.B[i] = S(g.b) * (c[i] * r[i][2] - sn[i] * (r[i][0] * kDirX[i] + r[i][1] * kDirY[i]));
  }
  // A^{-1} = [r1 x r2, r2 x r0, r0 x r1] / det A (columns), det A = r0 . (r1 x r2).
  S adj[3][3];  // adj[col][row]
  for (int k = 0; k < 3; ++k) {
    const S* a = r[(k + 1) % 3];
    const S* b = r[(k + 2) % 3];
    adj[k][0] = a[1] * b[2] - a[2] * b[1];
    adj[k][1] = a[2] * b[0] - a[0] * b[2];
    adj[k][2] = a[0] * b[1] - a[1] * b[0];
  }
  out.det_a = r[0][0] * adj[0][0] + r[0][1] * adj[0][1] + r[0][2] * adj[0][2];
  const S inv_det = S(1.0) / out.det_a;
  for (int k = 0; k < 3; ++k) {
    const S scale = inv_det * out.B[k];
    for (int row = 0; row < 3; ++row) out.Jp(row, k) = adj[k][row] * scale;
  }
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
void delta_jacobian_derivative(const Geometry& g, const Vec3<S>& c, const Vec3<S>& sn, const DeltaJacobians<S>& J,
                               const Mat3<S>& A_inv, int k, Mat3<S>& dJp) {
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
