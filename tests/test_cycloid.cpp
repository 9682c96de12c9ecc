// Minimum-time cycloidal profile (SPEC.md §3, ERRATA.md "Cycloid (Chapter 4.1)").
//
// The reference is the mathematics of the cycloid written out here, not the library's code:
//   q(t) = q_I + dq (s - sin(2 pi s)/(2 pi)),  s = t/T,
//   qd = dq (1 - cos 2 pi s)/T,  qdd = 2 pi dq sin(2 pi s)/T^2,  qddd = 4 pi^2 dq cos(2 pi s)/T^3,
// whose peaks are 2|dq|/T (s = 1/2), 2 pi |dq|/T^2 (s = 1/4, 3/4), 4 pi^2 |dq|/T^3 (s = 0, 1/2, 1),
// so the shortest common duration is T = max_j max(2|dq_j|/v_j, sqrt(2 pi |dq_j|/a_j),
// cbrt(4 pi^2 |dq_j|/j_j)) (ERRATA C3). Reference numbers: ERRATA.md. The derivatives are checked
// against finite differences of the position; the torques against inverse_dynamics directly.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "mpm/dynamics/dynamics.hpp"
#include "mpm/io/error.hpp"
#include "mpm/trajectory/cycloid.hpp"
#include "test_util.hpp"

