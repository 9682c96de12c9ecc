#pragma once
/// \file
/// Differential-drive base kinematics (thesis eq. 3.1): no slip, left wheel at +d/2 on Y_M.
#include "mpm/model/data.hpp"

namespace mpm {

/// Forward speed v and yaw rate omega of M from the wheel rates.
struct BaseTwist {
  double v = 0;
  double omega = 0;
};

BaseTwist base_twist(const Model& model, double qd_left, double qd_right);

/// World-frame rates (xdot_m, ydot_m, phidot) of the base.
Eigen::Vector3d base_velocity(const Model& model, const BasePose& pose, double qd_left, double qd_right);

/// Exact pose after `dt` seconds with constant wheel rates (a circular arc or a segment).
BasePose integrate_base(const Model& model, const BasePose& pose, double qd_left, double qd_right, double dt);

/// Pose after `dt` seconds with wheel rates varying linearly in time:
/// qd(t) = qd0 + qdd * t. phi(t) is quadratic and exact; x, y are integrated with
/// composite 8-point Gauss–Legendre quadrature on sub-intervals short enough that the
/// error is at round-off level (docs/kinematics.md).
BasePose integrate_base(const Model& model, const BasePose& pose, double qd0_left, double qd0_right, double qdd_left,
                        double qdd_right, double dt);

/// Base pose after `dt` with wheel rates quadratic in time, qd(t) = qd0 + qdd0 t + qddd t^2/2
/// (constant jerk; the planner's piecewise-linear accelerations). phi(t) is cubic and exact;
/// x, y use 8-point Gauss–Legendre on [0, dt], whose error is at round-off for the planner's
/// intervals (heading change per interval well below 0.5 rad; docs/kinematics.md).
/// If `jacobian` is given it receives d(x, y, phi)/d(phi0, qdL, qdR, qddL, qddR, qdddL, qdddR, dt)
/// (x0 and y0 enter with identity).
BasePose integrate_base_polynomial(const Model& model, const BasePose& pose, const Eigen::Vector2d& qd0,
                                   const Eigen::Vector2d& qdd0, const Eigen::Vector2d& qddd, double dt,
                                   Eigen::Matrix<double, 3, 8>* jacobian = nullptr);

}  // namespace mpm
