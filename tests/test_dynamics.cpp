// Dynamics of the MPM (SPEC.md §4, ERRATA.md "Dynamics"): the energy balance of a simulation
// under a smooth torque (with and without friction), the structure of M, forward/inverse
// consistency, the exact derivatives against finite differences, the ERRATA reference numbers,
// gravity as the gradient of the potential and as virtual work, the thesis variants, friction
// and bad input. The independent mass model (kinetic energy, textbook base equations, Newton–Euler)
// is in test_dynamics_base.cpp.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "mpm/dynamics/dynamics.hpp"
#include "mpm/io/error.hpp"
#include "mpm/kinematics/delta.hpp"
#include "test_util.hpp"

namespace {

using mpm::DynamicsData;
using mpm::DynamicsVariant;
using mpm::Matrix3;
using mpm::Matrix5;
using mpm::Model;
using mpm::Vector3;
using mpm::Vector5;
using mpm_test::central_diff;
using mpm_test::kPi;
using mpm_test::make_q;
using mpm_test::rel_err;
using mpm_test::Rng;

const Model& model() { return mpm::default_model(); }

Model variant(DynamicsVariant v) {
  Model m = model();
  m.dynamics = v;
  return m;
}

Model with_friction() {
  Model m = model();
  m.friction.viscous << 0.01, 0.015, 0.02, 0.025, 0.03;
  m.friction.coulomb << 0.02, 0.03, 0.05, 0.04, 0.06;
  m.friction.coulomb_velocity = 0.05;
  return m;
}

// Delta angles anywhere in the joint range where the Delta assembles.
Vector3 random_reachable_theta(Rng& rng) {
  const Vector3 lo = model().limits.q_min.tail<3>(), hi = model().limits.q_max.tail<3>();
  for (;;) {
    const Vector3 th = rng.uniform3(lo, hi);
    if (mpm::delta_fk(model(), th).ok) return th;
  }
}

// Delta angles in [0.7, 1.6] with a margin around them (finite-difference stencils) and away
// from the singularities (normalised |det A| and min |B_ii| not small).
Vector3 random_regular_theta(Rng& rng) {
  const auto& g = model().geometry;
  return mpm_test::random_regular_theta(
      model(),
      // The three draws as one expression, as before this sampler was shared (which component
      // gets which draw is the compiler's order of evaluating the arguments).
      [&] { return Vector3(rng.uniform(0.7, 1.6), rng.uniform(0.7, 1.6), rng.uniform(0.7, 1.6)); },
      [&](const Vector3& th, const Vector3& p) {
        mpm::Data kd(model());
        mpm::delta_jacobians(model(), kd, th, p);
        return std::abs(kd.det_a) / std::pow(g.a, 3) < 0.02 || kd.B.cwiseAbs().minCoeff() / (g.a * g.b) < 0.1;
      });
}

const Vector3 kStart(1.3, 0.8, 1.4);

// ==========================================================================================
// 1. Energy balance. State (q, qd, W, |W|) with W = int tau.qd dt and D = int f.qd dt, classical
// RK4 on forward_dynamics. Torque: gravity compensation g(q) plus small sinusoids.
struct SimResult {
  double work = 0, abs_work = 0, dissipation = 0, dE = 0, th_min = 1e9, th_max = -1e9;
  Vector5 q, qd;
};

SimResult simulate(const Model& m, const Vector5& q0, const Vector5& qd0, double T, double dt) {
  DynamicsData data(m);
  const Vector5 amp = (Vector5() << 0.02, 0.015, 0.04, 0.04, 0.05).finished();
  const Vector5 freq = (Vector5() << 0.7, 1.1, 1.3, 0.9, 1.7).finished();
  const Vector5 phase = (Vector5() << 0.0, 1.0, 2.0, 0.5, 1.5).finished();
  using State = Eigen::Matrix<double, 13, 1>;  // q, qd, W, |W|, D
  auto rhs = [&](double t, const State& x) {
    const Vector5 q = x.head<5>(), qd = x.segment<5>(5);
    mpm::dynamics_terms(m, data, q, qd);
    Vector5 tau = data.gravity;
    for (int i = 0; i < 5; ++i) tau[i] += amp[i] * std::sin(2 * kPi * freq[i] * t + phase[i]);
    const Vector5 f = mpm::friction_torque(m, qd);
    const Vector5 qdd = mpm::forward_dynamics(m, data, q, qd, tau);
    State dx;
    dx << qd, qdd, tau.dot(qd), std::abs(tau.dot(qd)), f.dot(qd);
    return dx;
  };
  State x = State::Zero();
  x.head<5>() = q0;
  x.segment<5>(5) = qd0;
  SimResult r;
  const int n = static_cast<int>(std::lround(T / dt));
  for (int k = 0; k < n; ++k) {
    const double t = k * dt;
    const State k1 = rhs(t, x);
    const State k2 = rhs(t + dt / 2, x + dt / 2 * k1);
    const State k3 = rhs(t + dt / 2, x + dt / 2 * k2);
    const State k4 = rhs(t + dt, x + dt * k3);
    x += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    r.th_min = std::min(r.th_min, x.segment<3>(2).minCoeff());
    r.th_max = std::max(r.th_max, x.segment<3>(2).maxCoeff());
  }
  r.q = x.head<5>();
  r.qd = x.segment<5>(5);
  r.work = x[10];
  r.abs_work = x[11];
  r.dissipation = x[12];
  r.dE = mpm::energy(m, data, r.q, r.qd).total() - mpm::energy(m, data, q0, qd0).total();
  return r;
}

const Vector5 kSimQ0 = (Vector5() << 0.0, 0.0, 1.1, 1.2, 1.1).finished();
const Vector5 kSimQd0 = (Vector5() << 0.6, 0.2, 0.05, -0.05, 0.03).finished();

TEST(DynamicsEnergy, WorkOfTorquesEqualsChangeOfEnergyWithoutFriction) {
  const SimResult r = simulate(model(), kSimQ0, kSimQd0, 2.0, 1e-4);
  EXPECT_GE(r.th_min, 0.7);
  EXPECT_LE(r.th_max, 1.6);
  EXPECT_EQ(r.dissipation, 0.0);
  const double err = std::abs(r.work - r.dE) / std::max(std::abs(r.dE), r.abs_work);
  std::printf("  q(T) = %s\n", ::testing::PrintToString(r.q.transpose()).c_str());
  std::printf("  no friction: W = %.12f J, dE = %.12f J, int|P| = %.6f J, relative error %.2e; th in [%.3f, %.3f]\n",
              r.work, r.dE, r.abs_work, err, r.th_min, r.th_max);
  EXPECT_LT(err, 1e-6);
  // The motion is not trivial: energy is exchanged and the base moves.
  EXPECT_GT(r.abs_work, 1e-2);
  EXPECT_GT(std::abs(r.q[0]) + std::abs(r.q[1]), 0.5);
}

TEST(DynamicsEnergy, WorkMinusDissipationEqualsChangeOfEnergyWithFriction) {
  const Model m = with_friction();
  const SimResult r = simulate(m, kSimQ0, kSimQd0, 2.0, 1e-4);
  EXPECT_GE(r.th_min, 0.7);
  EXPECT_LE(r.th_max, 1.6);
  const double err = std::abs(r.work - r.dissipation - r.dE) / std::max(std::abs(r.dE), r.abs_work);
  std::printf("  friction: W = %.12f J, D = %.12f J, dE = %.12f J, relative error %.2e\n", r.work, r.dissipation, r.dE,
              err);
  EXPECT_LT(err, 1e-6);
  EXPECT_GT(r.dissipation, 1e-4);  // friction dissipates
}

// The energy depends on th and qd only: not on the wheel angles (nor, on a flat floor, on the
// base pose, which is not even an argument).
TEST(DynamicsEnergy, EnergyIndependentOfWheelAngles) {
  Rng rng(1);
  DynamicsData data(model());
  for (int s = 0; s < 50; ++s) {
    const Vector3 th = random_reachable_theta(rng);
    const Vector5 qd = rng.uniformN<5>(-2, 2);
    const mpm::Energy e0 = mpm::energy(model(), data, make_q(0, 0, th), qd);
    const mpm::Energy e1 = mpm::energy(model(), data, make_q(rng.uniform(-10, 10), rng.uniform(-10, 10), th), qd);
    EXPECT_NEAR(e1.kinetic, e0.kinetic, 1e-14 * e0.kinetic);
    EXPECT_NEAR(e1.potential, e0.potential, 1e-14 * std::abs(e0.potential));
    EXPECT_NEAR(e0.total(), e0.kinetic + e0.potential, 0.0);
    EXPECT_GT(e0.kinetic, 0.0);
  }
}

// ==========================================================================================
// 3. Mass matrix structure, forward/inverse consistency.
TEST(DynamicsMassMatrix, SymmetricPositiveDefiniteOverTheWorkspace) {
  Rng rng(2);
  DynamicsData data(model());
  double min_eig = 1e9, worst_asym = 0;
  for (int s = 0; s < 1500; ++s) {
    const Vector5 q = make_q(rng.uniform(-10, 10), rng.uniform(-10, 10), random_reachable_theta(rng));
    const Matrix5 M = mpm::mass_matrix(model(), data, q);
    const double asym = (M - M.transpose()).cwiseAbs().maxCoeff() / M.cwiseAbs().maxCoeff();
    worst_asym = std::max(worst_asym, asym);
    EXPECT_LT(asym, 1e-14);
    const Eigen::SelfAdjointEigenSolver<Matrix5> es(0.5 * (M + M.transpose()));
    min_eig = std::min(min_eig, es.eigenvalues().minCoeff());
    EXPECT_GT(es.eigenvalues().minCoeff(), 0.0) << q.transpose();
    EXPECT_EQ(M.llt().info(), Eigen::Success);
    // Independent of the wheel angles.
    Vector5 q2 = q;
    q2.head<2>() << rng.uniform(-10, 10), rng.uniform(-10, 10);
    EXPECT_LT((mpm::mass_matrix(model(), data, q2) - M).norm(), 1e-14 * M.norm());
    // dynamics_terms gives the same M.
    mpm::dynamics_terms(model(), data, q, Vector5::Zero());
    EXPECT_LT((data.M - M).norm(), 1e-14 * M.norm());
  }
  std::printf("  1500 configurations: min eigenvalue %.3e, max relative asymmetry %.1e\n", min_eig, worst_asym);
}

// ERRATA: diag M at th = (1.3, 0.8, 1.4) is (0.0456, 0.0447, 0.0480, 0.0749, 0.0462). The wheel
// entries exceed the wheel's I_f plus the cart's own share m_c (r/2)^2 + (I_c + m_c l_a^2)(r/d)^2.
TEST(DynamicsMassMatrix, ErrataDiagonalAtStart) {
  DynamicsData data(model());
  const Matrix5& M = mpm::mass_matrix(model(), data, make_q(0, 0, kStart));
  const Vector5 ref = (Vector5() << 0.0456, 0.0447, 0.0480, 0.0749, 0.0462).finished();
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(M(i, i), ref[i], 5e-5) << i;
  const auto& g = model().geometry;
  const auto& in = model().inertia;
  const double cart = in.m_c * std::pow(g.r / 2, 2) + (in.I_c + in.m_c * g.l_a * g.l_a) * std::pow(g.r / g.d, 2);
  EXPECT_GT(M(0, 0), cart + in.I_f);
  EXPECT_GT(M(1, 1), cart + in.I_f);
}

TEST(DynamicsConsistency, ForwardInverseRoundTrips) {
  Rng rng(3);
  const Model fric = with_friction();
  const std::vector<Model> models = {model(), variant(DynamicsVariant::thesis),
                                     variant(DynamicsVariant::thesis_simplified), fric};
  double worst_fi = 0, worst_if = 0;
  for (const Model& m : models) {
    DynamicsData data(m);
    for (int s = 0; s < 300; ++s) {
      const Vector5 q = make_q(rng.uniform(-10, 10), rng.uniform(-10, 10), random_regular_theta(rng));
      const Vector5 qd = rng.uniformN<5>(-2, 2), qdd = rng.uniformN<5>(-5, 5);
      const Vector5 tau = mpm::inverse_dynamics(m, data, q, qd, qdd);
      const Vector5 qdd2 = mpm::forward_dynamics(m, data, q, qd, tau);
      const double e1 = rel_err(qdd2, qdd);
      worst_fi = std::max(worst_fi, e1);
      EXPECT_LT(e1, 1e-10) << mpm::to_string(m.dynamics) << " q = " << q.transpose();
      const Vector5 tau_in = rng.uniformN<5>(-3, 3);
      const Vector5 qdd3 = mpm::forward_dynamics(m, data, q, qd, tau_in);
      const Vector5 tau2 = mpm::inverse_dynamics(m, data, q, qd, qdd3);
      const double e2 = rel_err(tau2, tau_in);
      worst_if = std::max(worst_if, e2);
      EXPECT_LT(e2, 1e-10) << mpm::to_string(m.dynamics);
      // tau = M qdd + c + g + f with the terms of dynamics_terms.
      mpm::dynamics_terms(m, data, q, qd);
      const Vector5 sum = data.M * qdd + data.coriolis + data.gravity + data.friction;
      EXPECT_LT(rel_err(sum, tau), 1e-12);
    }
  }
  std::printf("  forward(inverse): max relative error %.2e; inverse(forward): %.2e\n", worst_fi, worst_if);
}

// c(s, qd) is quadratic in qd and g(s) does not depend on it.
TEST(DynamicsConsistency, CoriolisQuadraticGravityIndependentOfVelocity) {
  Rng rng(4);
  DynamicsData data(model());
  for (int s = 0; s < 100; ++s) {
    const Vector5 q = make_q(0, 0, random_regular_theta(rng));
    const Vector5 qd = rng.uniformN<5>(-2, 2);
    mpm::dynamics_terms(model(), data, q, qd);
    const Vector5 c1 = data.coriolis, g1 = data.gravity;
    mpm::dynamics_terms(model(), data, q, 2.5 * qd);
    EXPECT_LT(rel_err(data.coriolis, 6.25 * c1), 1e-12);
    EXPECT_LT(rel_err(data.gravity, g1), 1e-14);
    mpm::dynamics_terms(model(), data, q, -qd);
    EXPECT_LT(rel_err(data.coriolis, c1), 1e-12);
    // Instantaneous power balance: d/dt (1/2 qd^T M qd) = qd.(tau - c - g) + 1/2 qd^T Mdot qd must
    // equal qd.(tau - g), so qd.c = 1/2 qd^T Mdot qd (the base's gyroscopic terms do no work);
    // Mdot = sum_k dM/dth_k thd_k by finite differences.
    const double h = 1e-5;
    auto Mt = [&](double t) {
      Vector5 qt = q;
      qt.tail<3>() += t * qd.tail<3>();
      return Matrix5(mpm::mass_matrix(model(), data, qt));
    };
    const Matrix5 Mdot = central_diff(Mt, h);
    EXPECT_NEAR(qd.dot(c1), 0.5 * qd.dot(Mdot * qd), 1e-9 * std::max(1.0, std::abs(qd.dot(c1))));
  }
}

// Traversing a path 1/s times as fast: inverse dynamics at (q, s qd, s^2 qdd) equals
// s^2 rate + gravity + f(s qd) with the two parts of time_scaling_terms at (q, qd, qdd), for every
// dynamics variant and with friction (the online planner's stretch search relies on it).
TEST(DynamicsConsistency, TimeScalingTermsGiveTheTorqueAtEveryStretch) {
  Rng rng(7);
  const std::vector<Model> models = {model(), variant(DynamicsVariant::thesis),
                                     variant(DynamicsVariant::thesis_simplified), with_friction()};
  double worst = 0;
  for (const Model& m : models) {
    DynamicsData data(m);
    for (int n = 0; n < 200; ++n) {
      const Vector5 q = make_q(rng.uniform(-10, 10), rng.uniform(-10, 10), random_regular_theta(rng));
      const Vector5 qd = rng.uniformN<5>(-2, 2), qdd = rng.uniformN<5>(-5, 5);
      Vector5 rate, gravity;
      mpm::time_scaling_terms(m, q, qd, qdd, rate, gravity);
      for (const double s : {1.0, 0.8, 0.31, 0.05, 1.7}) {
        const Vector5 tau = mpm::inverse_dynamics(m, data, q, s * qd, s * s * qdd);
        const Vector5 scaled = s * s * rate + gravity + mpm::friction_torque(m, Vector5(s * qd));
        const double e = (scaled - tau).cwiseAbs().maxCoeff() / std::max(1.0, tau.cwiseAbs().maxCoeff());
        worst = std::max(worst, e);
        EXPECT_LT(e, 1e-12) << mpm::to_string(m.dynamics) << " s = " << s;
      }
      // the gravity part is the torque holding q at rest
      EXPECT_LT(rel_err(gravity, mpm::inverse_dynamics(m, data, q, Vector5::Zero(), Vector5::Zero())), 1e-12);
    }
  }
  std::printf("  time-scaled torques: max relative error %.2e\n", worst);
  Vector5 rate, gravity;  // a non-finite acceleration is refused (unassemblable: DynamicsBadInput)
  EXPECT_THROW(mpm::time_scaling_terms(model(), make_q(0, 0, Vector3(1.3, 0.8, 1.4)), Vector5::Zero(),
                                       Vector5::Constant(std::nan("")), rate, gravity),
               mpm::InputError);
}

// ==========================================================================================
// 4. Derivatives.
TEST(DynamicsDerivatives, MatchFiniteDifferences) {
  Rng rng(5);
  const std::vector<Model> models = {model(), with_friction(), variant(DynamicsVariant::thesis),
                                     variant(DynamicsVariant::thesis_simplified)};
  double worst_th = 0, worst_qd = 0, worst_qdd = 0;
  for (const Model& m : models) {
    DynamicsData data(m), fd(m);
    for (int s = 0; s < 100; ++s) {
      const Vector5 q = make_q(rng.uniform(-10, 10), rng.uniform(-10, 10), random_regular_theta(rng));
      const Vector5 qd = rng.uniformN<5>(-2, 2), qdd = rng.uniformN<5>(-5, 5);
      mpm::inverse_dynamics_derivatives(m, data, q, qd, qdd);
      const Vector5 tau = mpm::inverse_dynamics(m, fd, q, qd, qdd);
      EXPECT_LT(rel_err(data.tau, tau), 1e-12);  // the same value, up to round-off
      EXPECT_TRUE(data.dtau_ds.leftCols<5>().isZero(0.0)) << data.dtau_ds;
      Eigen::Matrix<double, 5, 3> Dth;
      Matrix5 Dqd, Dqdd;
      for (int k = 0; k < 3; ++k)
        Dth.col(k) = central_diff(
            [&](double t) { return Vector5(mpm::inverse_dynamics(m, fd, q + t * Vector5::Unit(2 + k), qd, qdd)); },
            1e-4);
      for (int j = 0; j < 5; ++j) {
        Dqd.col(j) = central_diff(
            [&](double t) { return Vector5(mpm::inverse_dynamics(m, fd, q, qd + t * Vector5::Unit(j), qdd)); }, 1e-4);
        Dqdd.col(j) = central_diff(
            [&](double t) { return Vector5(mpm::inverse_dynamics(m, fd, q, qd, qdd + t * Vector5::Unit(j))); }, 1e-3);
      }
      const double e_th = rel_err(data.dtau_ds.rightCols<3>(), Dth), e_qd = rel_err(data.dtau_dqd, Dqd),
                   e_qdd = rel_err(data.dtau_dqdd, Dqdd);
      worst_th = std::max(worst_th, e_th);
      worst_qd = std::max(worst_qd, e_qd);
      worst_qdd = std::max(worst_qdd, e_qdd);
      EXPECT_LT(e_th, 1e-6) << mpm::to_string(m.dynamics);
      EXPECT_LT(e_qd, 1e-6) << mpm::to_string(m.dynamics);
      EXPECT_LT(e_qdd, 1e-6) << mpm::to_string(m.dynamics);
      EXPECT_LT(rel_err(data.dtau_dqdd, Matrix5(mpm::mass_matrix(m, fd, q))), 1e-14);
    }
  }
  std::printf("  derivatives vs finite differences: d/dth %.2e, d/dqd %.2e, d/dqdd %.2e (relative)\n", worst_th,
              worst_qd, worst_qdd);
}

// Without friction the rates enter tau only through the velocity terms n(qd) = tau(qd) - tau(0),
// a quadratic form, so Euler's identity for homogeneous functions of degree 2 holds exactly:
// (d tau / d qd) qd = 2 n(qd). The closed-form rate Jacobian must satisfy it to round-off (a
// finite-difference check cannot be this tight).
TEST(DynamicsDerivatives, RateJacobianSatisfiesEulersIdentityForTheQuadraticVelocityTerms) {
  Rng rng(7);
  double worst = 0;
  for (Model m : {model(), variant(DynamicsVariant::thesis), variant(DynamicsVariant::thesis_simplified)}) {
    m.friction.viscous.setZero();  // friction is not quadratic in the rates
    m.friction.coulomb.setZero();
    DynamicsData data(m), plain(m);
    for (int s = 0; s < 200; ++s) {
      const Vector5 q = make_q(rng.uniform(-10, 10), rng.uniform(-10, 10), random_regular_theta(rng));
      const Vector5 qd = rng.uniformN<5>(-2, 2), qdd = rng.uniformN<5>(-5, 5);
      mpm::inverse_dynamics_derivatives(m, data, q, qd, qdd);
      const Vector5 tau = mpm::inverse_dynamics(m, plain, q, qd, qdd);  // a copy: the call returns plain.tau
      const Vector5 n = tau - mpm::inverse_dynamics(m, plain, q, Vector5::Zero(), qdd);
      const Vector5 lhs = data.dtau_dqd * qd;
      const double scale = std::max(1.0, (2 * n).norm());
      const double err = (lhs - 2 * n).norm() / scale;
      worst = std::max(worst, err);
      EXPECT_LT(err, 1e-12) << mpm::to_string(m.dynamics) << " sample " << s;
      // Each column is the derivative along one rate: the polarisation of the same quadratic form,
      // n(qd + e_j) - n(qd - e_j) = 2 (d n / d qd) e_j exactly.
      for (int j = 0; j < 5; ++j) {
        const Vector5 np = mpm::inverse_dynamics(m, plain, q, qd + Vector5::Unit(j), qdd);
        const Vector5 nm = mpm::inverse_dynamics(m, plain, q, qd - Vector5::Unit(j), qdd);
        const double ej = (data.dtau_dqd.col(j) - 0.5 * (np - nm)).norm() / std::max(1.0, data.dtau_dqd.col(j).norm());
        worst = std::max(worst, ej);
        EXPECT_LT(ej, 1e-12) << mpm::to_string(m.dynamics) << " column " << j;
      }
    }
  }
  std::printf("  rate Jacobian against the quadratic form's identities: %.2e (relative)\n", worst);
}

// tau does not depend on the wheel angles (and the base pose is not an input at all).
TEST(DynamicsDerivatives, TorqueIndependentOfWheelAngles) {
  Rng rng(6);
  DynamicsData data(model());
  for (int s = 0; s < 100; ++s) {
    const Vector3 th = random_reachable_theta(rng);
    const Vector5 qd = rng.uniformN<5>(-2, 2), qdd = rng.uniformN<5>(-5, 5);
    const Vector5 tau0 = mpm::inverse_dynamics(model(), data, make_q(0, 0, th), qd, qdd);
    const Vector5 tau1 =
        mpm::inverse_dynamics(model(), data, make_q(rng.uniform(-10, 10), rng.uniform(-10, 10), th), qd, qdd);
    EXPECT_LT(rel_err(tau1, tau0), 1e-14);
  }
}

// ==========================================================================================
// 6. Gravity.
TEST(DynamicsGravity, ErrataValuesAtStart) {
  DynamicsData data(model());
  const Vector5 q = make_q(0, 0, kStart);
  const Vector5 ref = (Vector5() << 0, 0, 0.660493975635, 2.46003251843, 0.345644152585).finished();
  const Vector5 tau = mpm::inverse_dynamics(model(), data, q, Vector5::Zero(), Vector5::Zero());
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(tau[i], ref[i], 1e-9) << i;
  mpm::dynamics_terms(model(), data, q, Vector5::Zero());
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(data.gravity[i], ref[i], 1e-9) << i;
  EXPECT_TRUE(data.coriolis.isZero(0.0));
}

// Virtual work: the lower link (its centre at b/2) and the B_i mass give (m_b/2 + m_a) g b cos th_i;
// the platform and the three C_i masses (m_p + 3 m_a) g dz_p/dth_i, dz_p/dth = row z of Jp.
TEST(DynamicsGravity, EqualsVirtualWorkAndGradientOfPotential) {
  Rng rng(7);
  DynamicsData data(model());
  const auto& g = model().geometry;
  const auto& in = model().inertia;
  const double grav = model().gravity;
  double worst_vw = 0, worst_fd = 0;
  for (int s = 0; s < 200; ++s) {
    const Vector3 th = s == 0 ? kStart : random_regular_theta(rng);
    const Vector5 q = make_q(rng.uniform(-10, 10), rng.uniform(-10, 10), th);
    mpm::dynamics_terms(model(), data, q, rng.uniformN<5>(-2, 2));
    const mpm::DeltaFkResult fk = mpm::delta_fk(model(), th);
    ASSERT_TRUE(fk.ok);
    mpm::Data kd(model());
    mpm::delta_jacobians(model(), kd, th, fk.platform);
    Vector5 vw = Vector5::Zero();
    for (int i = 0; i < 3; ++i)
      vw[2 + i] = (in.m_b / 2 + in.m_a) * grav * g.b * std::cos(th[i]) + (in.m_p + 3 * in.m_a) * grav * kd.Jp(2, i);
    worst_vw = std::max(worst_vw, rel_err(data.gravity, vw));
    EXPECT_LT(rel_err(data.gravity, vw), 1e-12);
    Vector5 dV = Vector5::Zero();
    for (int i = 0; i < 5; ++i)
      dV[i] = central_diff(
          [&](double t) { return mpm::energy(model(), data, q + t * Vector5::Unit(i), Vector5::Zero()).potential; },
          1e-4);
    mpm::dynamics_terms(model(), data, q, Vector5::Zero());
    worst_fd = std::max(worst_fd, rel_err(data.gravity, dV));
    EXPECT_LT(rel_err(data.gravity, dV), 1e-8);
    EXPECT_EQ(data.gravity[0], 0.0);
    EXPECT_EQ(data.gravity[1], 0.0);
  }
  std::printf("  gravity vs virtual work %.2e, vs gradient of potential %.2e (relative)\n", worst_vw, worst_fd);
}

// ==========================================================================================
// Thesis variants (ERRATA D3/D4 and its table of "dynamic parameters").
TEST(DynamicsThesis, SimplifiedIsPrintedHandG) {
  const Model m = variant(DynamicsVariant::thesis_simplified);
  Rng rng(8);
  DynamicsData data(m);
  const Vector5 H = (Vector5() << 9.0 / 20000, 9.0 / 20000, 11.0 / 750, 11.0 / 750, 11.0 / 750).finished();
  for (int s = 0; s < 100; ++s) {
    const Vector5 q = make_q(rng.uniform(-10, 10), rng.uniform(-10, 10), random_reachable_theta(rng));
    const Vector5 qd = rng.uniformN<5>(-2, 2), qdd = rng.uniformN<5>(-5, 5);
    Vector5 ref = H.cwiseProduct(qdd);
    for (int i = 0; i < 3; ++i) ref[2 + i] += 0.8829 * std::cos(q[2 + i]);
    EXPECT_LT((mpm::inverse_dynamics(m, data, q, qd, qdd) - ref).cwiseAbs().maxCoeff(), 1e-13);
    EXPECT_LT((mpm::mass_matrix(m, data, q) - Matrix5(H.asDiagonal())).cwiseAbs().maxCoeff(), 1e-15);
    mpm::dynamics_terms(m, data, q, qd);
    EXPECT_LT(data.coriolis.cwiseAbs().maxCoeff(), 1e-15);
  }
}

// With the base still (qd_L = qd_R = qdd_L = qdd_R = 0) the thesis's full Delta equations (sign of
// lambda fixed) equal the coupled model exactly, whatever the Delta's motion; its wheel rows are
// I_f qdd (the reaction of the robot on the base is lost, ERRATA D4).
TEST(DynamicsThesis, FullEqualsCoupledWhenBaseIsStill) {
  const Model th_m = variant(DynamicsVariant::thesis);
  Rng rng(9);
  DynamicsData a(model()), b(th_m);
  double max_diff_moving = 0;
  for (int s = 0; s < 200; ++s) {
    const Vector5 q = make_q(rng.uniform(-10, 10), rng.uniform(-10, 10), random_regular_theta(rng));
    Vector5 qd = rng.uniformN<5>(-2, 2), qdd = rng.uniformN<5>(-5, 5);
    const Vector5 t_th = mpm::inverse_dynamics(th_m, b, q, qd, qdd);
    EXPECT_NEAR(t_th[0], model().inertia.I_f * qdd[0], 1e-15);
    EXPECT_NEAR(t_th[1], model().inertia.I_f * qdd[1], 1e-15);
    max_diff_moving =
        std::max(max_diff_moving,
                 (t_th.tail<3>() - mpm::inverse_dynamics(model(), a, q, qd, qdd).tail<3>()).cwiseAbs().maxCoeff());
    qd.head<2>().setZero();
    qdd.head<2>().setZero();
    const Vector5 tc = mpm::inverse_dynamics(model(), a, q, qd, qdd);
    const Vector5 tt = mpm::inverse_dynamics(th_m, b, q, qd, qdd);
    EXPECT_LT(rel_err(tt.tail<3>(), Vector3(tc.tail<3>())), 1e-12) << q.transpose();
  }
  // With the base moving they differ (the base motion acting on the links and the B_i masses).
  EXPECT_GT(max_diff_moving, 1e-3);
}

// ==========================================================================================
// 7. Friction.
TEST(DynamicsFriction, ViscousPlusSmoothCoulomb) {
  const Model m = with_friction();
  const auto& f = m.friction;
  Rng rng(10);
  for (int s = 0; s < 200; ++s) {
    const Vector5 qd = rng.uniformN<5>(-0.5, 0.5);
    const Vector5 F = mpm::friction_torque(m, qd);
    for (int i = 0; i < 5; ++i) {
      EXPECT_NEAR(F[i], f.viscous[i] * qd[i] + f.coulomb[i] * std::tanh(qd[i] / f.coulomb_velocity), 1e-16);
      EXPECT_GE(F[i] * qd[i], 0.0);  // dissipative
    }
    EXPECT_EQ(mpm::friction_torque(m, -qd), -F);  // odd
  }
  EXPECT_TRUE(mpm::friction_torque(m, Vector5::Zero()).isZero(0.0));
  // Smooth at zero velocity: slope viscous + coulomb / v, no jump.
  for (int i = 0; i < 5; ++i) {
    const double slope = central_diff([&](double t) { return mpm::friction_torque(m, t * Vector5::Unit(i))[i]; }, 1e-5);
    EXPECT_NEAR(slope, f.viscous[i] + f.coulomb[i] / f.coulomb_velocity, 1e-6 * slope);
  }
  // The Coulomb part saturates at +-coulomb.
  for (int i = 0; i < 5; ++i)
    for (double sgn : {-1.0, 1.0}) {
      const double w = sgn * 50 * f.coulomb_velocity;
      const double F = mpm::friction_torque(m, w * Vector5::Unit(i))[i];
      EXPECT_NEAR(F - f.viscous[i] * w, sgn * f.coulomb[i], 1e-15);
    }
  // Default robot: no friction.
  EXPECT_TRUE(mpm::friction_torque(model(), Vector5::Constant(1.0)).isZero(0.0));
}

TEST(DynamicsFriction, AddsToInverseDynamics) {
  const Model m = with_friction();
  Rng rng(11);
  DynamicsData d0(model()), d1(m);
  for (int s = 0; s < 50; ++s) {
    const Vector5 q = make_q(0, 0, random_regular_theta(rng));
    const Vector5 qd = rng.uniformN<5>(-2, 2), qdd = rng.uniformN<5>(-5, 5);
    const Vector5 diff = mpm::inverse_dynamics(m, d1, q, qd, qdd) - mpm::inverse_dynamics(model(), d0, q, qd, qdd);
    EXPECT_LT(rel_err(diff, mpm::friction_torque(m, qd)), 1e-12);
    EXPECT_LT(rel_err(d1.friction, mpm::friction_torque(m, qd)), 1e-15);
  }
}

// ==========================================================================================
// 8. Bad input.
TEST(DynamicsBadInput, NonFiniteInputsThrowInputError) {
  DynamicsData data(model());
  const Vector5 q = make_q(0, 0, kStart), z = Vector5::Zero();
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    for (int i = 0; i < 5; ++i) {
      Vector5 qb = q;
      qb[i] = bad;
      Vector5 vb = z;
      vb[i] = bad;
      EXPECT_THROW(mpm::inverse_dynamics(model(), data, qb, z, z), mpm::InputError);
      EXPECT_THROW(mpm::dynamics_terms(model(), data, qb, z), mpm::InputError);
      EXPECT_THROW(mpm::mass_matrix(model(), data, qb), mpm::InputError);
      EXPECT_THROW(mpm::forward_dynamics(model(), data, qb, z, z), mpm::InputError);
      EXPECT_THROW(mpm::inverse_dynamics_derivatives(model(), data, qb, z, z), mpm::InputError);
      EXPECT_THROW(mpm::energy(model(), data, qb, z), mpm::InputError);
      EXPECT_THROW(mpm::inverse_dynamics(model(), data, q, vb, z), mpm::InputError);
      EXPECT_THROW(mpm::inverse_dynamics(model(), data, q, z, vb), mpm::InputError);
      EXPECT_THROW(mpm::forward_dynamics(model(), data, q, vb, z), mpm::InputError);
      EXPECT_THROW(mpm::forward_dynamics(model(), data, q, z, vb), mpm::InputError);
      EXPECT_THROW(mpm::inverse_dynamics_derivatives(model(), data, q, vb, z), mpm::InputError);
      EXPECT_THROW(mpm::inverse_dynamics_derivatives(model(), data, q, z, vb), mpm::InputError);
      EXPECT_THROW(mpm::energy(model(), data, q, vb), mpm::InputError);
    }
  }
}

