#pragma once
/// \file
/// Redundancy resolution of the 4x5 MPM Jacobian (one degree of redundancy):
///   qdot = J^+ xdot + (I - J^+ J) qdot_s,   J^+ = J^T (J J^T)^{-1}.
/// qdot_s is the gradient of a secondary criterion (thesis Sec. 3.2.5, with its garbled
/// formulas replaced by the standard ones; docs/kinematics.md).
#include "mpm/model/data.hpp"

namespace mpm {

/// J^+ = J^T (J J^T)^{-1} (requires jacobian()).
Matrix5x4 pseudo_inverse(const Data& data);

/// qdot = J^+ xdot + (I - J^+ J) qdot_s. Uses I - J^+ J = n n^T (exact for a full-row-rank
/// 4x5 J with unit null vector n).
Vector5 resolve_redundancy(const Data& data, const Vector4& xdot, const Vector5& qd_secondary);

/// Joint-limit avoidance criterion w(q) = -1/(2n) sum ((q_i - qbar_i)/(q_max_i - q_min_i))^2
/// (Liegeois 1977; Siciliano et al., Robotics, eq. 3.57), maximal at the range centres.
double joint_limit_criterion(const Model& model, const Vector5& q);
/// Its gradient.
Vector5 joint_limit_gradient(const Model& model, const Vector5& q);

/// Gradient of the manipulability w = sqrt(det J J^T) (Yoshikawa 1985) with respect to q:
/// dw/dq_j = w tr(J^+ dJ/dq_j) (requires jacobian_derivatives()). The wheel components are 0
/// (w does not depend on the wheel angles, nor on the heading).
Vector5 manipulability_gradient(const Data& data);

/// Secondary rate qdot_s = k_joint * grad w_joint + k_manip * grad w_manip (both maximised).
Vector5 secondary_rate(const Model& model, const Data& data, const Vector5& q, double k_joint_limits,
                       double k_manipulability);

}  // namespace mpm
