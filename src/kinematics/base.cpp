#include "mpm/kinematics/base.hpp"

#include <cmath>

namespace mpm {

BaseTwist base_twist(const Model& model, double qd_left, double qd_right) {
  const double r = model.geometry.r;
  return {0.5 * r * (qd_left + qd_right), r / model.geometry.d * (qd_right - qd_left)};
}

Eigen::Vector3d base_velocity(const Model& model, const BasePose& pose, double qd_left, double qd_right) {
  const BaseTwist t = base_twist(model, qd_left, qd_right);
  return {t.v * std::cos(pose.phi), t.v * std::sin(pose.phi), t.omega};
}

namespace {
// sin(x)/x and (1 - cos x)/x, accurate near 0 (series below 1e-4: error < 1e-17).
double sinc(double x) { return std::abs(x) < 1e-4 ? 1.0 - x * x / 6.0 : std::sin(x) / x; }
double cosc(double x) { return std::abs(x) < 1e-4 ? x / 2.0 - x * x * x / 24.0 : (1.0 - std::cos(x)) / x; }
}  // namespace

BasePose integrate_base(const Model& model, const BasePose& pose, double qd_left, double qd_right, double dt) {
  const BaseTwist t = base_twist(model, qd_left, qd_right);
  const double dphi = t.omega * dt;
  const double s = t.v * dt;  // arc length
  // Chord in the body frame at the start: (s sinc(dphi), s cosc(dphi)).
  const double fx = s * sinc(dphi);
  const double fy = s * cosc(dphi);
  const double c = std::cos(pose.phi), sn = std::sin(pose.phi);
  return {pose.x + c * fx - sn * fy, pose.y + sn * fx + c * fy, pose.phi + dphi};
}

BasePose integrate_base(const Model& model, const BasePose& pose, double qd0_left, double qd0_right, double qdd_left,
                        double qdd_right, double dt) {
  const BaseTwist t0 = base_twist(model, qd0_left, qd0_right);
  const BaseTwist a = base_twist(model, qdd_left, qdd_right);  // linear in the rates
  // phi(t) = phi0 + w0 t + alpha t^2 / 2; v(t) = v0 + vdot t; x' = v cos phi, y' = v sin phi.
  // 8-point Gauss–Legendre per sub-interval; sub-intervals keep the heading change per piece
  // below 0.05 rad, where the rule's error is below 1e-16 relative.
  static constexpr double kNodes[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267, 0.9602898564975363};
  static constexpr double kWeights[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745,
                                         0.1012285362903763};
  const double max_rate = std::abs(t0.omega) + std::abs(a.omega) * std::abs(dt);
  const int pieces = std::max(1, static_cast<int>(std::ceil(max_rate * std::abs(dt) / 0.05)));
  const double hp = dt / pieces;
  double x = pose.x, y = pose.y;
  for (int p = 0; p < pieces; ++p) {
    const double mid = (p + 0.5) * hp;
    for (int k = 0; k < 4; ++k) {
      for (int sgn = -1; sgn <= 1; sgn += 2) {
        const double tt = mid + sgn * kNodes[k] * 0.5 * hp;
        const double v = t0.v + a.v * tt;
        const double ph = pose.phi + t0.omega * tt + 0.5 * a.omega * tt * tt;
        const double w = kWeights[k] * 0.5 * hp;
        x += w * v * std::cos(ph);
        y += w * v * std::sin(ph);
      }
    }
  }
  return {x, y, pose.phi + t0.omega * dt + 0.5 * a.omega * dt * dt};
}

BasePose integrate_base_polynomial(const Model& model, const BasePose& pose, const Eigen::Vector2d& qd0,
                                   const Eigen::Vector2d& qdd0, const Eigen::Vector2d& qddd, double dt,
                                   Eigen::Matrix<double, 3, 8>* jacobian) {
  // Nodes and weights of 8-point Gauss–Legendre on [0, 1].
  static constexpr double kHalfNodes[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267,
                                           0.9602898564975363};
  static constexpr double kHalfWeights[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745,
                                             0.1012285362903763};
  const double r = model.geometry.r, d = model.geometry.d;
  // Forward speed and yaw rate are linear in the wheel quantities: v = cv . w, omega = cw . w.
  const Eigen::Vector2d cv(0.5 * r, 0.5 * r), cw(-r / d, r / d);
  const double v0 = cv.dot(qd0), v1 = cv.dot(qdd0), v2 = cv.dot(qddd);
  const double w0 = cw.dot(qd0), w1 = cw.dot(qdd0), w2 = cw.dot(qddd);
  double x = 0, y = 0;
  Eigen::Matrix<double, 3, 8> J = Eigen::Matrix<double, 3, 8>::Zero();
  for (int k = 0; k < 8; ++k) {
    const double s = 0.5 + (k < 4 ? -0.5 : 0.5) * kHalfNodes[k % 4];
    const double wq = 0.5 * kHalfWeights[k % 4] * dt;  // quadrature weight on [0, dt]
    const double t = s * dt;
    const double v = v0 + v1 * t + 0.5 * v2 * t * t;
    const double ph = pose.phi + w0 * t + 0.5 * w1 * t * t + w2 * t * t * t / 6.0;
    const double c = std::cos(ph), sn = std::sin(ph);
    x += wq * v * c;
    y += wq * v * sn;
    if (jacobian) {
      // d(v cos phi) = dv cos phi - v sin phi dphi, per input; dt also moves the node.
      const double dv[3] = {1.0, t, 0.5 * t * t};              // d v / d(qd, qdd, qddd) per unit of cv
      const double dp[3] = {t, 0.5 * t * t, t * t * t / 6.0};  // d phi / d(...) per unit of cw
      for (int m = 0; m < 3; ++m)
        for (int wheel = 0; wheel < 2; ++wheel) {
          const int col = 1 + 2 * m + wheel;
          const double a = dv[m] * cv[wheel], b = dp[m] * cw[wheel];
          J(0, col) += wq * (a * c - v * sn * b);
          J(1, col) += wq * (a * sn + v * c * b);
        }
      const double vdot = v1 + v2 * t, phdot = w0 + w1 * t + 0.5 * w2 * t * t;
      // d/d dt of wq * g(s dt) = (wq/dt) g + wq g' s.
      J(0, 7) += (0.5 * kHalfWeights[k % 4]) * v * c + wq * s * (vdot * c - v * sn * phdot);
      J(1, 7) += (0.5 * kHalfWeights[k % 4]) * v * sn + wq * s * (vdot * sn + v * c * phdot);
    }
  }
  const double dphi = w0 * dt + 0.5 * w1 * dt * dt + w2 * dt * dt * dt / 6.0;
  if (jacobian) {
    J(0, 0) = -y;
    J(1, 0) = x;
    J(2, 0) = 1;
    for (int wheel = 0; wheel < 2; ++wheel) {
      J(2, 1 + wheel) = cw[wheel] * dt;
      J(2, 3 + wheel) = cw[wheel] * 0.5 * dt * dt;
      J(2, 5 + wheel) = cw[wheel] * dt * dt * dt / 6.0;
    }
    J(2, 7) = w0 + w1 * dt + 0.5 * w2 * dt * dt;
    *jacobian = J;
  }
  return {pose.x + x, pose.y + y, pose.phi + dphi};
}

}  // namespace mpm
