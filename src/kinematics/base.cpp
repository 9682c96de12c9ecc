#include "mpm/kinematics/base.hpp"

#include <cmath>

namespace mpm {

BaseTwist base_twist(const Model& model, double qd_left, double qd_right) {
  const double r = model.geometry.r;
  return {0.5 * r * (qd_left + qd_right), r / model.geometry.d * (qd_right - qd_left)};
}

Eigen::Vector3d base_velocity(const Model& model, const BasePose& pose, double qd_left,
                              double qd_right) {
  const BaseTwist t = base_twist(model, qd_left, qd_right);
  return {t.v * std::cos(pose.phi), t.v * std::sin(pose.phi), t.omega};
}

namespace {
// sin(x)/x and (1 - cos x)/x, accurate near 0 (series below 1e-4: error < 1e-17).
double sinc(double x) { return std::abs(x) < 1e-4 ? 1.0 - x * x / 6.0 : std::sin(x) / x; }
double cosc(double x) {
  return std::abs(x) < 1e-4 ? x / 2.0 - x * x * x / 24.0 : (1.0 - std::cos(x)) / x;
}
}  // namespace

BasePose integrate_base(const Model& model, const BasePose& pose, double qd_left, double qd_right,
                        double dt) {
  const BaseTwist t = base_twist(model, qd_left, qd_right);
  const double dphi = t.omega * dt;
  const double s = t.v * dt;  // arc length
  // Chord in the body frame at the start: (s sinc(dphi), s cosc(dphi)).
  const double fx = s * sinc(dphi);
  const double fy = s * cosc(dphi);
  const double c = std::cos(pose.phi), sn = std::sin(pose.phi);
  return {pose.x + c * fx - sn * fy, pose.y + sn * fx + c * fy, pose.phi + dphi};
}

BasePose integrate_base(const Model& model, const BasePose& pose, double qd0_left, double qd0_right,
                        double qdd_left, double qdd_right, double dt) {
  const BaseTwist t0 = base_twist(model, qd0_left, qd0_right);
  const BaseTwist a = base_twist(model, qdd_left, qdd_right);  // linear in the rates
  // phi(t) = phi0 + w0 t + alpha t^2 / 2; v(t) = v0 + vdot t; x' = v cos phi, y' = v sin phi.
  // 8-point Gauss–Legendre per sub-interval; sub-intervals keep the heading change per piece
  // below 0.05 rad, where the rule's error is below 1e-16 relative.
  static constexpr double kNodes[4] = {0.1834346424956498, 0.5255324099163290,
                                       0.7966664774136267, 0.9602898564975363};
  static constexpr double kWeights[4] = {0.3626837833783620, 0.3137066458778873,
                                         0.2223810344533745, 0.1012285362903763};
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

}  // namespace mpm