// The non-throwing variant of the solvers' trial points: the same torque where inverse_dynamics
// answers, false (and no exception) for every input it refuses.
TEST(DynamicsBadInput, TryInverseDynamicsAgreesOrRefusesWithoutThrowing) {
  Rng rng(11);
  for (const Model& m : {model(), with_friction(), variant(DynamicsVariant::thesis)}) {
    DynamicsData a(m), b(m);
    for (int s = 0; s < 50; ++s) {
      const Vector5 q = make_q(rng.uniform(-3, 3), rng.uniform(-3, 3), random_regular_theta(rng));
      const Vector5 qd = rng.uniformN<5>(-2, 2), qdd = rng.uniformN<5>(-5, 5);
      ASSERT_TRUE(mpm::try_inverse_dynamics(m, a, q, qd, qdd));
      EXPECT_EQ(a.tau, mpm::inverse_dynamics(m, b, q, qd, qdd));  // bit for bit: one code path
    }
    const Vector5 q = make_q(0, 0, Vector3(1.3, 0.8, 1.4)), z = Vector5::Zero();
    for (int i = 0; i < 5; ++i) {
      Vector5 bad = z;
      bad[i] = std::nan("");
      EXPECT_FALSE(mpm::try_inverse_dynamics(m, a, q + bad, z, z));
      EXPECT_FALSE(mpm::try_inverse_dynamics(m, a, q, bad, z));
      EXPECT_FALSE(mpm::try_inverse_dynamics(m, a, q, z, bad));
      bad[i] = std::numeric_limits<double>::infinity();
      EXPECT_FALSE(mpm::try_inverse_dynamics(m, a, q, z, bad));
    }
  }
}

