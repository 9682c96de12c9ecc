// Differential-drive base kinematics (thesis eq. 3.1): the twist from the wheel rates, and the
// exact pose integration for constant and linearly varying wheel rates, checked against the
// no-slip conditions at the wheels and a fine RK4 integration of the unicycle ODE.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "mpm/kinematics/base.hpp"
#include "test_util.hpp"

namespace {

using mpm::BasePose;
using mpm_test::kPi;
using mpm_test::Rng;

const mpm::Model& model() { return mpm::default_model(); }
double r() { return model().geometry.r; }
double d() { return model().geometry.d; }

double pose_err(const BasePose& p, const Eigen::Vector3d& ref) {
  return std::max({std::abs(p.x - ref[0]), std::abs(p.y - ref[1]), std::abs(p.phi - ref[2])});
}
Eigen::Vector3d vec(const BasePose& p) { return {p.x, p.y, p.phi}; }

TEST(BaseKinematics, VelocityFromWheelRates) {
  ASSERT_GT(r(), 0);
  ASSERT_GT(d(), 0);
  // Equal rates: straight ahead at r * rate, no turning.
  for (double phi : {0.0, 0.7, -2.5}) {
    const Eigen::Vector3d v = mpm::base_velocity(model(), BasePose{1, 2, phi}, 2.0, 2.0);
    EXPECT_NEAR(v[0], 2.0 * r() * std::cos(phi), 1e-15);
    EXPECT_NEAR(v[1], 2.0 * r() * std::sin(phi), 1e-15);
    EXPECT_EQ(v[2], 0.0);
  }
  // Right wheel faster: turns left (counter-clockwise), phidot = (r/d)(qd_R - qd_L).
  const Eigen::Vector3d left_turn = mpm::base_velocity(model(), BasePose{}, 1.0, 3.0);
  EXPECT_GT(left_turn[2], 0.0);
  EXPECT_NEAR(left_turn[2], r() / d() * 2.0, 1e-15);
  // Opposite rates: turn on the spot.
  const Eigen::Vector3d spin = mpm::base_velocity(model(), BasePose{0, 0, 0.3}, -1.5, 1.5);
  EXPECT_NEAR(spin[0], 0.0, 1e-16);
  EXPECT_NEAR(spin[1], 0.0, 1e-16);
  EXPECT_NEAR(spin[2], 3.0 * r() / d(), 1e-15);
  // No slip: the contact velocity of the left wheel (at +d/2 on Y_M) is r qd_L along the heading,
  // of the right wheel (at -d/2) r qd_R; no lateral velocity of M (nonholonomic constraint).
  Rng rng(1);
  for (int s = 0; s < 200; ++s) {
    const double phi = rng.uniform(-kPi, kPi), qL = rng.uniform(-10, 10), qR = rng.uniform(-10, 10);
    const Eigen::Vector3d v = mpm::base_velocity(model(), BasePose{0, 0, phi}, qL, qR);
    const Eigen::Vector2d fwd(std::cos(phi), std::sin(phi)), lat(-std::sin(phi), std::cos(phi));
    const Eigen::Vector2d vm = v.head<2>();
    // velocity of a body point at body offset (0, y): vm + omega * (-y) * fwd ... in world:
    // v_point = vm + omega * z x (y lat) = vm - omega * y * fwd.
    const Eigen::Vector2d v_left = vm - v[2] * (d() / 2) * fwd;
    const Eigen::Vector2d v_right = vm + v[2] * (d() / 2) * fwd;
    EXPECT_NEAR(v_left.dot(fwd), r() * qL, 1e-13);
    EXPECT_NEAR(v_right.dot(fwd), r() * qR, 1e-13);
    EXPECT_NEAR(v_left.dot(lat), 0.0, 1e-13);
    EXPECT_NEAR(vm.dot(lat), 0.0, 1e-13);
    const mpm::BaseTwist t = mpm::base_twist(model(), qL, qR);
    EXPECT_NEAR(t.v, vm.dot(fwd), 1e-13);
    EXPECT_NEAR(t.omega, v[2], 1e-15);
  }
}

TEST(BaseKinematics, ConstantRatesMatchFineRk4) {
  Rng rng(2);
  double worst = 0;
  for (int s = 0; s < 100; ++s) {
    const BasePose p0{rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-kPi, kPi)};
    const double qL = rng.uniform(-10, 10), qR = rng.uniform(-10, 10), T = rng.uniform(0.1, 2.0);
    const BasePose p = mpm::integrate_base(model(), p0, qL, qR, T);
    const Eigen::Vector3d ref = mpm_test::rk4_unicycle(r(), d(), vec(p0), qL, qR, 0, 0, T, 20000);
    worst = std::max(worst, pose_err(p, ref));
    // The exact arc: constant speed v and yaw rate omega, |chord| = 2 (v/omega) sin(omega T / 2).
    const double v = 0.5 * r() * (qL + qR), om = r() / d() * (qR - qL);
    const double chord = std::hypot(p.x - p0.x, p.y - p0.y);
    EXPECT_NEAR(chord, std::abs(2 * v / om * std::sin(om * T / 2)), 1e-12);
    EXPECT_NEAR(p.phi, p0.phi + om * T, 1e-14);
  }
  std::cout << "[ info     ] constant rates: max |integrate_base - RK4| " << worst << "\n";
  EXPECT_LT(worst, 1e-12);
}

