// Position kinematics of the 3-RRPaR (Delta-like) parallel robot: FK, IK, their failures, and
// the workspace sampler, checked against an independent implementation of the loop closure
// (tests/test_util.hpp) and the reference numbers of ERRATA.md.
#include <gtest/gtest.h>

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <sstream>

#include "mpm/kinematics/delta.hpp"
#include "mpm/kinematics/kinematics.hpp"
#include "mpm/kinematics/workspace.hpp"
#include "test_util.hpp"

namespace {

using mpm::Vector3;
using mpm_test::Geo;
using mpm_test::Rng;

const mpm::Model& model() { return mpm::default_model(); }

// Angle difference folded into (-pi, pi].
double angle_diff(double a, double b) { return std::remainder(a - b, 2 * mpm_test::kPi); }

// ------------------------------------------------------------------------------------------
TEST(DeltaKinematics, ErrataReferencePositions) {
  const Geo g(model());
  struct Ref {
    Vector3 theta, p;
  };
  const Ref refs[] = {
      {{1.3, 0.8, 1.4}, {-0.1176100603272921, 0.013369270243835036, 0.3332355759827128}},
      {{1.1, 1.2, 1.1}, {0.03020109041653553, 0, 0.3265667178066222}},
  };
  for (const Ref& ref : refs) {
    // The reference itself satisfies the independent loop closure (sanity check of the helper).
    EXPECT_LT(g.loop_residual(ref.p, ref.theta), 1e-15);
    const mpm::DeltaFkResult fk = mpm::delta_fk(model(), ref.theta);
    ASSERT_TRUE(fk.ok);
    EXPECT_EQ(fk.failure, mpm::FkFailure::none);
    EXPECT_LT((fk.platform - ref.p).cwiseAbs().maxCoeff(), 1e-15) << fk.platform.transpose();
    const mpm::DeltaIkResult ik = mpm::delta_ik(model(), ref.p);
    ASSERT_TRUE(ik.reachable);
    EXPECT_LT((ik.theta - ref.theta).cwiseAbs().maxCoeff(), 1e-13);
  }
  // diag B at the start configuration (ERRATA K6): (0.022960, 0.035299, 0.021846).
  mpm::Data data(model());
  mpm::delta_jacobians(model(), data, refs[0].theta, refs[0].p);
  EXPECT_NEAR(data.B[0], 0.022960, 1e-6);
  EXPECT_NEAR(data.B[1], 0.035299, 1e-6);
  EXPECT_NEAR(data.B[2], 0.021846, 1e-6);
  const Vector3 Bref = g.B(refs[0].p, refs[0].theta);
  EXPECT_NEAR(Bref[0], 0.022960, 1e-6);
  EXPECT_NEAR(Bref[1], 0.035299, 1e-6);
  EXPECT_NEAR(Bref[2], 0.021846, 1e-6);
}

// ------------------------------------------------------------------------------------------
// IK(FK(th)) = th and FK(IK(p)) = p on random configurations within the joint limits.
TEST(DeltaKinematics, RoundTripRandomWithinLimits) {
  const Geo g(model());
  const Vector3 lo = model().limits.q_min.tail<3>(), hi = model().limits.q_max.tail<3>();
  ASSERT_TRUE((lo.array() < hi.array()).all());
  Rng rng(20240601);
  const int n = 20000;
  int fk_failed = 0, other_branch = 0, used = 0;
  double max_loop = 0, max_th = 0, max_p = 0;
  for (int s = 0; s < n; ++s) {
    Vector3 th;
    for (int i = 0; i < 3; ++i) th[i] = rng.uniform(lo[i], hi[i]);
    const mpm::DeltaFkResult fk = mpm::delta_fk(model(), th);
    if (!fk.ok) {
      // Only legitimate failures: the three spheres (radius a about s_i) do not meet.
      ++fk_failed;
      EXPECT_EQ(fk.failure, mpm::FkFailure::no_assembly);
      EXPECT_GT(g.circumradius(th), g.a * (1 - 1e-12)) << th.transpose();
      continue;
    }
    const Vector3 p = fk.platform;
    // Independent loop closure |p + c_i - e_i - b_i| = a.
    max_loop = std::max(max_loop, g.loop_residual(p, th));
    // Assembly mode: above the plane of the sphere centres.
    Vector3 cc;
    double R;
    g.circle(th, cc, R);
    EXPECT_GE((p - cc).dot(g.up_normal(th)), 0.0);
    const Vector3 B = g.B(p, th);
    if (!(B.minCoeff() > 0)) {  // not the working branch: IK prefers the other root
      ++other_branch;
      continue;
    }
    ++used;
    const mpm::DeltaIkResult ik = mpm::delta_ik(model(), p);
    ASSERT_TRUE(ik.reachable) << th.transpose();
    for (int i = 0; i < 3; ++i) EXPECT_EQ(ik.branch[i], mpm::LimbBranch::working);
    max_th = std::max(max_th, (ik.theta - th).cwiseAbs().maxCoeff());
    const mpm::DeltaFkResult fk2 = mpm::delta_fk(model(), ik.theta);
    ASSERT_TRUE(fk2.ok);
    max_p = std::max(max_p, (fk2.platform - p).cwiseAbs().maxCoeff());
  }
  std::ostringstream msg;
  msg << "samples " << n << ", used " << used << ", FK no assembly " << fk_failed << ", other branch " << other_branch
      << "; max loop residual " << max_loop << " m, max |IK(FK(th)) - th| " << max_th << " rad, max |FK(IK(p)) - p| "
      << max_p << " m";
  RecordProperty("round_trip_used", used);
  RecordProperty("round_trip_summary", msg.str());
  std::cout << "[ info     ] " << msg.str() << "\n";
  EXPECT_GE(used, 10000);
  EXPECT_GE(used, static_cast<int>(0.8 * n));  // the vast majority of the joint box is used
  EXPECT_LT(max_loop, 1e-12);
  EXPECT_LT(max_th, 1e-12);
  EXPECT_LT(max_p, 1e-12);
}

// FK(IK(p)) = p for points sampled in Cartesian space (not from FK). IK only accepts points above
// the plane of their sphere centres (the mode FK returns) and reports the others as
// assembly_mode, which is checked here with the independent geometry.
TEST(DeltaKinematics, FkOfIkReproducesCartesianSamples) {
  const Geo g(model());
  const mpm::Limits& L = model().limits;
  Rng rng(77);
  int used = 0, lower_mode = 0;
  double max_p = 0, max_loop = 0;
  for (int s = 0; s < 40000; ++s) {
    const Vector3 p(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(0.0, 0.4));
    const mpm::DeltaIkResult ik = mpm::delta_ik(model(), p);
    if (ik.failure == mpm::IkFailure::assembly_mode) {
      EXPECT_FALSE(ik.reachable);
      // Independent: the documented root choice (working root if within the limits, else the
      // other) puts p below the plane of the sphere centres.
      Vector3 th;
      for (int i = 0; i < 3; ++i) {
        std::array<double, 2> r{};
        ASSERT_TRUE(mpm::limb_ik(model(), i, p, r));
        const bool w_in = r[0] >= L.q_min[2 + i] && r[0] <= L.q_max[2 + i];
        th[i] = w_in ? r[0] : r[1];
        ASSERT_TRUE(th[i] >= L.q_min[2 + i] && th[i] <= L.q_max[2 + i]);
      }
      EXPECT_LT(g.loop_residual(p, th), 1e-12);
      Vector3 cc;
      double R;
      g.circle(th, cc, R);
      EXPECT_LT((p - cc).dot(g.up_normal(th)), 0.0) << p.transpose();
      ++lower_mode;
      continue;
    }
    if (!ik.reachable) continue;
    max_loop = std::max(max_loop, g.loop_residual(p, ik.theta));
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(ik.theta[i], L.q_min[2 + i]);
      EXPECT_LE(ik.theta[i], L.q_max[2 + i]);
    }
    Vector3 cc;
    double R;
    g.circle(ik.theta, cc, R);
    const double above = (p - cc).dot(g.up_normal(ik.theta));
    EXPECT_GE(above, -1e-12) << p.transpose();
    // Close to the plane FK's square root amplifies round-off (a double root): compare away from it.
    if (above < 1e-6) continue;
    const mpm::DeltaFkResult fk = mpm::delta_fk(model(), ik.theta);
    ASSERT_TRUE(fk.ok) << p.transpose();
    max_p = std::max(max_p, (fk.platform - p).cwiseAbs().maxCoeff());
    ++used;
  }
  std::cout << "[ info     ] Cartesian samples used " << used << " (other assembly mode rejected: " << lower_mode
            << "), max |FK(IK(p)) - p| " << max_p << ", max loop residual " << max_loop << "\n";
  EXPECT_GE(used, 1000);
  EXPECT_GT(lower_mode, 0);
  EXPECT_LT(max_loop, 1e-12);
  EXPECT_LT(max_p, 1e-12);
}

