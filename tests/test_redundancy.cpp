// Redundancy resolution of the 4x5 MPM Jacobian: pseudo-inverse, null-space projection, and
// the secondary criteria (joint-limit avoidance, manipulability) with their gradients, checked
// against the Moore–Penrose conditions and central finite differences.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "mpm/kinematics/kinematics.hpp"
#include "mpm/kinematics/redundancy.hpp"
#include "test_util.hpp"

namespace {

using mpm::BasePose;
using mpm::Data;
using mpm::Matrix4x5;
using mpm::Matrix5;
using mpm::Matrix5x4;
using mpm::Vector3;
using mpm::Vector4;
using mpm::Vector5;
using mpm_test::central_diff_scalar;
using mpm_test::Geo;
using mpm_test::make_q;
using mpm_test::random_base;
using mpm_test::Rng;

const mpm::Model& model() { return mpm::default_model(); }

bool analyse(Data& data, const BasePose& base, const Vector5& q) { return mpm_test::analyse(model(), data, base, q); }

// Well-conditioned random configuration within the limits, with room for FD stencils.
Vector3 random_regular_theta(Rng& rng) { return mpm_test::random_regular_theta_in_limits(model(), rng, 2e-3, 0.05); }

// sqrt(det J J^T), computed here from J (Yoshikawa's measure).
double manipulability_of(const Matrix4x5& J) { return std::sqrt((J * J.transpose()).determinant()); }

// ------------------------------------------------------------------------------------------
TEST(Redundancy, PseudoInverseSatisfiesMoorePenrose) {
  Rng rng(1);
  double worst = 0;
  for (int s = 0; s < 300; ++s) {
    Data data(model());
    ASSERT_TRUE(
        analyse(data, random_base(rng), make_q(rng.uniform(-5, 5), rng.uniform(-5, 5), random_regular_theta(rng))));
    const Matrix4x5& J = data.J;
    const Matrix5x4 P = mpm::pseudo_inverse(data);
    const double sJ = J.norm(), sP = P.norm();
    worst = std::max(worst, (J * P - Eigen::Matrix4d::Identity()).norm());  // J J+ = I4 (full row rank)
    worst = std::max(worst, (J * P * J - J).norm() / sJ);                   // J J+ J = J
    worst = std::max(worst, (P * J * P - P).norm() / sP);                   // J+ J J+ = J+
    worst = std::max(worst, ((J * P).transpose() - J * P).norm());          // (J J+)^T = J J+
    worst = std::max(worst, ((P * J).transpose() - P * J).norm());          // (J+ J)^T = J+ J
    // I - J+ J is the projector onto the null space: n n^T with the unit null vector.
    const Vector5& n = data.null_space;
    worst = std::max(worst, (Matrix5::Identity() - P * J - n * n.transpose()).norm());
  }
  std::cout << "[ info     ] max Moore-Penrose residual " << worst << "\n";
  EXPECT_LT(worst, 1e-11);
}

TEST(Redundancy, ResolvedRatesTrackTaskAndNullSpaceIsInvisible) {
  Rng rng(2);
  double worst_track = 0, worst_null = 0;
  for (int s = 0; s < 300; ++s) {
    Data data(model());
    ASSERT_TRUE(analyse(data, random_base(rng), make_q(0, 0, random_regular_theta(rng))));
    const Vector4 xd = rng.uniformN<4>(-1, 1);
    const Vector5 qs = rng.uniformN<5>(-1, 1);
    const Vector5 q0 = mpm::resolve_redundancy(data, xd, Vector5::Zero());
    const Vector5 q1 = mpm::resolve_redundancy(data, xd, qs);
    worst_track = std::max(worst_track, (data.J * q0 - xd).norm() / xd.norm());
    worst_track = std::max(worst_track, (data.J * q1 - xd).norm() / xd.norm());
    // q0 is the minimum-norm solution: orthogonal to the null space.
    EXPECT_LT(std::abs(q0.dot(data.null_space)), 1e-12 * q0.norm());
    EXPECT_LT((q0 - mpm::pseudo_inverse(data) * xd).norm(), 1e-12 * q0.norm());
    // The secondary rate changes qdot by its null-space component only.
    const Vector5 dq = q1 - q0;
    const double qn = data.null_space.dot(qs);
    EXPECT_GT(dq.norm(), 1e-3 * std::abs(qn));
    EXPECT_LT((dq - qn * data.null_space).norm(), 1e-12);
    worst_null = std::max(worst_null, (data.J * dq).norm());
  }
  std::cout << "[ info     ] max rel |J qdot - xdot| " << worst_track << ", max |J (null part)| " << worst_null << "\n";
  EXPECT_LT(worst_track, 1e-11);
  EXPECT_LT(worst_null, 1e-11);
}

// ------------------------------------------------------------------------------------------
TEST(Redundancy, JointLimitCriterionAndGradient) {
  const mpm::Limits& L = model().limits;
  const Vector5 mid = 0.5 * (L.q_min + L.q_max);
  const Vector5 range = L.q_max - L.q_min;
  // Definition (Liegeois): w = -1/(2n) sum ((q_i - mid_i)/range_i)^2, n = 5.
  EXPECT_DOUBLE_EQ(mpm::joint_limit_criterion(model(), mid), 0.0);
  Rng rng(3);
  double worst = 0;
  for (int s = 0; s < 300; ++s) {
    Vector5 q;
    for (int i = 0; i < 5; ++i) q[i] = rng.uniform(L.q_min[i], L.q_max[i]);
    double w = 0;
    for (int i = 0; i < 5; ++i) w += std::pow((q[i] - mid[i]) / range[i], 2);
    w *= -1.0 / 10.0;
    EXPECT_NEAR(mpm::joint_limit_criterion(model(), q), w, 1e-15);
    EXPECT_LT(mpm::joint_limit_criterion(model(), q), 0.0);
    const Vector5 grad = mpm::joint_limit_gradient(model(), q);
    Vector5 fd;
    for (int i = 0; i < 5; ++i)
      fd[i] = central_diff_scalar(
          [&](double h) { return mpm::joint_limit_criterion(model(), q + h * Vector5::Unit(i)); }, 1e-3);
    worst = std::max(worst, (grad - fd).norm() / fd.norm());
    // The gradient points to the range centres.
    for (int i = 0; i < 5; ++i) EXPECT_LE(grad[i] * (q[i] - mid[i]), 0.0);
  }
  EXPECT_LT(worst, 1e-7);
}

TEST(Redundancy, ManipulabilityGradientMatchesFiniteDifferences) {
  Rng rng(4);
  double worst = 0;
  for (int s = 0; s < 300; ++s) {
    const BasePose base = random_base(rng);
    const Vector3 th = random_regular_theta(rng);
    Data data(model());
    ASSERT_TRUE(analyse(data, base, make_q(0.3, -0.2, th)));
    EXPECT_NEAR(data.manipulability, manipulability_of(data.J), 1e-12 * data.manipulability);
    const Vector5 grad = mpm::manipulability_gradient(data);
    EXPECT_EQ(grad[0], 0.0);
    EXPECT_EQ(grad[1], 0.0);
    auto w_at = [&](const BasePose& b, const Vector5& q) {
      Data d(model());
      EXPECT_EQ(mpm::kinematic_analysis(model(), d, b, q), mpm::FkFailure::none);
      return manipulability_of(d.J);
    };
    Vector3 fd;
    for (int k = 0; k < 3; ++k)
      fd[k] =
          central_diff_scalar([&](double h) { return w_at(base, make_q(0.3, -0.2, th + h * Vector3::Unit(k))); }, 1e-4);
    worst = std::max(worst, (grad.tail<3>() - fd).norm() / std::max(fd.norm(), 1e-3 * data.manipulability));
    // Invariance: neither the heading, the base position nor the wheel angles change w.
    const double w0 = manipulability_of(data.J);
    for (double dphi : {0.5, -2.0, 3.0}) {
      EXPECT_NEAR(w_at(BasePose{base.x + 1, base.y - 2, base.phi + dphi}, make_q(0.3, -0.2, th)), w0, 1e-12 * w0);
    }
    EXPECT_NEAR(w_at(base, make_q(7.0, -4.0, th)), w0, 1e-12 * w0);
  }
  std::cout << "[ info     ] max rel. error manipulability gradient vs FD " << worst << "\n";
  EXPECT_LT(worst, 1e-7);
}

// ------------------------------------------------------------------------------------------
// A small secondary-task step through the null space: the criterion improves, the end-effector
// stays still to first order.
TEST(Redundancy, SecondaryTaskStepImprovesCriterionAndKeepsEndEffector) {
  const Geo g(model());
  Rng rng(5);
  int improved_m = 0, improved_j = 0, n_cases = 0;
  for (int s = 0; s < 100; ++s) {
    const BasePose base = random_base(rng);
    const Vector3 th = random_regular_theta(rng);
    const Vector5 q = make_q(rng.uniform(-3, 3), rng.uniform(-3, 3), th);
    Data data(model());
    ASSERT_TRUE(analyse(data, base, q));
    // The pose after a joint step dq: base rolled by the wheel increments (unit time, constant
    // rates = dq), Delta angles moved by dq.
    auto pose_after = [&](const Vector5& dq) {
      const BasePose b = mpm::integrate_base(model(), base, dq[0], dq[1], 1.0);
      const mpm::DeltaFkResult fk = mpm::delta_fk(model(), q.tail<3>() + dq.tail<3>());
      EXPECT_TRUE(fk.ok);
      return Vector4(g.world(b.x, b.y, b.phi, fk.platform));
    };
    auto manip_at = [&](const Vector5& qq) {
      Data d(model());
      EXPECT_EQ(mpm::kinematic_analysis(model(), d, base, qq), mpm::FkFailure::none);
      return manipulability_of(d.J);
    };
    const double eps = 1e-4;
    for (int which = 0; which < 2; ++which) {
      const Vector5 qs = which == 0 ? mpm::secondary_rate(model(), data, q, 0.0, 1.0)
                                    : mpm::secondary_rate(model(), data, q, 1.0, 0.0);
      const Vector5 grad = which == 0 ? mpm::manipulability_gradient(data) : mpm::joint_limit_gradient(model(), q);
      EXPECT_LT((qs - grad).norm(), 1e-15 * std::max(1.0, grad.norm()));
      const Vector5 step = mpm::resolve_redundancy(data, Vector4::Zero(), qs);
      const double gn = step.dot(grad);  // (n . grad)^2 >= 0
      EXPECT_GE(gn, -1e-15);
      if (step.norm() < 1e-9) continue;  // gradient orthogonal to the null space
      const Vector5 dq = eps * step / step.norm();
      // End-effector: second order in the step; a step of the same size across the null space
      // moves it to first order.
      const double moved = (pose_after(dq) - data.pose).norm();
      EXPECT_LT(moved, 1e2 * eps * eps) << moved;
      Vector5 across = data.J.transpose() * Vector4(1, 0, 0, 0);
      across *= eps / across.norm();
      EXPECT_GT((pose_after(across) - data.pose).norm(), 1e-2 * eps);
      // The criterion improves, to first order by eps * (step . grad) / |step| (checked with a
      // central difference, whose error is O(eps^3)); the one-sided gain is positive wherever
      // that first-order gain dominates the O(eps^2) curvature term.
      const double expect_gain = eps * gn / step.norm();
      if (expect_gain < 1e-9) continue;
      ++n_cases;
      if (which == 0) {
        const double gain = manip_at(q + dq) - manip_at(q);
        const double central = 0.5 * (manip_at(q + dq) - manip_at(q - dq));
        EXPECT_GT(gain, 0.0);
        EXPECT_NEAR(central, expect_gain, 1e-4 * expect_gain + 1e-14);
        improved_m += gain > 0;
      } else {
        const double gain = mpm::joint_limit_criterion(model(), q + dq) - mpm::joint_limit_criterion(model(), q);
        const double central =
            0.5 * (mpm::joint_limit_criterion(model(), q + dq) - mpm::joint_limit_criterion(model(), q - dq));
        EXPECT_NEAR(central, expect_gain, 1e-6 * expect_gain + 1e-16);  // quadratic: exact
        EXPECT_GT(gain, 0.0);
        // Closer to the range centres in the weighted sense.
        const mpm::Limits& L = model().limits;
        const Vector5 mid = 0.5 * (L.q_min + L.q_max), range = L.q_max - L.q_min;
        EXPECT_LT((q + dq - mid).cwiseQuotient(range).norm(), (q - mid).cwiseQuotient(range).norm());
        improved_j += gain > 0;
      }
    }
  }
  EXPECT_GT(n_cases, 100);
  EXPECT_GT(improved_m, 50);
  EXPECT_GT(improved_j, 50);
}

}  // namespace
