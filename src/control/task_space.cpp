#include "mpm/control/task_space.hpp"

#include <cmath>

#include "mpm/io/error.hpp"
#include "mpm/kinematics/redundancy.hpp"

namespace mpm {

void task_space_dynamics(const Model& model, Data& kin, DynamicsData& dyn, const BasePose& base, const Vector5& q,
                         const Vector5& qd, TaskSpaceDynamics& out) {
  const FkFailure f = kinematic_analysis(model, kin, base, q);
  if (f != FkFailure::none) throw InputError("task-space dynamics", to_string(f));
  jacobian_derivatives(model, kin, base, q);
  dynamics_terms(model, dyn, q, qd);
  const Matrix5x4 Jpinv = pseudo_inverse(kin);
  const Vector5& n = kin.null_space;
  out.JE.topRows<4>() = kin.J;
  out.JE.row(4) = n.transpose();
  out.JE_inv.leftCols<4>() = Jpinv;
  out.JE_inv.col(4) = n;
  const double phidot = (model.geometry.r / model.geometry.d) * (qd[1] - qd[0]);
  const Matrix4x5 Jdot = jacobian_time_derivative(kin, qd, phidot);
  const Vector5 ndot = -Jpinv * (Jdot * n);
  Vector5 JEdot_qd;
  JEdot_qd.head<4>() = Jdot * qd;
  JEdot_qd[4] = ndot.dot(qd);
  out.xd_E = out.JE * qd;
  out.H_bar = out.JE_inv.transpose() * dyn.M * out.JE_inv;
  out.V_bar_xd = out.JE_inv.transpose() * (dyn.coriolis + dyn.friction - dyn.M * (out.JE_inv * JEdot_qd));
  out.G_bar = out.JE_inv.transpose() * dyn.gravity;
}

Vector5 task_space_control(const TaskSpaceDynamics& ts, const Vector4& pose, double x_n, const TaskReference& ref,
                           const ControllerGains& gains) {
  Vector5 e;
  e.head<4>() = ref.x.head<4>() - pose;
  e[3] = std::remainder(e[3], 2 * M_PI);
  e[4] = ref.x[4] - x_n;
  const Vector5 edot = ref.xd - ts.xd_E;
  const Vector5 u = ref.xdd + gains.kd * edot + gains.kp * e;
  return ts.JE.transpose() * (ts.H_bar * u + ts.V_bar_xd + ts.G_bar);
}

}  // namespace mpm