// FK succeeds exactly when the three spheres meet (circumradius of the centres <= a), over a
// joint box much wider than the limits.
TEST(DeltaKinematics, FkSucceedsIffSpheresMeet) {
  const Geo g(model());
  Rng rng(5);
  int ok = 0, fail = 0;
  for (int s = 0; s < 5000; ++s) {
    const Vector3 th = rng.uniform3(-0.6, 2.6);
    const double R = g.circumradius(th);
    if (std::abs(R - g.a) < 1e-9 * g.a) continue;
    const mpm::DeltaFkResult fk = mpm::delta_fk(model(), th);
    if (R < g.a) {
      ASSERT_TRUE(fk.ok) << th.transpose();
      EXPECT_LT(g.loop_residual(fk.platform, th), 1e-12);
      ++ok;
    } else {
      EXPECT_FALSE(fk.ok) << th.transpose();
      EXPECT_EQ(fk.failure, mpm::FkFailure::no_assembly);
      ++fail;
    }
  }
  EXPECT_GT(ok, 500);
  EXPECT_GT(fail, 500);
}

// ------------------------------------------------------------------------------------------
TEST(DeltaKinematics, FkOutsideWorkspaceFails) {
  const Geo g(model());
  // Limbs pulled apart (horizontal or lower): the centres are farther than a from any point.
  const Vector3 cases[] = {{0, 0, 0},
                           {-0.4, -0.4, -0.4},
                           {0.1, 0.1, 0.1},
                           {0.2, 1.0, 0.2},
                           // limb 2 raised until the centres are nearly collinear (huge circle)
                           {1.0, 1.55, 1.0}};
  for (const Vector3& th : cases) {
    ASSERT_GT(g.circumradius(th), g.a) << th.transpose();  // independent: no assembly exists
    const mpm::DeltaFkResult fk = mpm::delta_fk(model(), th);
    EXPECT_FALSE(fk.ok) << th.transpose();
    EXPECT_EQ(fk.failure, mpm::FkFailure::no_assembly) << th.transpose();
    mpm::Data data(model());
    mpm::Vector5 q;
    q << 0, 0, th;
    EXPECT_EQ(mpm::forward_kinematics(model(), data, mpm::BasePose{}, q), mpm::FkFailure::no_assembly);
    EXPECT_EQ(mpm::kinematic_analysis(model(), data, mpm::BasePose{}, q), mpm::FkFailure::no_assembly);
  }
}

