#include "mpm/kinematics/redundancy.hpp"

#include <Eigen/Cholesky>

namespace mpm {

Matrix5x4 pseudo_inverse(const Data& data) {
  const Eigen::Matrix4d JJt = data.J * data.J.transpose();
  return data.J.transpose() * JJt.llt().solve(Eigen::Matrix4d::Identity());
}

Vector5 resolve_redundancy(const Data& data, const Vector4& xdot, const Vector5& qd_secondary) {
  const Eigen::Matrix4d JJt = data.J * data.J.transpose();
  const Vector5 particular = data.J.transpose() * JJt.llt().solve(xdot);
  const Vector5& n = data.null_space;
  return particular + n * n.dot(qd_secondary);
}

double joint_limit_criterion(const Model& model, const Vector5& q) {
  const Vector5 range = model.limits.q_max - model.limits.q_min;
  const Vector5 mid = 0.5 * (model.limits.q_max + model.limits.q_min);
  return -((q - mid).cwiseQuotient(range)).squaredNorm() / (2.0 * 5);
}

Vector5 joint_limit_gradient(const Model& model, const Vector5& q) {
  const Vector5 range = model.limits.q_max - model.limits.q_min;
  const Vector5 mid = 0.5 * (model.limits.q_max + model.limits.q_min);
  return -(q - mid).cwiseQuotient(range.cwiseProduct(range)) / 5.0;
}

Vector5 manipulability_gradient(const Data& data) {
  const Matrix5x4 Jpinv = pseudo_inverse(data);
  const double w = std::sqrt(std::max(0.0, (data.J * data.J.transpose()).determinant()));
  Vector5 grad = Vector5::Zero();
  // d sqrt(det JJ^T) = w tr((JJ^T)^{-1} J dJ^T) = w tr(J^+ dJ) (Jacobi's formula).
  for (int k = 0; k < 3; ++k) grad[2 + k] = w * (Jpinv * data.dJ[k]).trace();
  return grad;
}

Vector5 secondary_rate(const Model& model, const Data& data, const Vector5& q, double k_joint_limits,
                       double k_manipulability) {
  return k_joint_limits * joint_limit_gradient(model, q) + k_manipulability * manipulability_gradient(data);
}

}  // namespace mpm
