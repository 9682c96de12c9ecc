#pragma once
/// \file
/// Task-space dynamics with the extended Jacobian (thesis 5.1) and the model-based controller
/// (thesis 5.3.1).
///
/// Extended task x_E = [x, y, z, phi, x_n] with the self-motion coordinate x_n, xdot_n = n^T qdot
/// (n = unit null vector of J). Then qdot = J_E^+ xdot_E with J_E^+ = [J^+, n] (the thesis's
/// "J_E = [J^+, J_n]") and its inverse J_E = [J; n^T]. Substituting
/// qddot = J_E^+ (xddot_E - Jdot_E qdot) into M qddot + c + g + f = tau and multiplying by
/// J_E^{+T} gives  Hbar xddot_E + Vbar xdot_E + Gbar = J_E^{+T} tau  with
///   Hbar = J_E^{+T} M J_E^+,  Vbar xdot_E = J_E^{+T} (c + f - M J_E^+ Jdot_E qdot),  Gbar = J_E^{+T} g.
/// Vbar is returned as the vector Vbar xdot_E (the factorisation of a quadratic term into a
/// matrix times xdot_E is not unique). Jdot_E = [Jdot; ndot^T], ndot = -J^+ Jdot n.
#include "mpm/dynamics/dynamics.hpp"
#include "mpm/kinematics/kinematics.hpp"

namespace mpm {

struct TaskSpaceDynamics {
  Matrix5 JE = Matrix5::Zero();      ///< [J; n^T]
  Matrix5 JE_inv = Matrix5::Zero();  ///< [J^+, n]
  Matrix5 H_bar = Matrix5::Zero();
  Vector5 V_bar_xd = Vector5::Zero();  ///< Vbar xdot_E
  Vector5 G_bar = Vector5::Zero();
  Vector5 xd_E = Vector5::Zero();  ///< [J qdot; n^T qdot]
};

/// Requires nothing; computes kinematics (into kin) and dynamics terms (into dyn) at (base, q, qd).
/// Throws InputError when the configuration cannot be assembled.
void task_space_dynamics(const Model& model, Data& kin, DynamicsData& dyn, const BasePose& base, const Vector5& q,
                         const Vector5& qd, TaskSpaceDynamics& out);

struct TaskReference {
  Vector5 x = Vector5::Zero();    ///< desired x_E (pose and self-motion coordinate)
  Vector5 xd = Vector5::Zero();   ///< its rate
  Vector5 xdd = Vector5::Zero();  ///< its acceleration
};

struct ControllerGains {
  double kp = 25;  ///< K_P = kp I (thesis: 25)
  double kd = 10;  ///< K_D = kd I (thesis: 10)
};

/// tau = J_E^T [Hbar (xddot_Ed + K_D edot + K_P e) + Vbar xdot_E + Gbar], e = x_Ed - x_E
/// (the heading error wrapped to (-pi, pi]); x_E = [pose, x_n].
Vector5 task_space_control(const TaskSpaceDynamics& ts, const Vector4& pose, double x_n, const TaskReference& ref,
                           const ControllerGains& gains);

}  // namespace mpm