TEST(DeltaKinematics, IkFailuresAreReported) {
  const Geo g(model());
  // Far away: farther than a + b from every shoulder point e_i - c_i.
  const Vector3 far[] = {{0, 0, 1.0}, {0.5, 0.5, 0.3}, {0, 0, -0.5}, {-0.45, 0, 0.1}};
  for (const Vector3& p : far) {
    bool any_out = false;
    for (int i = 0; i < 3; ++i) any_out |= (p + g.ci(i) - g.ei(i)).norm() > g.a + g.b;
    ASSERT_TRUE(any_out);
    const mpm::DeltaIkResult ik = mpm::delta_ik(model(), p);
    EXPECT_FALSE(ik.reachable);
    EXPECT_EQ(ik.failure, mpm::IkFailure::out_of_reach) << p.transpose();
    EXPECT_GE(ik.failed_limb, 0);
    EXPECT_LE(ik.failed_limb, 2);
    EXPECT_GT((p + g.ci(ik.failed_limb) - g.ei(ik.failed_limb)).norm(), g.a + g.b - 1e-12);
  }
  // Solutions outside the joint limits: a point built by FK with one angle below q_min.
  for (int limb = 0; limb < 3; ++limb) {
    Vector3 th(1.0, 1.0, 1.0);
    th[limb] = 0.35;
    const mpm::DeltaFkResult fk = mpm::delta_fk(model(), th);
    ASSERT_TRUE(fk.ok);
    std::array<double, 2> roots{};
    ASSERT_TRUE(mpm::limb_ik(model(), limb, fk.platform, roots));
    // Neither root of that limb lies in [0.65, 1.65] (checked with the independent closure).
    for (double t : roots) {
      EXPECT_LT(std::abs(g.link(limb, fk.platform, t).norm() - g.a), 1e-12);
      ASSERT_TRUE(t < model().limits.q_min[2 + limb] || t > model().limits.q_max[2 + limb]) << t;
    }
    const mpm::DeltaIkResult ik = mpm::delta_ik(model(), fk.platform);
    EXPECT_FALSE(ik.reachable);
    EXPECT_EQ(ik.failure, mpm::IkFailure::joint_limit);
    EXPECT_EQ(ik.failed_limb, limb);
  }
  // Non-finite input.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const Vector3& p : {Vector3(nan, 0, 0.3), Vector3(0, 0, inf), Vector3(0, -inf, 0.3)}) {
    const mpm::DeltaIkResult ik = mpm::delta_ik(model(), p);
    EXPECT_FALSE(ik.reachable);
    EXPECT_EQ(ik.failure, mpm::IkFailure::not_finite);
  }
  for (const Vector3& th : {Vector3(nan, 1, 1), Vector3(1, inf, 1)}) {
    const mpm::DeltaFkResult fk = mpm::delta_fk(model(), th);
    EXPECT_FALSE(fk.ok);
    EXPECT_EQ(fk.failure, mpm::FkFailure::not_finite);
  }
  mpm::Data data(model());
  mpm::Vector5 q;
  q << 0, 0, 1.3, 0.8, 1.4;
  EXPECT_EQ(mpm::forward_kinematics(model(), data, mpm::BasePose{nan, 0, 0}, q), mpm::FkFailure::not_finite);
  EXPECT_EQ(mpm::forward_kinematics(model(), data, mpm::BasePose{0, 0, inf}, q), mpm::FkFailure::not_finite);
  q[3] = nan;
  EXPECT_EQ(mpm::forward_kinematics(model(), data, mpm::BasePose{}, q), mpm::FkFailure::not_finite);
  EXPECT_FALSE(mpm::inverse_kinematics_world(model(), mpm::BasePose{}, Vector3(nan, 0, 0.5)).reachable);
}

