#include <Eigen/LU>
#include <cmath>
#include <algorithm>
#include <limits>

#include "mpm/kinematics/kinematics.hpp"
#include "mpm/kinematics/detail/delta_impl.hpp"

namespace mpm {

Matrix3 rotation_z(double phi) {
  const double c = std::cos(phi), s = std::sin(phi);
  Matrix3 R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  return R;
}

Vector3 delta_base_position(const Model& model, const BasePose& base) {
  const Geometry& g = model.geometry;
  return {base.x - g.l_b * std::cos(base.phi), base.y - g.l_b * std::sin(base.phi), g.h};
}

Vector4 world_pose(const Model& model, const BasePose& base, const Vector3& platform) {
  Vector4 pose;
  pose.head<3>() = delta_base_position(model, base) + rotation_z(base.phi) * platform;
  pose[3] = base.phi;
  return pose;
}

FkFailure forward_kinematics(const Model& model, Data& data, const BasePose& base, const Vector5& q) {
  if (!std::isfinite(base.x) || !std::isfinite(base.y) || !std::isfinite(base.phi)) return FkFailure::not_finite;
  const FkFailure f = delta_forward_kinematics(model, data, q.tail<3>());
  if (f != FkFailure::none) return f;
  data.pose = world_pose(model, base, data.platform);
  return FkFailure::none;
}

namespace {
// Body-frame (X_M, Y_M) velocity of P per unit wheel rate, for the left and right wheel.
void wheel_columns_body(const Geometry& g, const Vector3& p, Eigen::Vector2d& left, Eigen::Vector2d& right) {
  const double rd = g.r / g.d;
  left << g.r * 0.5 + rd * p.y(), rd * (g.l_b - p.x());
  right << g.r * 0.5 - rd * p.y(), -rd * (g.l_b - p.x());
}

// Unit vector n with J n = 0, oriented with the wheels rolling forward. Away from det B = 0 it
// is analytic: equal wheel rates drive M straight at v = r, and the Delta pulls P back,
// Jp thdot = -r e_x, i.e. thdot = -r B^{-1} A e_x. Near det B = 0 it is the generalised cross
// product of the four rows (n_j = (-1)^j det J_{:, -j}).
Vector5 null_vector(const Geometry& g, const Data& data, const Matrix4x5& J) {
  Vector5 n;
  if (data.B.cwiseAbs().minCoeff() > 1e-3 * g.a * g.b) {
    n << 1, 1, (-g.r * data.A.col(0)).cwiseQuotient(data.B);
    return n / n.norm();
  }
  for (int j = 0; j < 5; ++j) {
    Eigen::Matrix4d M;
    for (int c = 0, k = 0; c < 5; ++c)
      if (c != j) M.col(k++) = J.col(c);
    n[j] = ((j % 2) ? -1.0 : 1.0) * M.determinant();
  }
  const double norm = n.norm();
  if (!(norm > 0)) return Vector5::Zero();
  n /= norm;
  if (n[0] + n[1] < 0) n = -n;
  return n;
}
}  // namespace

void jacobian(const Model& model, Data& data, const BasePose& base, const Vector5& q) {
  const Geometry& g = model.geometry;
  // The angles enter through the cos/sin cached by forward_kinematics; refresh the cache if the
  // caller filled data.platform some other way (a cheap compare, no trig in the common case).
  if (q.tail<3>() != data.theta)
    delta_jacobians(model, data, q.tail<3>(), data.platform);
  else
    delta_jacobians(model, data);
  Eigen::Vector2d left, right;
  wheel_columns_body(g, data.platform, left, right);
  const double c = std::cos(base.phi), s = std::sin(base.phi);
  Eigen::Matrix2d R2;
  R2 << c, -s, s, c;
  data.J.setZero();
  data.J.block<2, 1>(0, 0) = R2 * left;
  data.J.block<2, 1>(0, 1) = R2 * right;
  data.J.block<2, 3>(0, 2) = R2 * data.Jp.topRows<2>();
  data.J.block<1, 3>(2, 2) = data.Jp.row(2);
  data.J(3, 0) = -g.r / g.d;
  data.J(3, 1) = g.r / g.d;
  data.null_space = null_vector(g, data, data.J);
}

void jacobian_derivatives(const Model& model, Data& data, const BasePose& base, const Vector5& q) {
  (void)q;  // requires jacobian() at the same q, which refreshed the cache
  const Geometry& g = model.geometry;
  const double c = std::cos(base.phi), s = std::sin(base.phi);
  Eigen::Matrix2d R2, dR2;
  R2 << c, -s, s, c;
  dR2 << -s, -c, c, -s;
  detail::DeltaJacobians<double> DJ{data.A, data.B, data.Jp, data.det_a};
  const Matrix3 A_inv = detail::delta_A_inverse<double>(DJ);
  const double rd = g.r / g.d;
  for (int k = 0; k < 3; ++k) {
    detail::delta_jacobian_derivative<double>(g, data.cos_theta, data.sin_theta, DJ, A_inv, k, data.dJp[k]);
    const Vector3 dp = data.Jp.col(k);  // dp/dth_k
    Matrix4x5& dJ = data.dJ[k];
    dJ.setZero();
    const Eigen::Vector2d dleft(rd * dp.y(), -rd * dp.x());
    dJ.block<2, 1>(0, 0) = R2 * dleft;
    dJ.block<2, 1>(0, 1) = -(R2 * dleft);
    dJ.block<2, 3>(0, 2) = R2 * data.dJp[k].topRows<2>();
    dJ.block<1, 3>(2, 2) = data.dJp[k].row(2);
  }
  // Rows 0-1 of J are R(phi) times body-frame rows.
  Eigen::Vector2d left, right;
  wheel_columns_body(g, data.platform, left, right);
  data.dJ_dphi.setZero();
  data.dJ_dphi.block<2, 1>(0, 0) = dR2 * left;
  data.dJ_dphi.block<2, 1>(0, 1) = dR2 * right;
  data.dJ_dphi.block<2, 3>(0, 2) = dR2 * data.Jp.topRows<2>();
}

Matrix4x5 jacobian_time_derivative(const Data& data, const Vector5& qd, double phidot) {
  return data.dJ[0] * qd[2] + data.dJ[1] * qd[3] + data.dJ[2] * qd[4] + data.dJ_dphi * phidot;
}

Eigen::Vector2d extreme_eigenvalues_psd(const Eigen::Matrix4d& S) {
  // Characteristic polynomial p(l) = l^4 - e1 l^3 + e2 l^2 - e3 l + e4, the e_k being sums of
  // principal minors (all >= 0 for a PSD matrix, so the sums do not cancel). All roots are real
  // and >= 0, so Laguerre's iteration started outside the root interval converges monotonically
  // (cubically near simple roots) to the extreme roots. ~10x faster than a 4x4 eigensolver; the
  // accuracy (absolute ~ eps * lambda_max) matches a backward-stable eigensolver's.
  const double e1 = S.trace();
  double e2 = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) e2 += S(i, i) * S(j, j) - S(i, j) * S(i, j);
  double e3 = 0;
  for (int skip = 0; skip < 4; ++skip) {
    int idx[3], k = 0;
    for (int i = 0; i < 4; ++i)
      if (i != skip) idx[k++] = i;
    Matrix3 m;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) m(i, j) = S(idx[i], idx[j]);
    e3 += m.determinant();
  }
  const double e4 = S.determinant();
  auto laguerre = [&](double x) {
    double prev_step = 0;
    for (int it = 0; it < 40; ++it) {
      const double p = (((x - e1) * x + e2) * x - e3) * x + e4;
      if (p == 0) break;
      const double dp = ((4 * x - 3 * e1) * x + 2 * e2) * x - e3;
      const double ddp = (12 * x - 6 * e1) * x + 2 * e2;
      const double G = dp / p, H = G * G - ddp / p;
      const double disc = std::sqrt(std::max(0.0, 3 * (4 * H - G * G)));
      const double den = std::abs(G + disc) > std::abs(G - disc) ? G + disc : G - disc;
      if (den == 0) break;
      const double step = 4 / den;
      // Monotone from outside: a reversal or a stall means round-off level is reached.
      if (it > 0 && (step * prev_step < 0 || std::abs(step) >= std::abs(prev_step))) break;
      x -= step;
      prev_step = step;
      if (std::abs(step) <= 4e-16 * std::abs(x)) break;
    }
    return x;
  };
  const double lmax = laguerre(e1 * (1 + 1e-9) + 1e-300);
  const double lmin = e4 > 0 ? laguerre(0.0) : 0.0;
  return {std::max(0.0, lmin), lmax};
}