namespace {

using mpm::Vector5;
using mpm_test::kPi;

const mpm::Model& model() { return mpm::default_model(); }

std::string sci(double v) { return mpm_test::sci(v, 6); }

const Vector5 kStart = (Vector5() << 0, 0, 1.3, 0.8, 1.4).finished();
const Vector5 kGoal = (Vector5() << 1, 0.8, 1.1, 1.2, 1.1).finished();

// Independent duration of one joint.
struct JointTime {
  double tv, ta, tj;
  double t() const { return std::max({tv, ta, tj}); }
  mpm::ProfileLimit limit() const {
    if (tv >= ta && tv >= tj) return mpm::ProfileLimit::velocity;
    return ta >= tj ? mpm::ProfileLimit::acceleration : mpm::ProfileLimit::jerk;
  }
};
JointTime joint_time(double dq, double v, double a, double j) {
  dq = std::abs(dq);
  return {2 * dq / v, std::sqrt(2 * kPi * dq / a), std::cbrt(4 * kPi * kPi * dq / j)};
}

// Largest of |x|/limit, per sampled quantity.
struct Peaks {
  Vector5 v = Vector5::Zero(), a = Vector5::Zero(), j = Vector5::Zero();
};
Peaks sample_peaks(const mpm::CycloidProfile& p, int intervals) {
  Peaks pk;
  for (int k = 0; k <= intervals; ++k) {
    const double t = p.duration * k / intervals;
    const mpm::CycloidState st = mpm::cycloid_state(p, t);
    pk.v = pk.v.cwiseMax(st.qd.cwiseAbs());
    pk.a = pk.a.cwiseMax(st.qdd.cwiseAbs());
    pk.j = pk.j.cwiseMax(st.qddd.cwiseAbs());
  }
  return pk;
}

// ------------------------------------------------------------------------------------------
TEST(Cycloid, ErrataDurations) {
  const mpm::CycloidProfile p = mpm::cycloid_min_time(model(), kStart, kGoal);
  const Vector5 errata_tj = (Vector5() << 1.120998, 1.002651, 0.540514, 0.708982, 0.618734).finished();
  for (int j = 0; j < 5; ++j) EXPECT_NEAR(p.per_joint[j], errata_tj[j], 1e-6) << "joint " << j;
  EXPECT_NEAR(p.duration, 1.1209982432796, 1e-12);
  // ERRATA: set by the acceleration limit of thL, T = sqrt(2 pi / 5).
  EXPECT_NEAR(p.duration, std::sqrt(2 * kPi / 5), 1e-14);
  EXPECT_EQ(p.binding_joint, 0);
  EXPECT_EQ(p.binding_limit, mpm::ProfileLimit::acceleration);
  EXPECT_STREQ(mpm::to_string(p.binding_limit), "acceleration");
  // The thesis's printed formula would have given 1.99127 s: we must not.
  EXPECT_GT(std::abs(p.duration - 1.99127), 0.5);
  EXPECT_EQ(p.q_start, kStart);
  EXPECT_EQ(p.q_goal, kGoal);
}

TEST(Cycloid, ErrataSampledMaxima) {
  const mpm::CycloidProfile p = mpm::cycloid_min_time(model(), kStart, kGoal);
  const auto& L = model().limits;
  // 4000 intervals: s = 1/4 (k = 1000), 1/2, 3/4 and both ends are grid points.
  const Peaks pk = sample_peaks(p, 4000);
  // thL hits its acceleration limit exactly (at s = 1/4).
  EXPECT_NEAR(pk.a[0] / L.qdd_max[0], 1.0, 1e-9) << pk.a[0];
  EXPECT_NEAR(pk.a[0], 5.0, 5e-9);
  for (int j = 0; j < 5; ++j) {
    EXPECT_LE(pk.v[j], L.qd_max[j] * (1 + 1e-12)) << "joint " << j;
    EXPECT_LE(pk.a[j], L.qdd_max[j] * (1 + 1e-12)) << "joint " << j;
    EXPECT_LE(pk.j[j], L.qddd_max[j] * (1 + 1e-12)) << "joint " << j;
  }
  // ERRATA: max |qd| = 1.784 (thL: 2 * 1 / T), max |qddd| = 28.02 (thL: 4 pi^2 / T^3).
  EXPECT_NEAR(pk.v.maxCoeff(), 1.784, 5e-4);
  EXPECT_NEAR(pk.j.maxCoeff(), 28.02, 5e-3);
  const double T = p.duration;
  EXPECT_NEAR(pk.v[0], 2 / T, 1e-12);
  EXPECT_NEAR(pk.j[0], 4 * kPi * kPi / (T * T * T), 1e-10);
  RecordProperty("max_qd", sci(pk.v.maxCoeff()));
  RecordProperty("max_qddd", sci(pk.j.maxCoeff()));
}

TEST(Cycloid, BoundaryConditionsAndShape) {
  mpm_test::Rng rng(11);
  const auto& L = model().limits;
  for (int c = 0; c < 50; ++c) {
    Vector5 a, b;
    for (int j = 0; j < 5; ++j) {
      a[j] = rng.uniform(L.q_min[j], L.q_max[j]);
      b[j] = rng.uniform(L.q_min[j], L.q_max[j]);
    }
    const mpm::CycloidProfile p = mpm::cycloid_min_time(model(), a, b);
    ASSERT_GT(p.duration, 0);
    const Vector5 dq = b - a;
    const double scale = dq.cwiseAbs().maxCoeff();
    const mpm::CycloidState s0 = mpm::cycloid_state(p, 0), s1 = mpm::cycloid_state(p, p.duration);
    EXPECT_LE((s0.q - a).cwiseAbs().maxCoeff(), 1e-15 * (1 + a.cwiseAbs().maxCoeff()));
    EXPECT_LE((s1.q - b).cwiseAbs().maxCoeff(), 1e-14 * (1 + b.cwiseAbs().maxCoeff()));
    const double vs = scale / p.duration, as = scale / (p.duration * p.duration);
    EXPECT_LE(s0.qd.cwiseAbs().maxCoeff(), 1e-14 * vs);
    EXPECT_LE(s1.qd.cwiseAbs().maxCoeff(), 1e-14 * vs);
    EXPECT_LE(s0.qdd.cwiseAbs().maxCoeff(), 1e-14 * as);
    EXPECT_LE(s1.qdd.cwiseAbs().maxCoeff(), 1e-13 * as);
    // ERRATA C4: the jerk is not zero at the ends; it is +-4 pi^2 dq / T^3 there.
    const Vector5 jerk_end = 4 * kPi * kPi * dq / std::pow(p.duration, 3);
    EXPECT_LE((s0.qddd - jerk_end).norm(), 1e-12 * (1 + jerk_end.norm()));
    EXPECT_LE((s1.qddd - jerk_end).norm(), 1e-12 * (1 + jerk_end.norm()));
    // Midpoint: half-way, at peak velocity, zero acceleration, jerk -4 pi^2 dq / T^3.
    const mpm::CycloidState sm = mpm::cycloid_state(p, p.duration / 2);
    EXPECT_LE((sm.q - (a + b) / 2).norm(), 1e-14 * (1 + a.norm() + b.norm()));
    EXPECT_LE((sm.qd - 2 * dq / p.duration).norm(), 1e-13 * (1 + dq.norm() / p.duration));
    EXPECT_LE((sm.qddd + jerk_end).norm(), 1e-12 * (1 + jerk_end.norm()));
    // Monotone between the ends: every joint moves in the direction of dq only.
    for (int k = 1; k < 50; ++k) {
      const mpm::CycloidState st = mpm::cycloid_state(p, p.duration * k / 50);
      for (int j = 0; j < 5; ++j) EXPECT_GE(st.qd[j] * dq[j], 0) << "joint " << j;
    }
    // Clamped outside [0, T].
    const mpm::CycloidState before = mpm::cycloid_state(p, -1), after = mpm::cycloid_state(p, p.duration + 1);
    EXPECT_LE((before.q - a).norm(), 1e-14 * (1 + a.norm()));
    EXPECT_LE((after.q - b).norm(), 1e-13 * (1 + b.norm()));
  }
}

TEST(Cycloid, DerivativesAreFiniteDifferencesOfPosition) {
  mpm_test::Rng rng(12);
  const auto& L = model().limits;
  double worst = 0;
  for (int c = 0; c < 40; ++c) {
    Vector5 a, b;
    for (int j = 0; j < 5; ++j) {
      a[j] = rng.uniform(L.q_min[j], L.q_max[j]);
      b[j] = rng.uniform(L.q_min[j], L.q_max[j]);
    }
    const mpm::CycloidProfile p = mpm::cycloid_min_time(model(), a, b);
    const double T = p.duration, h = 1e-4 * T;
    const double dq = (b - a).norm();
    for (int k = 0; k < 10; ++k) {
      const double t = rng.uniform(0.01 * T, 0.99 * T);  // away from the clamped ends
      const Vector5 fd_qd =
          mpm_test::central_diff([&](double dt) -> Vector5 { return mpm::cycloid_state(p, t + dt).q; }, h);
      const Vector5 fd_qdd =
          mpm_test::central_diff([&](double dt) -> Vector5 { return mpm::cycloid_state(p, t + dt).qd; }, h);
      const Vector5 fd_qddd =
          mpm_test::central_diff([&](double dt) -> Vector5 { return mpm::cycloid_state(p, t + dt).qdd; }, h);
      const mpm::CycloidState st = mpm::cycloid_state(p, t);
      // Scales of the quantities: dq/T, dq/T^2, dq/T^3 (times 2, 2 pi, 4 pi^2).
      const double e1 = (fd_qd - st.qd).norm() / (dq / T);
      const double e2 = (fd_qdd - st.qdd).norm() / (dq / (T * T));
      const double e3 = (fd_qddd - st.qddd).norm() / (dq / (T * T * T));
      worst = std::max({worst, e1, e2, e3});
      EXPECT_LT(e1, 1e-8);
      EXPECT_LT(e2, 1e-8);
      EXPECT_LT(e3, 1e-8);
    }
  }
  RecordProperty("worst_fd_relative_error", sci(worst));
}

TEST(Cycloid, ZeroDisplacementHasZeroDuration) {
  const mpm::CycloidProfile p = mpm::cycloid_min_time(model(), kStart, kStart);
  EXPECT_EQ(p.duration, 0);
  EXPECT_EQ(p.per_joint, Vector5::Zero());
  EXPECT_EQ(p.binding_joint, -1);
  EXPECT_EQ(p.binding_limit, mpm::ProfileLimit::none);
  for (double t : {0.0, 0.5, 1.0}) {
    const mpm::CycloidState st = mpm::cycloid_state(p, t);
    EXPECT_EQ(st.q, kStart);
    EXPECT_EQ(st.qd, Vector5::Zero());
    EXPECT_EQ(st.qdd, Vector5::Zero());
    EXPECT_EQ(st.qddd, Vector5::Zero());
  }
  // Torques at rest are the gravity torques (ERRATA reference numbers).
  const mpm::ProfileTorques tq = mpm::profile_torques(model(), p, 3);
  ASSERT_EQ(tq.samples.size(), 3u);
  const Vector5 g_ref = (Vector5() << 0, 0, 0.660493975635, 2.46003251843, 0.345644152585).finished();
  for (const auto& s : tq.samples) EXPECT_LE((s.tau - g_ref).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_TRUE(tq.feasible);
}

// Random displacements and random limits: the binding limit is met exactly (closed-form peaks and
// samples) and no limit is exceeded.
TEST(Cycloid, RandomLimitsSweep) {
  mpm_test::Rng rng(2024);
  mpm::Model m = model();
  const int cases = 12000;
  std::array<int, 4> binding_count{};
  double worst_binding = 0, worst_over = 0;
  for (int c = 0; c < cases; ++c) {
    for (int j = 0; j < 5; ++j) {
      // Log-uniform limits over two decades each, so all three kinds of limit bind.
      m.limits.qd_max[j] = std::pow(10.0, rng.uniform(-1, 1));
      m.limits.qdd_max[j] = std::pow(10.0, rng.uniform(-1, 1.5));
      m.limits.qddd_max[j] = std::pow(10.0, rng.uniform(-1, 2.5));
    }
    Vector5 a, b;
    for (int j = 0; j < 5; ++j) {
      a[j] = rng.uniform(m.limits.q_min[j], m.limits.q_max[j]);
      // Some joints do not move at all.
      b[j] = rng.uniform(0, 1) < 0.1 ? a[j] : rng.uniform(m.limits.q_min[j], m.limits.q_max[j]);
    }
    const mpm::CycloidProfile p = mpm::cycloid_min_time(m, a, b);
    const Vector5 dq = b - a;
    // Independent duration.
    double T = 0;
    int bj = -1;
    mpm::ProfileLimit bl = mpm::ProfileLimit::none;
    for (int j = 0; j < 5; ++j) {
      const JointTime jt = joint_time(dq[j], m.limits.qd_max[j], m.limits.qdd_max[j], m.limits.qddd_max[j]);
      ASSERT_NEAR(p.per_joint[j], jt.t(), 1e-12 * (1 + jt.t())) << "case " << c << " joint " << j;
      if (dq[j] != 0 && jt.t() > T) {
        T = jt.t();
        bj = j;
        bl = jt.limit();
      }
    }
    if (bj < 0) {
      EXPECT_EQ(p.duration, 0);
      continue;
    }
    ASSERT_NEAR(p.duration, T, 1e-12 * T) << "case " << c;
    ASSERT_EQ(p.binding_joint, bj) << "case " << c;
    ASSERT_EQ(p.binding_limit, bl) << "case " << c;
    ++binding_count[static_cast<int>(bl)];

    // Closed-form peaks with the common duration.
    const double Td = p.duration;
    Peaks cf;
    for (int j = 0; j < 5; ++j) {
      const double d = std::abs(dq[j]);
      cf.v[j] = 2 * d / Td;
      cf.a[j] = 2 * kPi * d / (Td * Td);
      cf.j[j] = 4 * kPi * kPi * d / (Td * Td * Td);
    }
    // Samples, on a grid that contains s = 0, 1/4, 1/2, 3/4, 1 (where the peaks are).
    const Peaks sm = sample_peaks(p, 64);
    for (const Peaks* pk : std::array<const Peaks*, 2>{&cf, &sm}) {
      for (int j = 0; j < 5; ++j) {
        const double rv = pk->v[j] / m.limits.qd_max[j], ra = pk->a[j] / m.limits.qdd_max[j],
                     rj = pk->j[j] / m.limits.qddd_max[j];
        worst_over = std::max({worst_over, rv - 1, ra - 1, rj - 1});
        ASSERT_LE(rv, 1 + 1e-12) << "case " << c << " joint " << j;
        ASSERT_LE(ra, 1 + 1e-12) << "case " << c << " joint " << j;
        ASSERT_LE(rj, 1 + 1e-12) << "case " << c << " joint " << j;
      }
      const double hit = bl == mpm::ProfileLimit::velocity       ? pk->v[bj] / m.limits.qd_max[bj]
                         : bl == mpm::ProfileLimit::acceleration ? pk->a[bj] / m.limits.qdd_max[bj]
                                                                 : pk->j[bj] / m.limits.qddd_max[bj];
      worst_binding = std::max(worst_binding, std::abs(hit - 1));
      ASSERT_NEAR(hit, 1.0, 1e-9) << "case " << c << " joint " << bj << " " << mpm::to_string(bl);
    }
  }
  // The sweep exercised every kind of binding limit.
  EXPECT_GT(binding_count[1], 500) << "velocity";
  EXPECT_GT(binding_count[2], 500) << "acceleration";
  EXPECT_GT(binding_count[3], 500) << "jerk";
  RecordProperty("binding_velocity", binding_count[1]);
  RecordProperty("binding_acceleration", binding_count[2]);
  RecordProperty("binding_jerk", binding_count[3]);
  RecordProperty("worst_binding_relative_miss", sci(worst_binding));
  RecordProperty("worst_relative_excess", sci(worst_over));
}

// ------------------------------------------------------------------------------------------
void expect_input_error(const Vector5& from, const Vector5& to, const std::string& must_name) {
  try {
    (void)mpm::cycloid_min_time(model(), from, to, "--from", "--to");
    ADD_FAILURE() << "no InputError; expected one naming " << must_name;
  } catch (const mpm::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(must_name), std::string::npos) << e.what();
    EXPECT_NE(e.input().find(must_name), std::string::npos) << e.input();
  }
}

TEST(Cycloid, BadInputsThrowNamingTheInput) {
  Vector5 bad = kStart;
  bad[2] = 2.0;  // th1 above its limit 1.65
  expect_input_error(bad, kGoal, "--from");
  expect_input_error(bad, kGoal, "th1");
  expect_input_error(kStart, bad, "--to");
  bad = kGoal;
  bad[0] = 11;  // wheel limit 10
  expect_input_error(kStart, bad, "--to");
  expect_input_error(kStart, bad, "thL");
  bad = kGoal;
  bad[3] = std::numeric_limits<double>::quiet_NaN();
  expect_input_error(kStart, bad, "--to");
  expect_input_error(kStart, bad, "th2");
  bad = kStart;
  bad[1] = std::numeric_limits<double>::infinity();
  expect_input_error(bad, kGoal, "thR");
  // Default names.
  bad = kStart;
  bad[4] = 0.1;
  EXPECT_THROW((void)mpm::cycloid_min_time(model(), bad, kGoal), mpm::InputError);
  try {
    (void)mpm::cycloid_min_time(model(), bad, kGoal);
  } catch (const mpm::InputError& e) {
    EXPECT_NE(e.input().find("from"), std::string::npos) << e.input();
    EXPECT_NE(e.input().find("th3"), std::string::npos) << e.input();
  }
  // Bad sample count.
  const mpm::CycloidProfile p = mpm::cycloid_min_time(model(), kStart, kGoal);
  EXPECT_THROW((void)mpm::profile_torques(model(), p, 1), mpm::InputError);
}

// ------------------------------------------------------------------------------------------
TEST(CycloidTorques, EqualInverseDynamicsAtTheSamples) {
  const mpm::CycloidProfile p = mpm::cycloid_min_time(model(), kStart, kGoal);
  const int n = 81;
  const mpm::ProfileTorques tq = mpm::profile_torques(model(), p, n);
  ASSERT_EQ(static_cast<int>(tq.samples.size()), n);
  mpm::DynamicsData dyn(model());
  Vector5 max_tau = Vector5::Zero();
  for (int k = 0; k < n; ++k) {
    const mpm::ProfileSample& s = tq.samples[k];
    EXPECT_NEAR(s.t, p.duration * k / (n - 1), 1e-15);
    const mpm::CycloidState st = mpm::cycloid_state(p, s.t);
    EXPECT_EQ(s.state.q, st.q);
    EXPECT_EQ(s.state.qd, st.qd);
    EXPECT_EQ(s.state.qdd, st.qdd);
    const Vector5 tau = mpm::inverse_dynamics(model(), dyn, st.q, st.qd, st.qdd);
    EXPECT_LE((s.tau - tau).norm(), 1e-12 * (1 + tau.norm())) << "sample " << k;
    // Inverse dynamics is M qdd + c + g (+ f, zero by default) from the separate terms too.
    mpm::dynamics_terms(model(), dyn, st.q, st.qd);
    const Vector5 sum = dyn.M * st.qdd + dyn.coriolis + dyn.gravity + dyn.friction;
    EXPECT_LE((s.tau - sum).norm(), 1e-12 * (1 + sum.norm())) << "sample " << k;
    max_tau = max_tau.cwiseMax(tau.cwiseAbs());
  }
  EXPECT_EQ(tq.samples.front().t, 0);
  EXPECT_NEAR(tq.samples.back().t, p.duration, 1e-15);
  // Default robot: feasible, nothing clamped, max |tau| as in ERRATA (81 samples).
  EXPECT_TRUE(tq.feasible);
  for (int j = 0; j < 5; ++j) EXPECT_EQ(tq.clamped_samples[j], 0) << "joint " << j;
  EXPECT_EQ(tq.max_excess, Vector5::Zero());
  const Vector5 errata = (Vector5() << 0.240, 0.194, 2.752, 2.675, 2.767).finished();
  for (int j = 0; j < 5; ++j) {
    EXPECT_NEAR(tq.max_abs_tau[j], errata[j], 1e-3) << "joint " << j;
    EXPECT_NEAR(tq.max_abs_tau[j], max_tau[j], 1e-12) << "joint " << j;
  }
  for (const auto& s : tq.samples) {
    EXPECT_EQ(s.tau_clamped, s.tau);
    for (bool c : s.clamped) EXPECT_FALSE(c);
  }
}

TEST(CycloidTorques, ClampingIsReported) {
  mpm::Model m = model();
  const double lim = 2.0;  // below the Delta's peak torques (~2.7 N m)
  for (int j = 2; j < 5; ++j) {
    m.limits.tau_max[j] = lim;
    m.limits.tau_min[j] = -lim;
  }
  const mpm::CycloidProfile p = mpm::cycloid_min_time(m, kStart, kGoal);
  const int n = 161;
  const mpm::ProfileTorques tq = mpm::profile_torques(m, p, n);
  ASSERT_EQ(static_cast<int>(tq.samples.size()), n);
  EXPECT_FALSE(tq.feasible);
  std::array<int, 5> over{};
  Vector5 max_abs = Vector5::Zero();
  for (const auto& s : tq.samples) {
    for (int j = 0; j < 5; ++j) {
      max_abs[j] = std::max(max_abs[j], std::abs(s.tau[j]));
      const bool out = s.tau[j] > m.limits.tau_max[j] || s.tau[j] < m.limits.tau_min[j];
      over[j] += out;
      EXPECT_EQ(s.clamped[j], out);
      EXPECT_GE(s.tau_clamped[j], m.limits.tau_min[j]);
      EXPECT_LE(s.tau_clamped[j], m.limits.tau_max[j]);
      if (out)
        EXPECT_EQ(s.tau_clamped[j], s.tau[j] > 0 ? m.limits.tau_max[j] : m.limits.tau_min[j]);
      else
        EXPECT_EQ(s.tau_clamped[j], s.tau[j]);
    }
  }
  for (int j = 0; j < 5; ++j) {
    EXPECT_EQ(tq.clamped_samples[j], over[j]) << "joint " << j;
    EXPECT_NEAR(tq.max_abs_tau[j], max_abs[j], 1e-12) << "joint " << j;
  }
  // The wheels stay within +-1 N m; every Delta joint exceeds +-2 N m somewhere.
  EXPECT_EQ(tq.clamped_samples[0], 0);
  EXPECT_EQ(tq.clamped_samples[1], 0);
  for (int j = 2; j < 5; ++j) {
    EXPECT_GT(tq.clamped_samples[j], 0) << "joint " << j;
    EXPECT_NEAR(tq.max_excess[j], max_abs[j] - lim, 1e-12) << "joint " << j;
    EXPECT_GT(tq.max_excess[j], 0.5);  // ERRATA peaks 2.675..2.767 against 2
  }
  EXPECT_EQ(tq.max_excess[0], 0);
  EXPECT_EQ(tq.max_excess[1], 0);
}

}  // namespace