// Both roots of limb_ik close the loop; the working root has B_ii >= 0, the other B_ii <= 0,
// and the angle that built the point is one of them.
TEST(DeltaKinematics, LimbIkBothBranchesCloseTheLoop) {
  const Geo g(model());
  Rng rng(11);
  int checked = 0;
  double max_res = 0;
  for (int s = 0; s < 3000; ++s) {
    const Vector3 th = rng.uniform3(-0.3, 2.4);
    const mpm::DeltaFkResult fk = mpm::delta_fk(model(), th);
    if (!fk.ok) continue;
    const Vector3 p = fk.platform;
    for (int i = 0; i < 3; ++i) {
      std::array<double, 2> roots{};
      ASSERT_TRUE(mpm::limb_ik(model(), i, p, roots));
      for (double t : roots) max_res = std::max(max_res, std::abs(g.link(i, p, t).norm() - g.a));
      const double Bw = g.link(i, p, roots[0]).dot(g.dbi(i, roots[0]));
      const double Bo = g.link(i, p, roots[1]).dot(g.dbi(i, roots[1]));
      EXPECT_GE(Bw, -1e-12);
      EXPECT_LE(Bo, 1e-12);
      const double Bi = g.link(i, p, th[i]).dot(g.dbi(i, th[i]));
      if (std::abs(Bi) > 1e-3 * g.a * g.b) {
        const double err = std::abs(angle_diff(roots[Bi > 0 ? 0 : 1], th[i]));
        EXPECT_LT(err, 1e-10) << th.transpose() << " limb " << i;
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 3000);
  EXPECT_LT(max_res, 1e-12);
  // A point beyond reach of a limb: no roots.
  std::array<double, 2> roots{};
  EXPECT_FALSE(mpm::limb_ik(model(), 0, Vector3(0, 0, 0.9), roots));
  EXPECT_FALSE(mpm::limb_ik(model(), 1, Vector3(0.6, 0, 0.0), roots));
}

// Without joint limits in the way, a point whose working root is outside [q_min, q_max] but
// whose other root is inside gets the other branch.
TEST(DeltaKinematics, IkFallsBackToOtherBranchWithinLimits) {
  const Geo g(model());
  mpm::Model m = model();
  m.limits.q_min.tail<3>().setConstant(-3.0);
  m.limits.q_max.tail<3>().setConstant(3.0);
  Rng rng(3);
  int found = 0;
  for (int s = 0; s < 5000 && found < 50; ++s) {
    const Vector3 th = rng.uniform3(0.0, 2.5);
    const mpm::DeltaFkResult fk = mpm::delta_fk(m, th);
    if (!fk.ok) continue;
    const Vector3 B = g.B(fk.platform, th);
    if (!(B.minCoeff() < -1e-3 * g.a * g.b) || !(B.maxCoeff() > 0)) continue;
    // Limits exactly around th: the working root of the negative-B limb is excluded.
    mpm::Model lim = m;
    for (int i = 0; i < 3; ++i) {
      lim.limits.q_min[2 + i] = th[i] - 1e-6;
      lim.limits.q_max[2 + i] = th[i] + 1e-6;
    }
    const mpm::DeltaIkResult ik = mpm::delta_ik(lim, fk.platform);
    ASSERT_TRUE(ik.reachable);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(ik.theta[i], th[i], 1e-10);
      EXPECT_EQ(ik.branch[i], B[i] > 0 ? mpm::LimbBranch::working : mpm::LimbBranch::other);
    }
    ++found;
  }
  EXPECT_GE(found, 10);
}

// delta_forward_kinematics (FK into Data) agrees with delta_fk and caches the trig values that
// delta_jacobians(model, data) then uses.
TEST(DeltaKinematics, FkIntoDataCachesAngles) {
  const Geo g(model());
  Rng rng(9);
  for (int s = 0; s < 200; ++s) {
    const Vector3 th = rng.uniform3(0.65, 1.65);
    const mpm::DeltaFkResult fk = mpm::delta_fk(model(), th);
    mpm::Data data(model());
    const mpm::FkFailure f = mpm::delta_forward_kinematics(model(), data, th);
    EXPECT_EQ(f, fk.failure);
    if (!fk.ok) continue;
    EXPECT_LT((data.platform - fk.platform).cwiseAbs().maxCoeff(), 1e-16);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(data.cos_theta[i], std::cos(th[i]), 1e-16);
      EXPECT_NEAR(data.sin_theta[i], std::sin(th[i]), 1e-16);
    }
    mpm::delta_jacobians(model(), data);
    EXPECT_LT((data.A - g.A(fk.platform, th)).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LT((data.B - g.B(fk.platform, th)).cwiseAbs().maxCoeff(), 1e-15);
  }
}

// ------------------------------------------------------------------------------------------
TEST(Workspace, SampledPointsAreReachableAndConsistent) {
  const Geo g(model());
  mpm::WorkspaceOptions opt;
  opt.resolution = 9;
  const mpm::WorkspaceResult ws = mpm::sample_workspace(model(), opt);
  EXPECT_EQ(ws.resolution, 9);
  EXPECT_EQ(ws.grid_points, 9 * 9 * 9);
  ASSERT_FALSE(ws.points.empty());
  EXPECT_LE(static_cast<int>(ws.points.size()), ws.grid_points);
  // The box contains the thesis start (and target) platform positions.
  const Vector3 start(-0.1176100603272921, 0.013369270243835036, 0.3332355759827128);
  const Vector3 target(0.03020109041653553, 0, 0.3265667178066222);
  for (const Vector3& p : {start, target}) {
    EXPECT_TRUE((p.array() >= ws.box_min.array()).all() && (p.array() <= ws.box_max.array()).all()) << p.transpose();
  }
  // The box is the FK image of the joint corners at least: the corners map inside it.
  for (int c = 0; c < 8; ++c) {
    Vector3 th;
    for (int i = 0; i < 3; ++i) th[i] = (c >> i & 1) ? model().limits.q_max[2 + i] : model().limits.q_min[2 + i];
    const mpm::DeltaFkResult fk = mpm::delta_fk(model(), th);
    if (!fk.ok) continue;
    EXPECT_TRUE((fk.platform.array() >= ws.box_min.array() - 1e-15).all() &&
                (fk.platform.array() <= ws.box_max.array() + 1e-15).all());
  }
  double max_p = 0;
  int fk_checked = 0;
  for (const mpm::WorkspacePoint& wp : ws.points) {
    EXPECT_TRUE((wp.platform.array() >= ws.box_min.array() - 1e-15).all());
    EXPECT_TRUE((wp.platform.array() <= ws.box_max.array() + 1e-15).all());
    const mpm::DeltaIkResult ik = mpm::delta_ik(model(), wp.platform);
    ASSERT_TRUE(ik.reachable);
    EXPECT_LT((ik.theta - wp.theta).cwiseAbs().maxCoeff(), 1e-15);
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(wp.theta[i], model().limits.q_min[2 + i]);
      EXPECT_LE(wp.theta[i], model().limits.q_max[2 + i]);
    }
    EXPECT_LT(g.loop_residual(wp.platform, wp.theta), 1e-12);
    EXPECT_GE(wp.condition_number, 1.0);
    EXPECT_GE(wp.condition_number_parallel, 1.0);
    // Condition number of J_p = A^{-1} diag(B) from the independent geometry at (th, p).
    {
      const Eigen::MatrixXd Jp = g.A(wp.platform, wp.theta).inverse() * g.B(wp.platform, wp.theta).asDiagonal();
      const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(Jp).singularValues();
      const double cp = sv[0] / sv[2];
      EXPECT_NEAR(wp.condition_number_parallel, cp, 1e-8 * cp) << wp.platform.transpose();
    }
    // FK reproduces the point wherever the point is the upper assembly mode.
    Vector3 cc;
    double R;
    g.circle(wp.theta, cc, R);
    if ((wp.platform - cc).dot(g.up_normal(wp.theta)) > 1e-9) {
      const mpm::DeltaFkResult fk = mpm::delta_fk(model(), wp.theta);
      ASSERT_TRUE(fk.ok);
      max_p = std::max(max_p, (fk.platform - wp.platform).cwiseAbs().maxCoeff());
      ++fk_checked;
      // Same point through the full analysis from q: same conditioning and class.
      mpm::Data data(model());
      mpm::Vector5 q;
      q << 0, 0, wp.theta;
      ASSERT_EQ(mpm::kinematic_analysis(model(), data, mpm::BasePose{}, q), mpm::FkFailure::none);
      EXPECT_NEAR(wp.condition_number, data.condition_number, 1e-8 * data.condition_number);
      EXPECT_EQ(wp.singularity, data.singularity);
    }
  }
  std::cout << "[ info     ] workspace points " << ws.points.size() << " of " << ws.grid_points << ", FK checked "
            << fk_checked << ", max |FK(th) - p| " << max_p << "\n";
  EXPECT_GT(fk_checked, static_cast<int>(ws.points.size()) / 2);
  EXPECT_LT(max_p, 1e-12);
  // Grid points that were left out are really unreachable within the limits.
  int left_out = 0;
  for (int i = 0; i < 9; ++i)
    for (int j = 0; j < 9; ++j)
      for (int k = 0; k < 9; ++k) {
        const int idx[3] = {i, j, k};
        Vector3 p;
        for (int c = 0; c < 3; ++c) p[c] = ws.box_min[c] + (ws.box_max[c] - ws.box_min[c]) * idx[c] / 8;
        if (!mpm::delta_ik(model(), p).reachable) ++left_out;
      }
  EXPECT_EQ(left_out + static_cast<int>(ws.points.size()), ws.grid_points);
}

TEST(Workspace, RejectsBadResolution) {
  mpm::WorkspaceOptions opt;
  opt.resolution = 1;
  EXPECT_ANY_THROW(mpm::sample_workspace(model(), opt));
}

}  // namespace