Singularity classify_singularity(double det_a_n, double min_b_n, double tol) {
  const bool a = std::abs(det_a_n) < tol;
  const bool b = std::abs(min_b_n) < tol;
  if (a && b) return Singularity::type3;
  if (a) return Singularity::type1;
  if (b) return Singularity::type2;
  return Singularity::none;
}

void kinematic_indices(const Model& model, Data& data) {
  const Geometry& g = model.geometry;
  const double det_a_n = data.det_a / (g.a * g.a * g.a);
  const double min_b_n = data.B.cwiseAbs().minCoeff() / (g.a * g.b);
  data.singularity = classify_singularity(det_a_n, min_b_n, model.singularity_tolerance);
  if (!data.J.allFinite() || std::abs(det_a_n) < std::numeric_limits<double>::epsilon()) {
    data.condition_number = std::numeric_limits<double>::infinity();
    data.manipulability = std::numeric_limits<double>::infinity();
    return;
  }
  const Eigen::Matrix4d JJt = data.J * data.J.transpose();
  const Eigen::Vector2d ext = extreme_eigenvalues_psd(JJt);
  data.condition_number = ext[0] > 0 ? std::sqrt(ext[1] / ext[0]) : std::numeric_limits<double>::infinity();
  data.manipulability = std::sqrt(std::max(0.0, JJt.determinant()));
}

FkFailure kinematic_analysis(const Model& model, Data& data, const BasePose& base, const Vector5& q) {
  const FkFailure f = forward_kinematics(model, data, base, q);
  if (f != FkFailure::none) return f;
  jacobian(model, data, base, q);
  kinematic_indices(model, data);
  return FkFailure::none;
}

DeltaIkResult inverse_kinematics_world(const Model& model, const BasePose& base, const Vector3& point) {
  const Vector3 platform = rotation_z(base.phi).transpose() * (point - delta_base_position(model, base));
  return delta_ik(model, platform);
}

}  // namespace mpm
