#include "mpm/kinematics/delta.hpp"

#include <Eigen/LU>
#include <cmath>

namespace mpm {

Vector3 limb_direction(int limb) {
  // phi_i = i pi/2, i = 1..3, with exact zeros (cos(pi/2) would leave 6e-17).
  static const Vector3 dirs[3] = {Vector3(0, 1, 0), Vector3(-1, 0, 0), Vector3(0, -1, 0)};
  return dirs[limb];
}

const char* to_string(IkFailure f) {
  switch (f) {
    case IkFailure::none: return "none";
    case IkFailure::out_of_reach: return "out of reach of the limb";
    case IkFailure::joint_limit: return "outside the joint limits";
    case IkFailure::not_finite: return "non-finite input";
  }
  return "?";
}

const char* to_string(FkFailure f) {
  switch (f) {
    case FkFailure::none: return "none";
    case FkFailure::no_assembly: return "no assembly: outside the workspace";
    case FkFailure::degenerate: return "degenerate sphere-centre arrangement";
    case FkFailure::not_finite: return "non-finite input";
  }
  return "?";
}

namespace {
constexpr double kPi = 3.14159265358979323846;
double wrap_pi(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a <= -kPi) a += 2 * kPi;
  return a;
}
}  // namespace

bool limb_ik(const Model& model, int limb, const Vector3& p, std::array<double, 2>& theta) {
  const Geometry& g = model.geometry;
  const Vector3 dir = limb_direction(limb);
  // w = p + c_i - e_i; the loop closure |w - b_i| = a becomes rho cos th + z sin th = K.
  const Vector3 w = p + (g.u - g.e) * dir;
  const double rho = w.dot(dir);
  const double z = w.z();
  const double K = (w.squaredNorm() + g.b * g.b - g.a * g.a) / (2 * g.b);
  const double R = std::hypot(rho, z);
  if (!(R > 0) || std::abs(K) > R) return false;
  const double alpha = std::atan2(z, rho);
  const double beta = std::acos(K / R);
  // B_ii = b R sin(alpha - th): the working branch th = alpha - beta has B_ii >= 0.
  theta[0] = wrap_pi(alpha - beta);
  theta[1] = wrap_pi(alpha + beta);
  return true;
}

DeltaIkResult delta_ik(const Model& model, const Vector3& platform) {
  DeltaIkResult res;
  if (!platform.allFinite()) {
    res.failure = IkFailure::not_finite;
    return res;
  }
  for (int i = 0; i < 3; ++i) {
    std::array<double, 2> th{};
    if (!limb_ik(model, i, platform, th)) {
      res.failure = IkFailure::out_of_reach;
      res.failed_limb = i;
      return res;
    }
    const double lo = model.limits.q_min[2 + i], hi = model.limits.q_max[2 + i];
    if (th[0] >= lo && th[0] <= hi) {
      res.theta[i] = th[0];
      res.branch[i] = LimbBranch::working;
    } else if (th[1] >= lo && th[1] <= hi) {
      res.theta[i] = th[1];
      res.branch[i] = LimbBranch::other;
    } else {
      res.failure = IkFailure::joint_limit;
      res.failed_limb = i;
      return res;
    }
  }
  res.reachable = true;
  return res;
}

DeltaFkResult delta_fk(const Model& model, const Vector3& theta) {
  DeltaFkResult res;
  if (!theta.allFinite()) {
    res.failure = FkFailure::not_finite;
    return res;
  }
  const Geometry& g = model.geometry;
  // Sphere centres s_i = e_i + b_i - c_i; P is at distance a from all three.
  Vector3 s[3];
  for (int i = 0; i < 3; ++i) {
    const Vector3 dir = limb_direction(i);
    const double c = std::cos(theta[i]), sn = std::sin(theta[i]);
    s[i] = (g.e - g.u + g.b * c) * dir + Vector3(0, 0, g.b * sn);
  }
  const Vector3 u1 = s[1] - s[0];
  const Vector3 u2 = s[2] - s[0];
  Vector3 n = u1.cross(u2);
  const double n2 = n.squaredNorm();
  const double scale2 = u1.squaredNorm() * u2.squaredNorm();
  if (!(n2 > 1e-24 * scale2) || scale2 == 0) {
    res.failure = FkFailure::degenerate;
    return res;
  }
  // Circumcentre of the three centres (equal radii: P projects onto it).
  const Vector3 cc = s[0] + (u1.squaredNorm() * u2 - u2.squaredNorm() * u1).cross(n) / (2 * n2);
  const double t2 = g.a * g.a - (cc - s[0]).squaredNorm();
  if (t2 < 0) {
    res.failure = FkFailure::no_assembly;
    return res;
  }
  if (n.z() < 0) n = -n;
  if (!(n.z() > 1e-12 * std::sqrt(n2))) {  // vertical plane: "above" is undefined
    res.failure = FkFailure::degenerate;
    return res;
  }
  res.platform = cc + std::sqrt(t2 / n2) * n;
  res.ok = true;
  return res;
}

void delta_jacobians(const Model& model, Data& data, const Vector3& theta, const Vector3& p) {
  const Geometry& g = model.geometry;
  for (int i = 0; i < 3; ++i) {
    const Vector3 dir = limb_direction(i);
    const double c = std::cos(theta[i]), sn = std::sin(theta[i]);
    const Vector3 bi = g.b * Vector3(c * dir.x(), c * dir.y(), sn);
    const Vector3 dbi = g.b * Vector3(-sn * dir.x(), -sn * dir.y(), c);
    const Vector3 link = p + (g.u - g.e) * dir - bi;  // upper link vector C_i - B_i
    data.A.row(i) = link.transpose();
    data.B[i] = link.dot(dbi);
  }
  data.det_a = data.A.determinant();
  data.det_b = data.B.prod();
  // Jp = A^{-1} diag(B): scale the columns of A^{-1}.
  data.Jp = data.A.inverse() * data.B.asDiagonal();
}

}  // namespace mpm
