#include "mpm/kinematics/delta.hpp"

#include "mpm/kinematics/detail/delta_impl.hpp"

#include <Eigen/LU>
#include <cmath>

namespace mpm {

using detail::kDirX;
using detail::kDirY;

Vector3 limb_direction(int limb) { return {kDirX[limb], kDirY[limb], 0.0}; }

const char* to_string(IkFailure f) {
  switch (f) {
    case IkFailure::none: return "none";
    case IkFailure::out_of_reach: return "out of reach of the limb";
    case IkFailure::joint_limit: return "outside the joint limits";
    case IkFailure::not_finite: return "non-finite input";
    case IkFailure::assembly_mode: return "below the plane of the sphere centres (the other assembly mode)";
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
// cos and sin of three angles as one 4-wide array operation (Eigen vectorises it: ~4x faster
// than six scalar calls, same results).
void sincos3(const Vector3& theta, Vector3& c, Vector3& s) {
  const Eigen::Array4d x(theta[0], theta[1], theta[2], 0.0);
  const Eigen::Array4d cx = x.cos(), sx = x.sin();
  c = cx.head<3>().matrix();
  s = sx.head<3>().matrix();
}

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
  // Each limb alone cannot tell the two assembly modes apart: require P above the plane of the
  // sphere centres, the mode delta_fk returns, so that delta_fk(delta_ik(p)) = p.
  const Geometry& g = model.geometry;
  Vector3 c, sn;
  sincos3(res.theta, c, sn);
  const detail::SphereCentres<double> sc = detail::sphere_centres<double>(g, c, sn);
  Vector3 s[3];
  for (int i = 0; i < 3; ++i) s[i] = Vector3(sc.x[i], sc.y[i], sc.z[i]);
  Vector3 n = (s[1] - s[0]).cross(s[2] - s[0]);
  if (n.z() < 0) n = -n;
  if (n.dot(platform - s[0]) < -1e-12 * n.norm() * g.a) {
    res.failure = IkFailure::assembly_mode;
    res.failed_limb = -1;
    return res;
  }
  res.reachable = true;
  return res;
}

namespace {

DeltaFkResult fk_from_trig(const Geometry& g, const Vector3& c, const Vector3& sn) {
  DeltaFkResult res;
  switch (detail::delta_fk<double>(g, c, sn, res.platform)) {
    case detail::FkCode::ok: res.ok = true; break;
    case detail::FkCode::no_assembly: res.failure = FkFailure::no_assembly; break;
    case detail::FkCode::degenerate: res.failure = FkFailure::degenerate; break;
  }
  return res;
}

void jacobians_from_trig(const Geometry& g, Data& data, const Vector3& c, const Vector3& sn, const Vector3& p) {
  detail::DeltaJacobians<double> J;
  detail::delta_jacobians<double>(g, c, sn, p, J);
  data.A = J.A;
  data.B = J.B;
  data.Jp = J.Jp;
  data.det_a = J.det_a;
  data.det_b = J.B.prod();
}
}  // namespace

DeltaFkResult delta_fk(const Model& model, const Vector3& theta) {
  if (!theta.allFinite()) {
    DeltaFkResult res;
    res.failure = FkFailure::not_finite;
    return res;
  }
  Vector3 c, sn;
  sincos3(theta, c, sn);
  return fk_from_trig(model.geometry, c, sn);
}

FkFailure delta_forward_kinematics(const Model& model, Data& data, const Vector3& theta) {
  if (!theta.allFinite()) return FkFailure::not_finite;
  sincos3(theta, data.cos_theta, data.sin_theta);
  data.theta = theta;
  const DeltaFkResult r = fk_from_trig(model.geometry, data.cos_theta, data.sin_theta);
  if (r.ok) data.platform = r.platform;
  return r.failure;
}

void delta_jacobians(const Model& model, Data& data) {
  jacobians_from_trig(model.geometry, data, data.cos_theta, data.sin_theta, data.platform);
}

void delta_jacobians(const Model& model, Data& data, const Vector3& theta, const Vector3& p) {
  sincos3(theta, data.cos_theta, data.sin_theta);
  data.theta = theta;
  data.platform = p;
  jacobians_from_trig(model.geometry, data, data.cos_theta, data.sin_theta, p);
}

}  // namespace mpm