TEST(DynamicsBadInput, UnassemblableDeltaThrowsInputError) {
  const std::vector<Vector3> candidates = {Vector3(0.65, 3.0, 0.65), Vector3(-1.5, -1.5, -1.5), Vector3(3.0, 3.0, 3.0),
                                           Vector3(0.0, 3.1, 0.0)};
  int tested = 0;
  for (const Model& m : {model(), variant(DynamicsVariant::thesis), variant(DynamicsVariant::thesis_simplified)}) {
    DynamicsData data(m);
    for (const Vector3& th : candidates) {
      if (mpm::delta_fk(m, th).ok) continue;
      ++tested;
      const Vector5 q = make_q(0, 0, th), z = Vector5::Zero();
      EXPECT_THROW(mpm::inverse_dynamics(m, data, q, z, z), mpm::InputError) << th.transpose();
      EXPECT_FALSE(mpm::try_inverse_dynamics(m, data, q, z, z)) << th.transpose();  // no throw
      EXPECT_THROW(mpm::dynamics_terms(m, data, q, z), mpm::InputError);
      Vector5 rate, gravity;
      EXPECT_THROW(mpm::time_scaling_terms(m, q, z, z, rate, gravity), mpm::InputError);
      EXPECT_THROW(mpm::mass_matrix(m, data, q), mpm::InputError);
      EXPECT_THROW(mpm::forward_dynamics(m, data, q, z, z), mpm::InputError);
      EXPECT_THROW(mpm::inverse_dynamics_derivatives(m, data, q, z, z), mpm::InputError);
      EXPECT_THROW(mpm::energy(m, data, q, z), mpm::InputError);
      try {
        mpm::inverse_dynamics(m, data, q, z, z);
      } catch (const mpm::InputError& e) {
        EXPECT_FALSE(e.input().empty());
        EXPECT_NE(std::string(e.what()).find("assembl"), std::string::npos) << e.what();
      }
    }
  }
  EXPECT_GE(tested, 3);
}

}  // namespace
