#pragma once
/// \file
/// mpm::Data: every buffer the kinematic algorithms write. Built once from a Model; the
/// algorithms never allocate after that (Pinocchio's Model/Data split).
#include <array>
#include <limits>

#include "mpm/model/model.hpp"

namespace mpm {

/// Singularity classes of thesis Sec. 3.2.4 (its labels; see docs/kinematics.md for the usual
/// Gosselin–Angeles names, which are the other way round).
enum class Singularity {
  none,
  type1,  ///< det A = 0 only: parallel ("direct", Gosselin–Angeles type II) singularity
  type2,  ///< det B = 0 only: serial ("inverse", Gosselin–Angeles type I) singularity
  type3,  ///< both
};
const char* to_string(Singularity s);

/// Base pose (x_m, y_m, phi_m) of the mobile platform M in the world frame.
struct BasePose {
  double x = 0;
  double y = 0;
  double phi = 0;
};

struct Data {
  explicit Data(const Model&) {}
  Data() = default;

  // --- parallel robot, frame B -------------------------------------------------------------
  Vector3 platform = Vector3::Zero();                                           ///< ^B p, platform centre P in frame B
  Vector3 theta = Vector3::Constant(std::numeric_limits<double>::quiet_NaN());  ///< angles of the cache
  Vector3 cos_theta = Vector3::Zero();  ///< cos(th_i), cached by the forward kinematics
  Vector3 sin_theta = Vector3::Zero();  ///< sin(th_i)
  Matrix3 A = Matrix3::Zero();          ///< rows (p + c_i - e_i - b_i)^T
  Vector3 B = Vector3::Zero();          ///< diagonal of B
  Matrix3 Jp = Matrix3::Zero();         ///< A^{-1} B
  double det_a = 0;
  double det_b = 0;
  /// dJp/dth_k, k = 0..2 (filled by jacobian_derivatives).
  std::array<Matrix3, 3> dJp{Matrix3::Zero(), Matrix3::Zero(), Matrix3::Zero()};

  // --- whole MPM, world frame -----------------------------------------------------------------
  Vector4 pose = Vector4::Zero();        ///< [x, y, z, phi] of P in the world
  Matrix4x5 J = Matrix4x5::Zero();       ///< xdot = J qdot
  Vector5 null_space = Vector5::Zero();  ///< unit n with J n = 0 (self-motion direction)
  /// dJ/dth_k (k = 0..2) and dJ/dphi (filled by jacobian_derivatives).
  std::array<Matrix4x5, 3> dJ{Matrix4x5::Zero(), Matrix4x5::Zero(), Matrix4x5::Zero()};
  Matrix4x5 dJ_dphi = Matrix4x5::Zero();

  // --- indices ----------------------------------------------------------------------------
  Singularity singularity = Singularity::none;
  double condition_number = 0;  ///< sigma_max/sigma_min of J (inf at det A = 0)
  double manipulability = 0;    ///< sqrt(det J J^T)
};

}  // namespace mpm
