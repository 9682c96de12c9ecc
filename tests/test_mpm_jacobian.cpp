// Velocity kinematics of the whole MPM: J_p, the 4x5 Jacobian J, its derivatives, the
// singularity classes, and the self-motion (null space), checked against finite differences of
// the composed position maps, against the independent geometry of tests/test_util.hpp, and
// against the motion obtained by integrating the base.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>
#include <iostream>
#include <limits>
#include <vector>

#include "mpm/kinematics/kinematics.hpp"
#include "test_util.hpp"

namespace {

using mpm::BasePose;
using mpm::Data;
using mpm::Matrix3;
using mpm::Matrix4x5;
using mpm::Vector3;
using mpm::Vector4;
using mpm::Vector5;
using mpm_test::analyse;
using mpm_test::central_diff;
using mpm_test::Geo;
using mpm_test::kPi;
using mpm_test::make_q;
using mpm_test::random_base;
using mpm_test::rel_err;
using mpm_test::Rng;

const mpm::Model& model() { return mpm::default_model(); }

// Platform position by FK (the test fails loudly if FK does not assemble).
Vector3 fk(const Vector3& th) {
  const mpm::DeltaFkResult r = mpm::delta_fk(model(), th);
  EXPECT_TRUE(r.ok) << th.transpose();
  return r.platform;
}

// Random well-conditioned configuration within the joint limits: FK assembles, the normalised
// |det A| and min |B_ii| (independent geometry) are not small, and FK assembles on a
// neighbourhood large enough for the finite-difference stencils.
Vector3 random_regular_theta(Rng& rng) { return mpm_test::random_regular_theta_in_limits(model(), rng, 2e-3, 0.05); }

// ==========================================================================================
TEST(DeltaJacobian, AandBMatchIndependentGeometry) {
  const Geo g(model());
  Rng rng(101);
  for (int s = 0; s < 200; ++s) {
    const Vector3 th = random_regular_theta(rng);
    const Vector3 p = fk(th);
    Data data(model());
    mpm::delta_jacobians(model(), data, th, p);
    const Matrix3 A = g.A(p, th);
    const Vector3 B = g.B(p, th);
    EXPECT_LT((data.A - A).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LT((data.B - B).cwiseAbs().maxCoeff(), 1e-15);
    // ERRATA K6 closed form B_ii = b (z_p cos th_i - rho_i sin th_i), rho_i = (p + c_i - e_i).u_i.
    for (int i = 0; i < 3; ++i) {
      const Vector3 ui = g.ei(i) / g.e;
      const double rho = (p + g.ci(i) - g.ei(i)).dot(ui);
      EXPECT_NEAR(B[i], g.b * (p.z() * std::cos(th[i]) - rho * std::sin(th[i])), 1e-15);
    }
    EXPECT_NEAR(data.det_a, A.determinant(), 1e-15);
    EXPECT_NEAR(data.det_b, B.prod(), 1e-18);
    EXPECT_LT((A * data.Jp - Matrix3(B.asDiagonal())).cwiseAbs().maxCoeff(), 1e-14);
  }
}

// J_p = dp/dth against central finite differences of delta_fk; A pdot = B thdot.
TEST(DeltaJacobian, JpMatchesFiniteDifferencesOfFk) {
  const Geo g(model());
  Rng rng(202);
  double worst = 0, worst_ab = 0;
  for (int s = 0; s < 500; ++s) {
    const Vector3 th = random_regular_theta(rng);
    Data data(model());
    mpm::delta_jacobians(model(), data, th, fk(th));
    Matrix3 Jfd;
    for (int k = 0; k < 3; ++k)
      Jfd.col(k) = central_diff([&](double h) { return fk(th + h * Vector3::Unit(k)); }, 1e-4);
    worst = std::max(worst, rel_err(data.Jp, Jfd));
    // Along a random direction: A (dp/dt) = diag(B) thdot with dp/dt by finite differences.
    const Vector3 thd = rng.uniform3(-1, 1);
    const Vector3 pd = central_diff([&](double h) { return fk(th + h * thd); }, 1e-4);
    const Vector3 Bthd = g.B(fk(th), th).cwiseProduct(thd);
    worst_ab = std::max(worst_ab, (g.A(fk(th), th) * pd - Bthd).norm() / Bthd.norm());
  }
  std::cout << "[ info     ] max rel. error J_p vs FD " << worst << ", of A pdot = B thdot " << worst_ab << "\n";
  EXPECT_LT(worst, 1e-7);
  EXPECT_LT(worst_ab, 1e-7);
}

// ==========================================================================================
TEST(MpmJacobian, WorldPoseMatchesIndependentFormula) {
  const Geo g(model());
  Rng rng(303);
  for (int s = 0; s < 200; ++s) {
    const BasePose base = random_base(rng);
    const Vector3 th = random_regular_theta(rng);
    Data data(model());
    ASSERT_EQ(mpm::forward_kinematics(model(), data, base, make_q(rng.uniform(-9, 9), rng.uniform(-9, 9), th)),
              mpm::FkFailure::none);
    const Vector4 ref = g.world(base.x, base.y, base.phi, fk(th));
    EXPECT_LT((data.pose - ref).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((mpm::world_pose(model(), base, fk(th)) - ref).cwiseAbs().maxCoeff(), 1e-14);
    // IK of the world point in the same base pose gives back the angles.
    const mpm::DeltaIkResult ik = mpm::inverse_kinematics_world(model(), base, ref.head<3>());
    ASSERT_TRUE(ik.reachable);
    EXPECT_LT((ik.theta - th).cwiseAbs().maxCoeff(), 1e-11);
  }
}

// The 4x5 J against finite differences of the composed maps: wheel columns by integrating the
// base with a unit wheel rate for a short time (integrate_base) and taking the world pose; Delta
// columns by world_pose(base, delta_fk(th)).
TEST(MpmJacobian, MatchesFiniteDifferencesOfComposedMap) {
  const Geo g(model());
  Rng rng(404);
  double worst = 0;
  for (int s = 0; s < 500; ++s) {
    const BasePose base = random_base(rng);
    const Vector3 th = random_regular_theta(rng);
    const Vector5 q = make_q(rng.uniform(-10, 10), rng.uniform(-10, 10), th);
    Data data(model());
    ASSERT_TRUE(analyse(model(), data, base, q));
    const Vector3 p = fk(th);
    Matrix4x5 Jfd;
    for (int w = 0; w < 2; ++w) {
      Jfd.col(w) = central_diff(
          [&](double t) {
            const BasePose b = mpm::integrate_base(model(), base, w == 0 ? 1.0 : 0.0, w == 1 ? 1.0 : 0.0, t);
            return Vector4(g.world(b.x, b.y, b.phi, p));
          },
          1e-4);
    }
    for (int k = 0; k < 3; ++k)
      Jfd.col(2 + k) = central_diff(
          [&](double h) { return Vector4(g.world(base.x, base.y, base.phi, fk(th + h * Vector3::Unit(k)))); }, 1e-4);
    worst = std::max(worst, rel_err(data.J, Jfd));
    // Structure that follows from physics: the heading rate is (r/d)(qd_R - qd_L), the wheels do
    // not lift the platform, the Delta does not turn it.
    EXPECT_DOUBLE_EQ(data.J(3, 0), -g.r / g.d);
    EXPECT_DOUBLE_EQ(data.J(3, 1), g.r / g.d);
    EXPECT_EQ(data.J(2, 0), 0.0);
    EXPECT_EQ(data.J(2, 1), 0.0);
    for (int k = 2; k < 5; ++k) EXPECT_EQ(data.J(3, k), 0.0);
    // The world Delta block is R(phi) J_p.
    EXPECT_LT((data.J.rightCols<3>().topRows<3>() - mpm::rotation_z(base.phi) * data.Jp).cwiseAbs().maxCoeff(), 1e-14);
  }
  std::cout << "[ info     ] max rel. error J vs FD of the composed map " << worst << "\n";
  EXPECT_LT(worst, 1e-7);
}

// J qdot against the motion of the platform: integrate the base (RK4 of the unicycle ODE) with
// the wheel rates and move the Delta with th(t) = th0 + thdot t; the central difference of the
// world pose over [-dt, dt] equals J qdot.
TEST(MpmJacobian, PredictsPlatformMotionUnderIntegratedBase) {
  const Geo g(model());
  Rng rng(505);
  double worst = 0;
  for (int s = 0; s < 300; ++s) {
    const BasePose base = random_base(rng);
    const Vector3 th = random_regular_theta(rng);
    const Vector5 qd = rng.uniformN<5>(-2, 2);
    Data data(model());
    ASSERT_TRUE(analyse(model(), data, base, make_q(0, 0, th)));
    auto pose_at = [&](double t) {
      const Eigen::Vector3d b =
          mpm_test::rk4_unicycle(g.r, g.d, Eigen::Vector3d(base.x, base.y, base.phi), qd[0], qd[1], 0, 0, t, 8);
      return Vector4(g.world(b[0], b[1], b[2], fk(th + t * qd.tail<3>())));
    };
    const Vector4 v_fd = central_diff(pose_at, 1e-4);
    const Vector4 v = data.J * qd;
    worst = std::max(worst, rel_err(v, v_fd));
    // Also with the library's exact arc for constant rates.
    auto pose_exact = [&](double t) {
      const BasePose b = mpm::integrate_base(model(), base, qd[0], qd[1], t);
      return Vector4(g.world(b.x, b.y, b.phi, fk(th + t * qd.tail<3>())));
    };
    worst = std::max(worst, rel_err(v, central_diff(pose_exact, 1e-4)));
  }
  std::cout << "[ info     ] max rel. error J qdot vs integrated motion " << worst << "\n";
  EXPECT_LT(worst, 1e-7);
}

// dJp/dth_k, dJ/dth_k and dJ/dphi against central differences of J_p and J; dJ/dt along a motion.
TEST(MpmJacobian, DerivativesMatchFiniteDifferences) {
  const Geo g(model());
  Rng rng(606);
  double worst_p = 0, worst_j = 0, worst_phi = 0, worst_t = 0;
  auto J_at = [&](const BasePose& b, const Vector3& th) {
    Data d(model());
    EXPECT_TRUE(analyse(model(), d, b, make_q(0, 0, th)));
    return d;
  };
  for (int s = 0; s < 300; ++s) {
    const BasePose base = random_base(rng);
    const Vector3 th = random_regular_theta(rng);
    const Data data = J_at(base, th);
    for (int k = 0; k < 3; ++k) {
      const Matrix3 dJp_fd =
          central_diff([&](double h) { return Matrix3(J_at(base, th + h * Vector3::Unit(k)).Jp); }, 1e-4);
      worst_p = std::max(worst_p, rel_err(data.dJp[k], dJp_fd));
      const Matrix4x5 dJ_fd =
          central_diff([&](double h) { return Matrix4x5(J_at(base, th + h * Vector3::Unit(k)).J); }, 1e-4);
      worst_j = std::max(worst_j, rel_err(data.dJ[k], dJ_fd));
    }
    const Matrix4x5 dphi_fd = central_diff(
        [&](double h) {
          return Matrix4x5(J_at(BasePose{base.x, base.y, base.phi + h}, th).J);
        },
        1e-4);
    worst_phi = std::max(worst_phi, rel_err(data.dJ_dphi, dphi_fd));
    // J along a motion with constant rates: base by the exact arc, th(t) = th0 + thdot t.
    const Vector5 qd = rng.uniformN<5>(-2, 2);
    const double phidot = g.r / g.d * (qd[1] - qd[0]);
    const Matrix4x5 Jdot_fd = central_diff(
        [&](double t) {
          const BasePose b = mpm::integrate_base(model(), base, qd[0], qd[1], t);
          return Matrix4x5(J_at(b, th + t * qd.tail<3>()).J);
        },
        1e-4);
    worst_t = std::max(worst_t, rel_err(mpm::jacobian_time_derivative(data, qd, phidot), Jdot_fd));
  }
  std::cout << "[ info     ] max rel. error dJp " << worst_p << ", dJ " << worst_j << ", dJ/dphi " << worst_phi
            << ", dJ/dt " << worst_t << "\n";
  EXPECT_LT(worst_p, 1e-7);
  EXPECT_LT(worst_j, 1e-7);
  EXPECT_LT(worst_phi, 1e-7);
  EXPECT_LT(worst_t, 1e-7);
}

// ==========================================================================================
// Singularities.

// Fill the platform yourself (for configurations where FK is degenerate or picks the other
// mode), then J and the indices. jacobian() takes the angles from the values cached by the
// forward kinematics, so the explicit delta_jacobians(theta, platform) overload sets them.
Data analyse_at_platform(const mpm::Model& m, const Vector3& th, const Vector3& p) {
  Data data(m);
  data.platform = p;
  data.pose = mpm::world_pose(m, BasePose{}, p);
  mpm::delta_jacobians(m, data, th, p);
  mpm::jacobian(m, data, BasePose{}, make_q(0, 0, th));
  mpm::kinematic_indices(m, data);
  return data;
}

mpm::Model wide_limits_model() {
  mpm::Model m = model();
  m.limits.q_min.tail<3>().setConstant(-kPi);
  m.limits.q_max.tail<3>().setConstant(kPi);
  return m;
}

// Stretched limb `limb` at angle t: p + c_i - e_i = ((a+b)/b) b_i(t); the other two limbs by
// limb_ik with the given roots (0 = working, 1 = other). Returns false if they cannot reach.
bool stretched_config(const Geo& g, int limb, double t, int root_a, int root_b, Vector3& th, Vector3& p) {
  p = g.ei(limb) - g.ci(limb) + (g.a + g.b) / g.b * g.bi(limb, t);
  th[limb] = t;
  int roots[2] = {root_a, root_b}, n = 0;
  for (int j = 0; j < 3; ++j) {
    if (j == limb) continue;
    std::array<double, 2> r{};
    if (!mpm::limb_ik(model(), j, p, r)) return false;
    th[j] = r[roots[n++]];
  }
  return true;
}

TEST(Singularity, Type2AtStretchedLimb) {
  const Geo g(model());
  const mpm::Model m = wide_limits_model();
  int checked = 0;
  for (int limb = 0; limb < 3; ++limb) {
    for (double t : {1.70, 1.75, 1.80, 1.85}) {
      Vector3 th, p;
      if (!stretched_config(g, limb, t, 0, 0, th, p)) continue;
      // Independent: the link is parallel to b_i (B_ii = 0), det A is not small.
      EXPECT_LT(g.link(limb, p, t).cross(g.bi(limb, t)).norm(), 1e-15);
      EXPECT_LT(g.loop_residual(p, th), 1e-12);
      const double detn = g.A(p, th).determinant() / (g.a * g.a * g.a);
      ASSERT_GT(std::abs(detn), 1e-3);
      // FK reproduces p, and the analysis from q alone classifies type 2.
      Data data(m);
      ASSERT_EQ(mpm::kinematic_analysis(m, data, BasePose{}, make_q(0, 0, th)), mpm::FkFailure::none);
      EXPECT_LT((data.platform - p).norm(), 1e-12);
      EXPECT_EQ(data.singularity, mpm::Singularity::type2) << "limb " << limb << " t " << t;
      EXPECT_LT(std::abs(data.B[limb]) / (g.a * g.b), 1e-12);
      EXPECT_NEAR(data.det_b, 0.0, 1e-15);
      for (int j = 0; j < 3; ++j) {
        if (j != limb) {
          EXPECT_GT(std::abs(data.B[j]) / (g.a * g.b), 1e-3);
        }
      }
      // At det B = 0 the Delta loses a direction of motion: J_p is rank 2.
      Eigen::JacobiSVD<Matrix3> svd(data.Jp);
      EXPECT_LT(svd.singularValues()[2], 1e-12 * svd.singularValues()[0]);
      ++checked;
    }
  }
  EXPECT_GE(checked, 4);
}

TEST(Singularity, FoldedLimbConfiguration) {
  // Folded limb: p + c_i - e_i = ((b-a)/b) b_i (the upper link folded back onto the lower one),
  // so B_ii = 0. With a = b this pins p to e_i - c_i for any th_i (the lower assembly mode, so p
  // is filled directly). For this geometry (e - u = 0.04 = -b cos th_j at the working roots of
  // the other two limbs) all three upper links then lie in the plane x = 0 of limb 1, so det A
  // = 0 as well: a second, independent type-3 configuration.
  const Geo g(model());
  const mpm::Model m = wide_limits_model();
  for (double t : {0.3, 0.9, 1.4, 2.2}) {
    const Vector3 p = g.ei(0) - g.ci(0) + (g.b - g.a) / g.b * g.bi(0, t);
    Vector3 th;
    th[0] = t;
    std::array<double, 2> r{};
    ASSERT_TRUE(mpm::limb_ik(model(), 1, p, r));
    th[1] = r[0];
    ASSERT_TRUE(mpm::limb_ik(model(), 2, p, r));
    th[2] = r[0];
    ASSERT_LT(g.loop_residual(p, th), 1e-12);
    EXPECT_LT(std::abs(g.B(p, th)[0]), 1e-15);
    EXPECT_LT(g.A(p, th).col(0).cwiseAbs().maxCoeff(), 1e-15);  // all links in the plane x = 0
    const Data data = analyse_at_platform(m, th, p);
    EXPECT_LT(std::abs(data.B[0]), 1e-15);
    EXPECT_GT(data.B.tail<2>().cwiseAbs().minCoeff() / (g.a * g.b), 1e-2);
    EXPECT_EQ(data.singularity, mpm::Singularity::type3) << t;
  }
}

// Type 1: the platform in the plane of the three sphere centres (circumradius = a). One-
// parameter search over th2 with th1 = th3 fixed for the boundary where FK stops assembling.
struct Type1Point {
  Vector3 th;         // on the boundary (FK just fails beyond it)
  Vector3 th_inside;  // the last angle where FK still assembles
  Vector3 centre;     // circumcentre of the sphere centres at th
};
Type1Point find_type1(double th13, double lo, double hi) {
  const Geo g(model());
  EXPECT_TRUE(mpm::delta_fk(model(), Vector3(th13, lo, th13)).ok);
  EXPECT_FALSE(mpm::delta_fk(model(), Vector3(th13, hi, th13)).ok);
  // Independent root of circumradius(th2) - a.
  const double t =
      mpm_test::bisect_root([&](double t2) { return g.circumradius(Vector3(th13, t2, th13)) - g.a; }, lo, hi);
  // The library's boundary (FK ok -> no assembly) by bisection.
  const double tl =
      mpm_test::bisect_predicate([&](double t2) { return mpm::delta_fk(model(), Vector3(th13, t2, th13)).ok; }, lo, hi);
  EXPECT_NEAR(tl, t, 1e-12);  // the FK failure boundary is where the spheres stop meeting
  Type1Point r;
  r.th = Vector3(th13, t, th13);
  double lo2 = lo, hi2 = hi;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo2 + hi2);
    if (mid == lo2 || mid == hi2) break;
    (mpm::delta_fk(model(), Vector3(th13, mid, th13)).ok ? lo2 : hi2) = mid;
  }
  r.th_inside = Vector3(th13, lo2, th13);
  double R;
  g.circle(r.th, r.centre, R);
  EXPECT_NEAR(R, g.a, 1e-13);
  return r;
}

TEST(Singularity, Type1WithPlatformInPlaneOfSphereCentres) {
  const Geo g(model());
  for (double th13 : {0.9, 1.0, 1.1}) {
    const Type1Point t1 = find_type1(th13, 1.0, 1.6);
    // The root lies in the joint range: the thesis's joint box is not all assemblable.
    EXPECT_GT(t1.th[1], model().limits.q_min[3]);
    EXPECT_LT(t1.th[1], model().limits.q_max[3]);
    const Vector3 p = t1.centre;
    EXPECT_LT(g.loop_residual(p, t1.th), 1e-12);
    const double detn = g.A(p, t1.th).determinant() / (g.a * g.a * g.a);
    EXPECT_LT(std::abs(detn), 1e-12);
    EXPECT_GT(g.B(p, t1.th).cwiseAbs().minCoeff() / (g.a * g.b), 1e-2);
    const Data data = analyse_at_platform(model(), t1.th, p);
    EXPECT_EQ(data.singularity, mpm::Singularity::type1) << th13;
    EXPECT_LT(std::abs(data.det_a) / (g.a * g.a * g.a), 1e-12);
    EXPECT_TRUE(!(data.condition_number < 1e8)) << data.condition_number;  // huge or inf
    // Approaching from inside the workspace (FK still assembles): det A -> 0 and the
    // analysis from q alone reports type 1 with a huge condition number.
    Data in(model());
    ASSERT_EQ(mpm::kinematic_analysis(model(), in, BasePose{}, make_q(0, 0, t1.th_inside)), mpm::FkFailure::none);
    EXPECT_LT(std::abs(in.det_a) / (g.a * g.a * g.a), model().singularity_tolerance);
    EXPECT_EQ(in.singularity, mpm::Singularity::type1);
    EXPECT_GT(in.condition_number, 1e4);
  }
}

TEST(Singularity, Type3AlongStretchedLimbFamily) {
  // Limb 1 stretched at angle t; limbs 2 and 3 on their "other" roots. Along t, det A changes
  // sign (found by a scan, then bisection): a configuration with det A = 0 and det B = 0.
  const Geo g(model());
  const mpm::Model m = wide_limits_model();
  auto detn_at = [&](double t, Vector3& th, Vector3& p) {
    if (!stretched_config(g, 0, t, 1, 1, th, p)) return std::numeric_limits<double>::quiet_NaN();
    return g.A(p, th).determinant() / (g.a * g.a * g.a);
  };
  Vector3 th, p;
  double lo = std::numeric_limits<double>::quiet_NaN(), hi = lo;
  double prev_t = 0, prev = std::numeric_limits<double>::quiet_NaN();
  for (double t = 1.5; t < 2.0; t += 0.005) {
    const double v = detn_at(t, th, p);
    if (std::isfinite(v) && std::isfinite(prev) && (v < 0) != (prev < 0)) {
      lo = prev_t;
      hi = t;
      break;
    }
    prev = v;
    prev_t = t;
  }
  ASSERT_TRUE(std::isfinite(lo)) << "no sign change of det A along the stretched family";
  const double t = mpm_test::bisect_root([&](double x) { return detn_at(x, th, p); }, lo, hi);
  ASSERT_TRUE(std::isfinite(detn_at(t, th, p)));
  EXPECT_LT(g.loop_residual(p, th), 1e-12);
  EXPECT_LT(std::abs(g.A(p, th).determinant()) / (g.a * g.a * g.a), 1e-12);
  EXPECT_LT(std::abs(g.B(p, th)[0]) / (g.a * g.b), 1e-12);
  EXPECT_GT(g.B(p, th).tail<2>().cwiseAbs().minCoeff() / (g.a * g.b), 1e-2);
  // Here (a = b, e - u = 0.04) the root is where all three sphere centres coincide
  // (0.04 + b cos th_i = 0 for all i): FK is degenerate, so the platform is filled directly.
  const Data data = analyse_at_platform(m, th, p);
  EXPECT_EQ(data.singularity, mpm::Singularity::type3);
  EXPECT_TRUE(!(data.condition_number < 1e8));
}

TEST(Singularity, ClassifyLogic) {
  using mpm::Singularity;
  const double tol = 1e-6;
  EXPECT_EQ(mpm::classify_singularity(0.5, 0.5, tol), Singularity::none);
  EXPECT_EQ(mpm::classify_singularity(1e-9, 0.5, tol), Singularity::type1);
  EXPECT_EQ(mpm::classify_singularity(-1e-9, 0.5, tol), Singularity::type1);  // sign of det A is irrelevant
  EXPECT_EQ(mpm::classify_singularity(-0.5, 0.5, tol), Singularity::none);
  EXPECT_EQ(mpm::classify_singularity(0.5, 1e-9, tol), Singularity::type2);
  EXPECT_EQ(mpm::classify_singularity(0.5, -1e-9, tol), Singularity::type2);
  EXPECT_EQ(mpm::classify_singularity(0.0, 0.0, tol), Singularity::type3);
  EXPECT_EQ(mpm::classify_singularity(1e-7, -1e-7, tol), Singularity::type3);
  EXPECT_EQ(mpm::classify_singularity(2e-6, 2e-6, tol), Singularity::none);
  EXPECT_EQ(mpm::classify_singularity(2e-6, 2e-6, 1e-5), Singularity::type3);
  EXPECT_STREQ(mpm::to_string(Singularity::none), "none");
  EXPECT_STREQ(mpm::to_string(Singularity::type1), "type1");
  EXPECT_STREQ(mpm::to_string(Singularity::type2), "type2");
  EXPECT_STREQ(mpm::to_string(Singularity::type3), "type3");
}

TEST(Singularity, NoneAtRegularConfigurations) {
  const Geo g(model());
  std::vector<Vector3> configs = {{1.3, 0.8, 1.4}, {1.1, 1.2, 1.1}, {1.0, 1.0, 1.0}};
  Rng rng(707);
  for (int s = 0; s < 200; ++s) configs.push_back(random_regular_theta(rng));
  for (const Vector3& th : configs) {
    const BasePose base = random_base(rng);
    Data data(model());
    ASSERT_EQ(mpm::kinematic_analysis(model(), data, base, make_q(0, 0, th)), mpm::FkFailure::none);
    const Vector3 p = data.platform;
    ASSERT_GT(std::abs(g.A(p, th).determinant()) / (g.a * g.a * g.a), 1e3 * model().singularity_tolerance);
    ASSERT_GT(g.B(p, th).cwiseAbs().minCoeff() / (g.a * g.b), 1e3 * model().singularity_tolerance);
    EXPECT_EQ(data.singularity, mpm::Singularity::none) << th.transpose();
    // Condition number and manipulability from an independent SVD of J.
    Eigen::JacobiSVD<Matrix4x5> svd(data.J);
    const Eigen::Vector4d& sv = svd.singularValues();
    EXPECT_GE(data.condition_number, 1.0);
    EXPECT_NEAR(data.condition_number, sv[0] / sv[3], 1e-9 * sv[0] / sv[3]);
    EXPECT_NEAR(data.manipulability, sv.prod(), 1e-12 * sv.prod());
    EXPECT_GT(data.manipulability, 0.0);
  }
}

TEST(Singularity, ToleranceDecides) {
  const Geo g(model());
  // Near type 1: on the type-1 family, a little inside the workspace.
  {
    const Type1Point t1 = find_type1(1.0, 1.0, 1.6);
    const Vector3 th(1.0, t1.th[1] - 1e-5, 1.0);
    Data data(model());
    ASSERT_EQ(mpm::kinematic_analysis(model(), data, BasePose{}, make_q(0, 0, th)), mpm::FkFailure::none);
    const double detn = std::abs(g.A(data.platform, th).determinant()) / (g.a * g.a * g.a);
    const double bn = g.B(data.platform, th).cwiseAbs().minCoeff() / (g.a * g.b);
    ASSERT_GT(detn, 1e-7);
    ASSERT_LT(detn, 1e-2);
    ASSERT_GT(bn, 10 * detn);
    mpm::Model m = model();
    m.singularity_tolerance = detn / 10;
    mpm::kinematic_indices(m, data);
    EXPECT_EQ(data.singularity, mpm::Singularity::none);
    m.singularity_tolerance = detn * 10;
    mpm::kinematic_indices(m, data);
    EXPECT_EQ(data.singularity, mpm::Singularity::type1);
  }
  // Near type 2: limb 1 slightly short of fully stretched.
  {
    const mpm::Model wide = wide_limits_model();
    Vector3 th, p;
    ASSERT_TRUE(stretched_config(g, 0, 1.8, 0, 0, th, p));
    const Vector3 p_in = p - 1e-7 * g.bi(0, 1.8).normalized();
    const mpm::DeltaIkResult ik = mpm::delta_ik(wide, p_in);
    ASSERT_TRUE(ik.reachable);
    Data data(wide);
    ASSERT_EQ(mpm::kinematic_analysis(wide, data, BasePose{}, make_q(0, 0, ik.theta)), mpm::FkFailure::none);
    const double detn = std::abs(g.A(data.platform, ik.theta).determinant()) / (g.a * g.a * g.a);
    const double bn = g.B(data.platform, ik.theta).cwiseAbs().minCoeff() / (g.a * g.b);
    ASSERT_GT(bn, 1e-7);
    ASSERT_LT(bn, 1e-2);
    ASSERT_GT(detn, 10 * bn);
    EXPECT_EQ(data.singularity, bn < wide.singularity_tolerance ? mpm::Singularity::type2 : mpm::Singularity::none);
    mpm::Model m = wide;
    m.singularity_tolerance = bn / 10;
    mpm::kinematic_indices(m, data);
    EXPECT_EQ(data.singularity, mpm::Singularity::none);
    m.singularity_tolerance = bn * 10;
    mpm::kinematic_indices(m, data);
    EXPECT_EQ(data.singularity, mpm::Singularity::type2);
  }
}

// ==========================================================================================
// Self-motion.

TEST(SelfMotion, NullSpaceMatchesAnalyticDirection) {
  const Geo g(model());
  Rng rng(808);
  double worst_jn = 0, worst_dir = 0;
  for (int s = 0; s < 500; ++s) {
    const BasePose base = random_base(rng);
    const Vector3 th = random_regular_theta(rng);
    Data data(model());
    ASSERT_TRUE(analyse(model(), data, base, make_q(0, 0, th)));
    const Vector5& n = data.null_space;
    EXPECT_NEAR(n.norm(), 1.0, 1e-14);
    worst_jn = std::max(worst_jn, (data.J * n).norm());
    // Both wheels forward at rate 1 move B forward by r (no turning); the Delta must pull the
    // platform back by r e_x in frame B: thdot = B^{-1} A (-r e_x).
    const Vector3 p = data.platform;
    Vector5 ref;
    ref << 1, 1, -g.r * g.B(p, th).cwiseInverse().cwiseProduct(g.A(p, th) * Vector3::UnitX());
    ref.normalize();
    worst_dir = std::max(worst_dir, (n - ref).norm());
  }
  std::cout << "[ info     ] max |J n| " << worst_jn << ", max |n - n_analytic| " << worst_dir << "\n";
  EXPECT_LT(worst_jn, 1e-12);
  EXPECT_LT(worst_dir, 1e-12);
}

// Integrating qdot = sigma n(q) (RK4 on the full state, the base pose from the wheel rates)
// keeps the end-effector still.
TEST(SelfMotion, IntegratedSelfMotionKeepsEndEffectorStill) {
  const Geo g(model());
  using State = Eigen::Matrix<double, 8, 1>;  // x_m, y_m, phi, q (5)
  for (const Vector3& th0 : {Vector3(1.1, 1.2, 1.1), Vector3(1.3, 0.8, 1.4), Vector3(1.0, 1.0, 1.0)}) {
    State s0;
    s0 << 0.3, -0.2, 0.7, 0, 0, th0;
    // sigma: wheel rate of 0.5 rad/s at the start (the platform moves about 4 cm in B in 1 s),
    // towards +x in frame B where the start configuration already sits far back.
    Data d0(model());
    ASSERT_TRUE(analyse(model(), d0, BasePose{s0[0], s0[1], s0[2]}, s0.tail<5>()));
    const double sigma = (d0.platform.x() < 0 ? -0.5 : 0.5) / d0.null_space[0];
    auto f = [&](const State& s) {
      Data d(model());
      const BasePose b{s[0], s[1], s[2]};
      EXPECT_EQ(mpm::forward_kinematics(model(), d, b, s.tail<5>()), mpm::FkFailure::none);
      mpm::jacobian(model(), d, b, s.tail<5>());
      const Vector5 qd = sigma * d.null_space;
      // Unicycle ODE written out (independent of base_velocity).
      const double v = 0.5 * g.r * (qd[0] + qd[1]), om = g.r / g.d * (qd[1] - qd[0]);
      State out;
      out << v * std::cos(s[2]), v * std::sin(s[2]), om, qd;
      return out;
    };
    auto pose = [&](const State& s) { return Vector4(g.world(s[0], s[1], s[2], fk(s.tail<3>()))); };
    const Vector4 pose0 = pose(s0);
    State s = s0;
    const double h = 1e-3;
    double drift = 0;
    for (int k = 0; k < 1000; ++k) {
      const State k1 = f(s), k2 = f(s + h / 2 * k1), k3 = f(s + h / 2 * k2), k4 = f(s + h * k3);
      s += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      drift = std::max(drift, (pose(s) - pose0).norm());
    }
    // Non-trivial: the base drove and the Delta moved.
    const double base_moved = std::hypot(s[0] - s0[0], s[1] - s0[1]);
    const double delta_moved = (s.tail<3>() - s0.tail<3>()).norm();
    std::cout << "[ info     ] self-motion from " << th0.transpose() << ": base moved " << base_moved
              << " m, Delta moved " << delta_moved << " rad, EE drift " << drift << "\n";
    EXPECT_GT(base_moved, 0.02);
    EXPECT_GT(delta_moved, 0.05);
    EXPECT_NEAR(s[2], s0[2], 1e-12);  // the heading does not change (equal wheel rates)
    EXPECT_LT(drift, 1e-9);
  }
}

}  // namespace
