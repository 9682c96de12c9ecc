#pragma once
// Kane's equations of the MPM, templated on the scalar (double, or an autodiff scalar for the
// exact derivatives). Internal header of src/dynamics. Frame: M (the base frame: origin M on the
// floor, X_M forward, z up); every vector below is expressed in it. The base twist is
// (v, omega) = ((r/2)(qdL + qdR), (r/d)(qdR - qdL)); M accelerates at (vdot, v omega, 0).
#include <Eigen/Dense>
#include <type_traits>

#include "mpm/kinematics/detail/delta_impl.hpp"
#include "mpm/model/model.hpp"

namespace mpm::detail {

template <class S>
using Vec5 = Eigen::Matrix<S, 5, 1>;
template <class S>
using Mat35 = Eigen::Matrix<S, 3, 5>;

/// Every mass element with its partial velocities V (v = V qdot), the acceleration at qddot = 0
/// (beta; gravity not included), and for rotating bodies the inertia tensor, partial angular
/// velocities W, angular velocity w and angular acceleration at qddot = 0.
template <class S>
struct MassElements {
  static constexpr int kPoints = 11;  // cart A, platform P, C_1..3, B_1..3, lower-link centres G_1..3
  static constexpr int kBodies = 5;   // cart, platform, lower links 1..3 (wheels handled apart)
  double mass[kPoints];
  Vec3<S> r[kPoints];
  Mat35<S> V[kPoints];
  Vec3<S> beta[kPoints];
  Mat3<S> I[kBodies];
  Mat35<S> W[kBodies];
  Vec3<S> w[kBodies];
  Vec3<S> alpha0[kBodies];
  Vec3<S> platform;  // ^B p
  Mat3<S> Jp;
  // Values (any scalar) for the velocity Jacobian (velocity_jacobian): each point's Delta
  // Jacobian Jr (r_dot = ... + Jr thd) and the derivative of its bias Jrdot thd wrt thd.
  Eigen::Matrix3d Jr_value[kPoints];
  Eigen::Matrix3d dbias_dthd[kPoints];
  Eigen::Matrix<double, 5, 1> qd_value;
};

inline double value_of(double x) { return x; }

/// The values of a matrix of any scalar.
template <class Derived>
auto values_of(const Eigen::MatrixBase<Derived>& m) {
  using S = typename Derived::Scalar;
  return m.unaryExpr([](const S& x) { return value_of(x); }).eval();
}

template <class S>
Vec3<S> z_cross(const Vec3<S>& a) {
  return Vec3<S>(-a.y(), a.x(), S(0.0));
}

/// The base twist as rows of qd: v = Vv qd (forward speed), omega = Vw qd (yaw rate).
struct BaseTwistRows {
  Eigen::Matrix<double, 1, 5> Vv, Vw;
  explicit BaseTwistRows(const Geometry& g) {
    Vv << 0.5 * g.r, 0.5 * g.r, 0, 0, 0;
    Vw << -g.r / g.d, g.r / g.d, 0, 0, 0;
  }
};

/// Builds the mass elements at (th, qd). Returns false if the Delta cannot be assembled.
template <class S>
bool build_mass_elements(const Model& model, const Vec3<S>& th, const Vec5<S>& qd, MassElements<S>& E) {
  using std::cos;
  using std::sin;
  const Geometry& g = model.geometry;
  const Inertia& in = model.inertia;
  Vec3<S> c, sn;
  for (int i = 0; i < 3; ++i) {
    c[i] = cos(th[i]);
    sn[i] = sin(th[i]);
  }
  Vec3<S> p;
  if (delta_fk<S>(g, c, sn, p) != FkCode::ok) return false;
  DeltaJacobians<S> DJ;
  delta_jacobians<S>(g, c, sn, p, DJ);
  E.platform = p;
  E.Jp = DJ.Jp;
  const Vec3<S> thd = qd.template tail<3>();
  // The values for the velocity Jacobian are kept for the derivative scalars only (the plain
  // inverse dynamics does not need them).
  constexpr bool keep = !std::is_same_v<S, double>;
  if constexpr (keep) E.qd_value = values_of(qd);
  // Jpdot thd = sum_k (dJp/dth_k thd_k) thd; its derivative wrt thd_j is dJp_j thd + Jpdot e_j.
  Mat3<S> Jpdot = Mat3<S>::Zero();
  const Mat3<S> A_inv = delta_A_inverse<S>(DJ);
  Eigen::Matrix3d dp_bias_dthd = Eigen::Matrix3d::Zero();
  for (int k = 0; k < 3; ++k) {
    Mat3<S> dJp;
    delta_jacobian_derivative<S>(g, c, sn, DJ, A_inv, k, dJp);
    Jpdot += dJp * thd[k];
    if constexpr (keep) dp_bias_dthd.col(k) = values_of(dJp) * E.qd_value.template tail<3>();
  }
  if constexpr (keep) dp_bias_dthd += values_of(Jpdot);
  const Vec3<S> p_bias = Jpdot * thd;

  // Base rows: v = Vv qd, omega = Vw qd.
  const BaseTwistRows twist(g);
  const Eigen::Matrix<double, 1, 5>&Vv = twist.Vv, &Vw = twist.Vw;
  const S v = Vv.cast<S>().dot(qd.transpose());
  const S om = Vw.cast<S>().dot(qd.transpose());
  const Vec3<S> ex(S(1.0), S(0.0), S(0.0)), ez(S(0.0), S(0.0), S(1.0));

  // A point at r with Delta Jacobian Jr (3x3) and bias rddot0 = Jrdot thd.
  auto point = [&](int k, double m, const Vec3<S>& r, const Mat3<S>& Jr, const Vec3<S>& rdd0,
                   const Eigen::Matrix3d& drdd0) {
    E.mass[k] = m;
    E.r[k] = r;
    if constexpr (keep) {
      E.Jr_value[k] = values_of(Jr);
      E.dbias_dthd[k] = drdd0;
    }
    Mat35<S>& V = E.V[k];
    // Column j: Vv_j e_x + Vw_j e_z x r (wheels), then Jr (Delta).
    for (int j = 0; j < 2; ++j) {
      V(0, j) = -r.y() * Vw[j] + Vv[j];
      V(1, j) = r.x() * Vw[j];
      V(2, j) = S(0.0);
    }
    V.template rightCols<3>() = Jr;
    const Vec3<S> rd = Jr * thd;
    // beta = (0, v om, 0) - om^2 (r_x, r_y, 0) + 2 om e_z x rd + rdd0
    const S om2 = om * om, two_om = om * 2.0;
    E.beta[k] =
        Vec3<S>(rdd0.x() - om2 * r.x() - two_om * rd.y(), rdd0.y() + v * om - om2 * r.y() + two_om * rd.x(), rdd0.z());
  };
  const Vec3<S> B0(S(-g.l_b), S(0.0), S(g.h));
  point(0, in.m_c, Vec3<S>(S(-g.l_a), S(0.0), S(0.0)), Mat3<S>::Zero(), Vec3<S>::Zero(), Eigen::Matrix3d::Zero());
  point(1, in.m_p, B0 + p, DJ.Jp, p_bias, dp_bias_dthd);
  for (int i = 0; i < 3; ++i) {
    const Vec3<S> ci(S(g.u * kDirX[i]), S(g.u * kDirY[i]), S(0.0));
    point(2 + i, in.m_a, B0 + p + ci, DJ.Jp, p_bias, dp_bias_dthd);
  }
  for (int i = 0; i < 3; ++i) {
    Vec3<S> bi, dbi;
    lower_link<S>(g, i, c[i], sn[i], bi, dbi);
    const Vec3<S> Ai = B0 + Vec3<S>(S(g.e * kDirX[i]), S(g.e * kDirY[i]), S(0.0));
    Mat3<S> Jr = Mat3<S>::Zero();
    Jr.col(i) = dbi;
    const S thd2 = thd[i] * thd[i];
    // bias -b_i thd_i^2 (the centre G_i: half of it); its derivative wrt thd_i is -2 b_i thd_i.
    Eigen::Matrix3d dbias = Eigen::Matrix3d::Zero();
    if constexpr (keep) dbias.col(i) = -2.0 * E.qd_value[2 + i] * values_of(bi);
    point(5 + i, in.m_a, Ai + bi, Jr, -bi * thd2, dbias);
    Jr.col(i) = dbi * S(0.5);
    point(8 + i, in.m_b, Ai + bi * S(0.5), Jr, -bi * (S(0.5) * thd2), 0.5 * dbias);
    // Lower link as a thin uniform rod: inertia m b^2/12 (1 - u u^T) about its centre,
    // spinning at omega e_z + thd_i k_i with k_i = dir_i x e_z fixed in M.
    const Vec3<S> ki(S(kDirY[i]), S(-kDirX[i]), S(0.0));
    const Vec3<S> uhat = bi / S(g.b);
    E.I[2 + i] = S(in.m_b * g.b * g.b / 12.0) * (Mat3<S>::Identity() - uhat * uhat.transpose());
    E.W[2 + i].setZero();
    E.W[2 + i].row(2) = Vw.cast<S>();
    E.W[2 + i].col(2 + i) += ki;
    E.w[2 + i] = ez * om + ki * thd[i];
    E.alpha0[2 + i] = z_cross<S>(ki) * (thd[i] * om);
  }
  for (int b = 0; b < 2; ++b) {
    E.I[b] = Mat3<S>::Zero();
    E.I[b](2, 2) = S(b == 0 ? in.I_c : in.I_p);
    E.W[b].setZero();
    E.W[b].row(2) = Vw.cast<S>();
    E.w[b] = ez * om;
    E.alpha0[b] = Vec3<S>::Zero();
  }
  return true;
}

/// Generalised inertia + gravity forces of the coupled model (no friction).
/// The gravity part of coupled_tau: sum_k m_k grav V_k^T e_z (the point masses' weights through
/// their partial velocities; the bodies' rotations do no work against gravity).
template <class S>
Vec5<S> coupled_gravity_tau(const MassElements<S>& E, double grav) {
  Vec5<S> tau = Vec5<S>::Zero();
  for (int k = 0; k < MassElements<S>::kPoints; ++k) tau += E.V[k].row(2).transpose() * S(E.mass[k] * grav);
  return tau;
}

template <class S>
Vec5<S> coupled_tau(const Model& model, const MassElements<S>& E, const Vec5<double>& qdd, double grav) {
  Vec5<S> tau = coupled_gravity_tau(E, grav);
  for (int k = 0; k < MassElements<S>::kPoints; ++k) {
    const Vec3<S> f = E.V[k] * qdd + E.beta[k];  // acceleration (V * double vector: cheap)
    tau.noalias() += E.V[k].transpose() * (f * E.mass[k]);
  }
  for (int b = 0; b < MassElements<S>::kBodies; ++b) {
    const Vec3<S> Iw = E.I[b] * E.w[b];
    tau += E.W[b].transpose() * (E.I[b] * (E.W[b] * qdd + E.alpha0[b]) + E.w[b].cross(Iw));
  }
  // Wheels: I_f about the axle; their yaw inertia is part of the cart.
  tau[0] += model.inertia.I_f * qdd[0];
  tau[1] += model.inertia.I_f * qdd[1];
  return tau;
}

/// M = sum_k m_k V_k^T V_k + sum_b W_b^T I_b W_b + I_f (wheels) of the coupled model: the
/// coefficient of qddot in coupled_tau, assembled directly (from the values, for any scalar).
template <class S>
Eigen::Matrix<double, 5, 5> coupled_mass_matrix(const Model& model, const MassElements<S>& E) {
  auto val = [](const auto& m) { return values_of(m); };
  Eigen::Matrix<double, 5, 5> M = Eigen::Matrix<double, 5, 5>::Zero();
  for (int k = 0; k < MassElements<S>::kPoints; ++k) {
    const Eigen::Matrix<double, 3, 5> V = val(E.V[k]);
    M.noalias() += E.mass[k] * V.transpose() * V;
  }
  for (int b = 0; b < MassElements<S>::kBodies; ++b) {
    const Eigen::Matrix<double, 3, 5> W = val(E.W[b]);
    const Eigen::Matrix3d I = val(E.I[b]);
    M.noalias() += W.transpose() * I * W;
  }
  M(0, 0) += model.inertia.I_f;
  M(1, 1) += model.inertia.I_f;
  return M;
}

/// d beta_k / d qd (3 x 5) of point k, from the values: beta = (0, v om, 0) - om^2 (r_x, r_y, 0)
/// + 2 om e_z x r_dot + Jrdot thd with v = Vv qd, om = Vw qd, r_dot = Jr thd (+ the base terms).
template <class S>
Eigen::Matrix<double, 3, 5> point_bias_velocity_jacobian(const Model& model, const MassElements<S>& E, int k) {
  const Geometry& g = model.geometry;
  const BaseTwistRows twist(g);
  const Eigen::Matrix<double, 1, 5>&Vv = twist.Vv, &Vw = twist.Vw;
  const Eigen::Matrix<double, 5, 1>& qd = E.qd_value;
  const double v = Vv.dot(qd.transpose()), om = Vw.dot(qd.transpose());
  const Eigen::Vector3d r = values_of(E.r[k]);
  const Eigen::Matrix3d& Jr = E.Jr_value[k];
  const Eigen::Vector3d rd = Jr * qd.tail<3>();
  Eigen::Matrix<double, 3, 5> D = Eigen::Matrix<double, 3, 5>::Zero();
  D.rightCols<3>() = E.dbias_dthd[k];
  D.row(0) += (-2 * om * r.x() - 2 * rd.y()) * Vw;
  D.row(1) += om * Vv + v * Vw + (-2 * om * r.y() + 2 * rd.x()) * Vw;
  D.block<1, 3>(0, 2) -= 2 * om * Jr.row(1);
  D.block<1, 3>(1, 2) += 2 * om * Jr.row(0);
  return D;
}

/// d tau / d qd of the coupled model without friction (the velocity terms are a quadratic form in
/// qd; M, the gravity and the partial velocities V, W do not depend on qd), from the values of E.
/// Equal to the forward-mode derivative to round-off (tests/test_dynamics.cpp).
template <class S>
Eigen::Matrix<double, 5, 5> coupled_velocity_jacobian(const Model& model, const MassElements<S>& E) {
  Eigen::Matrix<double, 5, 5> D = Eigen::Matrix<double, 5, 5>::Zero();
  for (int k = 0; k < MassElements<S>::kPoints; ++k) {
    const Eigen::Matrix<double, 3, 5> V = values_of(E.V[k]);
    D.noalias() += E.mass[k] * V.transpose() * point_bias_velocity_jacobian(model, E, k);
  }
  const Geometry& g = model.geometry;
  const Eigen::Matrix<double, 1, 5> Vw = BaseTwistRows(g).Vw;
  const Eigen::Matrix<double, 5, 1>& qd = E.qd_value;
  const double om = Vw.dot(qd.transpose());
  for (int b = 0; b < MassElements<S>::kBodies; ++b) {
    const Eigen::Matrix<double, 3, 5> W = values_of(E.W[b]);
    const Eigen::Matrix3d I = values_of(E.I[b]);
    const Eigen::Vector3d w = W * qd, Iw = I * w;
    // d(w x I w)/d qd_j = (W e_j) x I w + w x I W e_j; alpha0 of link i = (e_z x k_i) thd_i om.
    Eigen::Matrix<double, 3, 5> F;
    for (int j = 0; j < 5; ++j) F.col(j) = W.col(j).cross(Iw) + w.cross(I * W.col(j));
    if (b >= 2) {
      const int i = b - 2;
      const Eigen::Vector3d ki(kDirY[i], -kDirX[i], 0.0);
      const Eigen::Vector3d zk(-ki.y(), ki.x(), 0.0);
      Eigen::Matrix<double, 3, 5> dalpha = zk * (qd[2 + i] * Vw);
      dalpha.col(2 + i) += zk * om;
      F.noalias() += I * dalpha;
    }
    D.noalias() += W.transpose() * F;
  }
  return D;
}

/// The thesis's model (Ch. 5, sign of lambda fixed, ERRATA D3): tau = H qdd + G, plus for the
/// `thesis` variant the platform load (m_p + 3 m_a)(a_P + g e_z) through Jp^T on the Delta joints.
template <class S>
Vec5<S> thesis_tau(const Model& model, const MassElements<S>& E, const Vec3<S>& th, const Vec5<double>& qdd,
                   double grav, bool with_constraint_forces) {
  using std::cos;
  const Geometry& g = model.geometry;
  const Inertia& in = model.inertia;
  Vec5<S> tau;
  tau[0] = S(in.I_f * qdd[0]);
  tau[1] = S(in.I_f * qdd[1]);
  const double H = (in.m_b / 3 + in.m_a) * g.b * g.b;
  for (int i = 0; i < 3; ++i) tau[2 + i] = S(H * qdd[2 + i]) + S((in.m_b / 2 + in.m_a) * grav * g.b) * cos(th[i]);
  if (with_constraint_forces) {
    const Vec3<S> aP = E.V[1] * qdd + E.beta[1] + Vec3<S>(S(0.0), S(0.0), S(grav));
    tau.template tail<3>() += E.Jp.transpose() * (aP * S(in.m_p + 3 * in.m_a));
  }
  return tau;
}

template <class S>
Vec5<S> model_tau(const Model& model, const MassElements<S>& E, const Vec3<S>& th, const Vec5<double>& qdd,
                  double grav) {
  switch (model.dynamics) {
    case DynamicsVariant::coupled: return coupled_tau<S>(model, E, qdd, grav);
    case DynamicsVariant::thesis: return thesis_tau<S>(model, E, th, qdd, grav, true);
    case DynamicsVariant::thesis_simplified: return thesis_tau<S>(model, E, th, qdd, grav, false);
  }
  return Vec5<S>::Zero();
}

/// d tau / d qd of the model's variant without friction, from the values of E.
template <class S>
Eigen::Matrix<double, 5, 5> model_velocity_jacobian(const Model& model, const MassElements<S>& E) {
  Eigen::Matrix<double, 5, 5> D = Eigen::Matrix<double, 5, 5>::Zero();
  switch (model.dynamics) {
    case DynamicsVariant::coupled: return coupled_velocity_jacobian<S>(model, E);
    case DynamicsVariant::thesis: {  // the platform load through Jp^T: a_P's bias is the only qd term
      const double m = model.inertia.m_p + 3 * model.inertia.m_a;
      D.bottomRows<3>() = m * values_of(E.Jp).transpose() * point_bias_velocity_jacobian<S>(model, E, 1);
      return D;
    }
    case DynamicsVariant::thesis_simplified: return D;
  }
  return D;
}

}  // namespace mpm::detail