TEST(BaseKinematics, StraightLineAndNearStraightLimit) {
  const BasePose p0{0.5, -1.0, 0.9};
  // Exactly straight: a segment of length r qd T along the heading.
  const BasePose s = mpm::integrate_base(model(), p0, 3.0, 3.0, 2.0);
  EXPECT_NEAR(s.x, p0.x + r() * 3.0 * 2.0 * std::cos(p0.phi), 1e-15);
  EXPECT_NEAR(s.y, p0.y + r() * 3.0 * 2.0 * std::sin(p0.phi), 1e-15);
  EXPECT_EQ(s.phi, p0.phi);
  // omega -> 0: continuous through the small-angle branch, and equal to the RK4 reference.
  for (double dq : {1e-12, 1e-9, 1e-6, 1e-5, 4.9e-4, 5.0e-4, 5.1e-4, 1e-3, 1e-2}) {
    for (double sign : {-1.0, 1.0}) {
      const double qL = 3.0 - sign * dq / 2, qR = 3.0 + sign * dq / 2;
      const BasePose p = mpm::integrate_base(model(), p0, qL, qR, 2.0);
      const Eigen::Vector3d ref = mpm_test::rk4_unicycle(r(), d(), vec(p0), qL, qR, 0, 0, 2.0, 2000);
      EXPECT_LT(pose_err(p, ref), 1e-12) << dq;
      // Deviation from the straight segment is the sagitta-like offset ~ v T * omega T / 2.
      const double om = r() / d() * (qR - qL);
      const double lateral = -(p.x - s.x) * std::sin(p0.phi) + (p.y - s.y) * std::cos(p0.phi);
      EXPECT_NEAR(lateral, r() * 3.0 * 2.0 * om * 2.0 / 2, 1e-3 * om * om + 2e-15);
    }
  }
}

TEST(BaseKinematics, PureRotation) {
  const BasePose p0{1.5, 2.5, -0.4};
  for (double w : {0.3, -2.0, 10.0}) {
    const BasePose p = mpm::integrate_base(model(), p0, -w, w, 1.7);
    EXPECT_NEAR(p.x, p0.x, 1e-15);
    EXPECT_NEAR(p.y, p0.y, 1e-15);
    EXPECT_NEAR(p.phi, p0.phi + 2 * w * r() / d() * 1.7, 1e-14);
  }
  // Integrating forward then backward returns to the start.
  const BasePose a = mpm::integrate_base(model(), p0, 1.2, 4.0, 0.8);
  const BasePose b = mpm::integrate_base(model(), a, 1.2, 4.0, -0.8);
  EXPECT_LT(pose_err(b, vec(p0)), 1e-14);
  // Group property: two half steps = one full step.
  const BasePose h1 = mpm::integrate_base(model(), p0, 1.2, 4.0, 0.4);
  const BasePose h2 = mpm::integrate_base(model(), h1, 1.2, 4.0, 0.4);
  EXPECT_LT(pose_err(h2, vec(a)), 1e-14);
}

TEST(BaseKinematics, LinearRatesMatchFineRk4) {
  Rng rng(3);
  double worst = 0;
  for (int s = 0; s < 100; ++s) {
    const BasePose p0{rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-kPi, kPi)};
    const double qL = rng.uniform(-5, 5), qR = rng.uniform(-5, 5);
    const double aL = rng.uniform(-5, 5), aR = rng.uniform(-5, 5), T = rng.uniform(0.1, 2.0);
    const BasePose p = mpm::integrate_base(model(), p0, qL, qR, aL, aR, T);
    const Eigen::Vector3d ref = mpm_test::rk4_unicycle(r(), d(), vec(p0), qL, qR, aL, aR, T, 20000);
    worst = std::max(worst, pose_err(p, ref));
    // Heading is exactly quadratic.
    const double om0 = r() / d() * (qR - qL), alpha = r() / d() * (aR - aL);
    EXPECT_NEAR(p.phi, p0.phi + om0 * T + 0.5 * alpha * T * T, 1e-14);
  }
  std::cout << "[ info     ] linear rates: max |integrate_base - RK4| " << worst << "\n";
  EXPECT_LT(worst, 1e-12);
}

TEST(BaseKinematics, LinearRatesConsistency) {
  Rng rng(4);
  for (int s = 0; s < 100; ++s) {
    const BasePose p0{rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-kPi, kPi)};
    const double qL = rng.uniform(-10, 10), qR = rng.uniform(-10, 10), T = rng.uniform(0.1, 3.0);
    // Zero acceleration gives the constant-rate arc.
    const BasePose a = mpm::integrate_base(model(), p0, qL, qR, 0.0, 0.0, T);
    const BasePose b = mpm::integrate_base(model(), p0, qL, qR, T);
    EXPECT_LT(pose_err(a, vec(b)), 1e-13);
    // Splitting the interval: rates at the split are qd0 + qdd t1.
    const double aL = rng.uniform(-5, 5), aR = rng.uniform(-5, 5), t1 = rng.uniform(0, T);
    const BasePose full = mpm::integrate_base(model(), p0, qL, qR, aL, aR, T);
    const BasePose m = mpm::integrate_base(model(), p0, qL, qR, aL, aR, t1);
    const BasePose rest = mpm::integrate_base(model(), m, qL + aL * t1, qR + aR * t1, aL, aR, T - t1);
    EXPECT_LT(pose_err(rest, vec(full)), 1e-12);
    // Straight line with equal accelerations: distance r (qd T + qdd T^2 / 2).
    const BasePose st = mpm::integrate_base(model(), p0, qL, qL, aL, aL, T);
    const double dist = r() * (qL * T + 0.5 * aL * T * T);
    EXPECT_NEAR(st.x, p0.x + dist * std::cos(p0.phi), 1e-13);
    EXPECT_NEAR(st.y, p0.y + dist * std::sin(p0.phi), 1e-13);
    EXPECT_NEAR(st.phi, p0.phi, 1e-15);
  }
}

}  // namespace
