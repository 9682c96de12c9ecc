#pragma once
/// \file
/// Rigid-body dynamics of the whole MPM in the five independent velocities qdot
/// (docs/dynamics.md):  M(s) qddot + c(s, qdot) + g(s) + f(qdot) = tau.
///
/// The equations are Kane's (the natural orthogonal complement of the nonholonomic base):
/// tau_j = sum_k m_k (a_k + g e_z) . dv_k/dqdot_j + sum_b (I_b alpha_b + w_b x I_b w_b) . dw_b/dqdot_j,
/// with every velocity exact, including what the Delta inherits from the moving base. A flat
/// floor and vertical gravity make the model independent of the base pose (x_m, y_m, phi_m) and
/// of the wheel angles: only th1..th3, qdot and qddot enter (the derivatives say so exactly).
///
/// Like the kinematics, the functions write into an mpm::DynamicsData workspace and do not
/// allocate.
#include "mpm/model/data.hpp"

namespace mpm {

using Matrix5x3 = Eigen::Matrix<double, 5, 3>;
using Matrix5x8 = Eigen::Matrix<double, 5, 8>;

struct DynamicsData {
  explicit DynamicsData(const Model&) {}
  DynamicsData() = default;

  Vector5 tau = Vector5::Zero();       ///< inverse dynamics result (with friction)
  Matrix5 M = Matrix5::Zero();         ///< mass matrix (symmetric for the coupled model)
  Vector5 coriolis = Vector5::Zero();  ///< c(s, qdot): centrifugal, Coriolis, gyroscopic
  Vector5 gravity = Vector5::Zero();   ///< g(s)
  Vector5 friction = Vector5::Zero();  ///< f(qdot)
  Vector5 qdd = Vector5::Zero();       ///< forward dynamics result

  /// d tau / d s with s = (x_m, y_m, phi_m, thL, thR, th1, th2, th3): columns 0..4 are exactly 0.
  Matrix5x8 dtau_ds = Matrix5x8::Zero();
  Matrix5 dtau_dqd = Matrix5::Zero();   ///< d tau / d qdot
  Matrix5 dtau_dqdd = Matrix5::Zero();  ///< d tau / d qddot (= M)
};

/// tau = M qdd + c + g + f for the model's dynamics variant. Returns data.tau.
const Vector5& inverse_dynamics(const Model& model, DynamicsData& data, const Vector5& q, const Vector5& qd,
                                const Vector5& qdd);
/// As inverse_dynamics, but returns false (data.tau unspecified) where it would throw: a
/// non-finite input or a Delta that cannot be assembled. Throws nothing and allocates nothing, for
/// the trial points of a solver's line search, which may leave the model's domain.
bool try_inverse_dynamics(const Model& model, DynamicsData& data, const Vector5& q, const Vector5& qd,
                          const Vector5& qdd) noexcept;

/// Fills data.M, data.coriolis, data.gravity and data.friction at (q, qd).
void dynamics_terms(const Model& model, DynamicsData& data, const Vector5& q, const Vector5& qd);

/// Fills data.M only.
const Matrix5& mass_matrix(const Model& model, DynamicsData& data, const Vector5& q);

/// The two parts of inverse dynamics along a time-scaled path. Traversing the same path 1/s
/// times as fast (qd -> s qd, qdd -> s^2 qdd) scales the rigid-body terms exactly by s^2
/// (velocities are linear in qd, accelerations linear in qdd and quadratic in qd) and leaves
/// gravity as it is:
///     tau(s) = s^2 rate + gravity + f(s qd),   rate = M qdd + c(q, qd),  gravity = g(q).
/// One evaluation gives the torques at every time scale (the online planner's stretch search).
/// Throws InputError like inverse_dynamics.
void time_scaling_terms(const Model& model, const Vector5& q, const Vector5& qd, const Vector5& qdd, Vector5& rate,
                        Vector5& gravity);

/// Smooth friction f = viscous qd + coulomb tanh(qd / coulomb_velocity).
Vector5 friction_torque(const Model& model, const Vector5& qd);

/// qdd = M^{-1} (tau - c - g - f). Returns data.qdd (also fills the terms of dynamics_terms).
const Vector5& forward_dynamics(const Model& model, DynamicsData& data, const Vector5& q, const Vector5& qd,
                                const Vector5& tau);

/// Exact derivatives of inverse dynamics (forward-mode automatic differentiation of the same
/// templated Kane code, 8 directions: th1..th3 and qdot): fills data.tau, data.dtau_ds, data.dtau_dqd, data.dtau_dqdd.
void inverse_dynamics_derivatives(const Model& model, DynamicsData& data, const Vector5& q, const Vector5& qd,
                                  const Vector5& qdd);

struct Energy {
  double kinetic = 0;    ///< 1/2 qd^T M qd (coupled model)
  double potential = 0;  ///< sum m g z, zero level at the floor (cart: at the floor)
  double total() const { return kinetic + potential; }
};

/// Mechanical energy of the coupled model (the thesis variants have no consistent energy).
Energy energy(const Model& model, DynamicsData& data, const Vector5& q, const Vector5& qd);

}  // namespace mpm
