#pragma once
/// \file
/// Position and velocity kinematics of the 3-RRPaR (Delta-like) parallel robot in frame B.
///
/// Limb i (phi_i = i*pi/2) has e_i = e u_i, c_i = u u_i, b_i = b [cos th_i u_i; sin th_i],
/// u_i = (cos phi_i, sin phi_i, 0), and the loop closure |p + c_i - e_i - b_i| = a.
#include <array>

#include "mpm/model/data.hpp"

namespace mpm {

/// Unit direction (cos phi_i, sin phi_i, 0) of limb `limb` (0..2), with exact zeros.
Vector3 limb_direction(int limb);

/// Which IK solution of a limb: `working` has B_ii >= 0 (the knee points outwards, the
/// mode of the thesis's configurations); `other` is the second root.
enum class LimbBranch { working, other };

enum class IkFailure {
  none,
  out_of_reach,   ///< |K| > R: the sphere of the upper link misses the lower link circle
  joint_limit,    ///< both roots lie outside [q_min, q_max] of the limb
  not_finite,     ///< the input has NaN or inf
  assembly_mode,  ///< every limb reaches, but P lies below the plane of the sphere centres
};
const char* to_string(IkFailure f);

struct DeltaIkResult {
  bool reachable = false;
  Vector3 theta = Vector3::Zero();  ///< (th1, th2, th3); meaningful only if reachable
  std::array<LimbBranch, 3> branch{LimbBranch::working, LimbBranch::working, LimbBranch::working};
  IkFailure failure = IkFailure::none;
  int failed_limb = -1;  ///< 0..2 when a limb failed (-1 for assembly_mode)
};

/// Both closed-form roots of one limb, without joint limits (nullopt-like: returns false if
/// the limb cannot reach). theta[0] = working branch, theta[1] = other branch.
bool limb_ik(const Model& model, int limb, const Vector3& platform, std::array<double, 2>& theta);

/// Inverse kinematics: platform position in frame B -> Delta angles. Takes the working branch of
/// each limb when it lies within the joint limits, else the other branch, else unreachable.
DeltaIkResult delta_ik(const Model& model, const Vector3& platform);

enum class FkFailure {
  none,
  no_assembly,  ///< the three spheres do not meet: outside the workspace
  degenerate,   ///< the sphere centres are (nearly) collinear or their plane is vertical
  not_finite,
};
const char* to_string(FkFailure f);

struct DeltaFkResult {
  bool ok = false;
  Vector3 platform = Vector3::Zero();
  FkFailure failure = FkFailure::none;
};

/// Forward kinematics: closed-form intersection of the three spheres (centres e_i + b_i - c_i,
/// radius a), the assembly mode above the plane of the centres (thesis eq. 3.12's + root,
/// see ERRATA K5). Consistent with delta_ik: delta_ik(delta_fk(th)) = th on the working branch.
DeltaFkResult delta_fk(const Model& model, const Vector3& theta);

/// delta_fk into `data`: fills data.platform and the cached cos/sin of the angles.
FkFailure delta_forward_kinematics(const Model& model, Data& data, const Vector3& theta);

/// Requires delta_forward_kinematics (or forward_kinematics) at the same angles: fills data.A,
/// data.B, data.det_a, data.det_b and data.Jp = A^{-1} B from the cached values.
void delta_jacobians(const Model& model, Data& data);

/// Fills data.A, data.B, data.det_a, data.det_b and data.Jp = A^{-1} B for the given angles and
/// platform position (which must satisfy the loop closure, e.g. from delta_fk).
void delta_jacobians(const Model& model, Data& data, const Vector3& theta, const Vector3& platform);

}  // namespace mpm
