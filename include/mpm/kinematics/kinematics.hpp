#pragma once
/// \file
/// Kinematics of the whole MPM: world pose of P, the 4x5 Jacobian J (xdot = J qdot with
/// x = [x, y, z, phi]), its derivatives, singularity class, condition number, manipulability.
///
/// Typical use (Pinocchio style; nothing allocates):
///   mpm::Data data(model);
///   if (mpm::forward_kinematics(model, data, base, q) == mpm::FkFailure::none) {
///     mpm::jacobian(model, data, base, q);    // A, B, Jp, J, null space
///     mpm::kinematic_indices(model, data);    // singularity, condition number, manipulability
///   }
#include "mpm/kinematics/base.hpp"
#include "mpm/kinematics/delta.hpp"

namespace mpm {

/// Rotation R(phi) about z.
Matrix3 rotation_z(double phi);

/// World position of the Delta base triangle centre B: [x_m - l_b cos phi, y_m - l_b sin phi, h].
Vector3 delta_base_position(const Model& model, const BasePose& base);

/// World pose [x, y, z, phi] of P from the platform position in frame B.
Vector4 world_pose(const Model& model, const BasePose& base, const Vector3& platform);

/// Delta FK then world pose; fills data.platform and data.pose. The wheel angles q(0..1) do not
/// move the end-effector: the base pose does (it is not a function of q).
FkFailure forward_kinematics(const Model& model, Data& data, const BasePose& base, const Vector5& q);

/// Requires forward_kinematics at the same (base, q). Fills A, B, det_a, det_b, Jp, J, null_space.
void jacobian(const Model& model, Data& data, const BasePose& base, const Vector5& q);

/// Requires jacobian at the same (base, q). Fills dJp[k] = dJp/dth_k, dJ[k] = dJ/dth_k and
/// dJ_dphi, all analytic.
void jacobian_derivatives(const Model& model, Data& data, const BasePose& base, const Vector5& q);

/// Time derivative of J along (qdot, phidot) from the derivatives above.
Matrix4x5 jacobian_time_derivative(const Data& data, const Vector5& qd, double phidot);

/// Requires jacobian. Fills singularity, condition_number, manipulability.
void kinematic_indices(const Model& model, Data& data);

/// (lambda_min, lambda_max) of a symmetric positive semi-definite 4x4 matrix (used for cond(J)).
Eigen::Vector2d extreme_eigenvalues_psd(const Eigen::Matrix4d& S);

/// Singularity class from the normalised determinants (|det A|/a^3, min_i |B_ii|/(a b)).
Singularity classify_singularity(double det_a_normalised, double min_b_normalised, double tolerance);

/// All of the above in one call; returns the FK status (the rest is filled only when none).
FkFailure kinematic_analysis(const Model& model, Data& data, const BasePose& base, const Vector5& q);

/// Inverse kinematics of the whole MPM for a world point of P and a given base pose: returns
/// the Delta angles (the wheel angles are free: they do not move P for a fixed base pose).
DeltaIkResult inverse_kinematics_world(const Model& model, const BasePose& base, const Vector3& point);

}  // namespace mpm
