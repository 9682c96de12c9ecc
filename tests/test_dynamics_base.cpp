// Dynamics of the MPM checked against an *independent* mass model written in this file from the
// definitions of SPEC.md §1/§4 (not from src/dynamics): every mass element's world position and
// velocity from the geometry (B = M - l_b X_M + h e_z, A_i = B + e dir_i, B_i = A_i + b_i(th_i),
// lower-link rod centre A_i + b_i/2, P = B + p, C_i = P + u dir_i, cart A = M - l_a X_M), the
// platform position from the sphere intersection and its velocity from A pdot = B thdot.
//
//  * kinetic energy 1/2 qd^T M qd = sum of the elements' kinetic energies, and M itself;
//  * the textbook differential-drive equations of the base (Newton–Euler of the whole robot as
//    one rigid body when the Delta is frozen), including the gyroscopic terms of the offset mass
//    centre that an energy test cannot see (ERRATA, "Notes for the implementation");
//  * for general motion, tau_j = sum_k m_k (a_k + g e_z) . dv_k/dqd_j + sum_b dH_b/dt . dw_b/dqd_j
//    with the accelerations a_k and the rates of angular momentum dH_b/dt obtained by
//    differentiating the independent velocities in time along a trajectory on which the base
//    pose is integrated from the no-slip conditions (Kane / Newton–Euler, no Lagrangian at all);
//  * the Delta rows by Lagrange's equations of the reduced kinetic energy (valid for the
//    holonomic Delta coordinates; the wheel rows are nonholonomic and are not).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

#include "mpm/dynamics/dynamics.hpp"
#include "mpm/kinematics/delta.hpp"
#include "test_util.hpp"

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using mpm::Matrix5;
using mpm::Vector5;
using mpm_test::central_diff;
using mpm_test::kPi;
using mpm_test::make_q;
using mpm_test::rel_err;
using mpm_test::Rng;

const mpm::Model& model() { return mpm::default_model(); }

struct BasePose {
  double x = 0, y = 0, phi = 0;
};

// ------------------------------------------------------------------------------------------
// Independent Delta geometry in frame B (SPEC §2): dir_i = (cos phi_i, sin phi_i, 0), phi_i = i pi/2.
Vector3d dir(int limb) {
  const double ph = (limb + 1) * kPi / 2;
  return {std::cos(ph), std::sin(ph), 0};
}

struct DeltaState {
  Vector3d p;   // platform centre in B
  Matrix3d Jp;  // pdot = Jp thdot
};

// Sphere intersection: P is at distance a from the centres s_i = e_i + b_i - c_i; the upper
// assembly mode (above the plane of the centres).
bool delta_state(const mpm::Model& m, const Vector3d& th, DeltaState& out) {
  const auto& g = m.geometry;
  Vector3d s[3];
  for (int i = 0; i < 3; ++i)
    s[i] = (g.e - g.u) * dir(i) + g.b * (std::cos(th[i]) * dir(i) + std::sin(th[i]) * Vector3d::UnitZ());
  const Vector3d a1 = s[1] - s[0], a2 = s[2] - s[0];
  Vector3d n = a1.cross(a2);
  const Vector3d cc = s[0] + (a1.squaredNorm() * a2 - a2.squaredNorm() * a1).cross(n) / (2 * n.squaredNorm());
  const double R2 = (cc - s[0]).squaredNorm();
  if (R2 > g.a * g.a) return false;
  if (n.z() < 0) n = -n;
  out.p = cc + std::sqrt(g.a * g.a - R2) * n.normalized();
  // Differentiating |p + c_i - e_i - b_i|^2 = a^2: A pdot = diag(B) thdot.
  Matrix3d A;
  Vector3d B;
  for (int i = 0; i < 3; ++i) {
    const Vector3d link = out.p - s[i];
    const Vector3d dbi = g.b * (-std::sin(th[i]) * dir(i) + std::cos(th[i]) * Vector3d::UnitZ());
    A.row(i) = link.transpose();
    B[i] = link.dot(dbi);
  }
  out.Jp = A.inverse() * B.asDiagonal();
  return true;
}

// ------------------------------------------------------------------------------------------
// Independent mass model, world frame.
struct Point {
  double m;
  Vector3d r, v;
};
struct Body {  // rotational part of a rigid body: inertia about its mass centre (world axes)
  Matrix3d I;
  Vector3d w;
};
struct Elements {
  std::vector<Point> points;
  std::vector<Body> bodies;
  double wheel_ke = 0;
  double kinetic() const {
    double T = wheel_ke;
    for (const Point& p : points) T += 0.5 * p.m * p.v.squaredNorm();
    for (const Body& b : bodies) T += 0.5 * b.w.dot(b.I * b.w);
    return T;
  }
  double potential(double grav) const {
    double V = 0;
    for (const Point& p : points) V += p.m * grav * p.r.z();
    return V;
  }
};

Elements elements(const mpm::Model& m, const BasePose& base, const Vector5& q, const Vector5& qd) {
  const auto& g = m.geometry;
  const auto& in = m.inertia;
  const Vector3d th = q.tail<3>(), thd = qd.tail<3>();
  DeltaState ds;
  if (!delta_state(m, th, ds)) ADD_FAILURE() << "no assembly at " << th.transpose();
  const Matrix3d R = Eigen::AngleAxisd(base.phi, Vector3d::UnitZ()).toRotationMatrix();
  const Vector3d ez = Vector3d::UnitZ(), X = R.col(0);
  const Vector3d Mw(base.x, base.y, 0);
  // No slip: left wheel at +d/2 on Y_M (contact speed r qd_L), right wheel at -d/2.
  const double v = 0.5 * g.r * (qd[0] + qd[1]);
  const double om = g.r / g.d * (qd[1] - qd[0]);
  auto carried = [&](const Vector3d& x) -> Vector3d { return v * X + om * ez.cross(x - Mw); };

  Elements E;
  const Vector3d Bw = Mw - g.l_b * X + g.h * ez;
  // Cart: m_c at A = M - l_a X_M, I_c about the vertical through A.
  const Vector3d A = Mw - g.l_a * X;
  E.points.push_back({in.m_c, A, carried(A)});
  E.bodies.push_back({in.I_c * ez * ez.transpose(), om * ez});
  // Platform m_p at P with I_p about the vertical; m_a at each C_i (it translates with P).
  const Vector3d P = Bw + R * ds.p, Pd_rel = R * ds.Jp * thd;
  E.points.push_back({in.m_p, P, carried(P) + Pd_rel});
  E.bodies.push_back({in.I_p * ez * ez.transpose(), om * ez});
  for (int i = 0; i < 3; ++i) {
    const Vector3d Ci = P + g.u * R * dir(i);
    E.points.push_back({in.m_a, Ci, carried(Ci) + Pd_rel});
  }
  // Limbs: uniform lower-link rod about A_i, m_a at its end B_i.
  for (int i = 0; i < 3; ++i) {
    const Vector3d Ai = Bw + g.e * R * dir(i);
    const Vector3d bi = g.b * R * (std::cos(th[i]) * dir(i) + std::sin(th[i]) * ez);
    const Vector3d dbi = g.b * R * (-std::sin(th[i]) * dir(i) + std::cos(th[i]) * ez);
    const Vector3d Bi = Ai + bi, Gi = Ai + 0.5 * bi;
    E.points.push_back({in.m_a, Bi, carried(Bi) + dbi * thd[i]});
    E.points.push_back({in.m_b, Gi, carried(Gi) + 0.5 * dbi * thd[i]});
    // The rod turns about k_i = dir_i x e_z (fixed in M): k_i x b_i = db_i/dth_i.
    const Vector3d ki = R * dir(i).cross(ez);
    EXPECT_LT((ki.cross(bi) - dbi).norm(), 1e-15);
    const Vector3d uh = bi / g.b;
    const Matrix3d Irod = in.m_b * g.b * g.b / 12.0 * (Matrix3d::Identity() - uh * uh.transpose());
    E.bodies.push_back({Irod, om * ez + thd[i] * ki});
  }
  E.wheel_ke = 0.5 * in.I_f * (qd[0] * qd[0] + qd[1] * qd[1]);
  return E;
}

// M from the independent kinetic energy by polarisation: T(x) = 1/2 x^T M x.
Matrix5 independent_mass_matrix(const mpm::Model& m, const BasePose& base, const Vector5& q) {
  Matrix5 M;
  auto T = [&](const Vector5& qd) { return elements(m, base, q, qd).kinetic(); };
  for (int i = 0; i < 5; ++i) M(i, i) = 2 * T(Vector5::Unit(i));
  for (int i = 0; i < 5; ++i)
    for (int j = i + 1; j < 5; ++j)
      M(i, j) = M(j, i) = T(Vector5::Unit(i) + Vector5::Unit(j)) - 0.5 * (M(i, i) + M(j, j));
  return M;
}

// Random Delta angles in [0.7, 1.6] where the Delta assembles with a margin and Jp is moderate.
Vector3d random_theta(Rng& rng) {
  for (;;) {
    const Vector3d th(rng.uniform(0.7, 1.6), rng.uniform(0.7, 1.6), rng.uniform(0.7, 1.6));
    DeltaState ds;
    bool ok = delta_state(model(), th, ds) && ds.Jp.norm() < 3.0;
    for (int c = 0; c < 8 && ok; ++c) {
      Vector3d d;
      for (int i = 0; i < 3; ++i) d[i] = (c >> i & 1) ? 2e-2 : -2e-2;
      ok = delta_state(model(), th + d, ds);
    }
    if (ok) return th;
  }
}

// ==========================================================================================
TEST(DynamicsIndependentModel, PlatformMatchesLibraryKinematics) {
  Rng rng(11);
  for (int s = 0; s < 50; ++s) {
    const Vector3d th = random_theta(rng);
    DeltaState ds;
    ASSERT_TRUE(delta_state(model(), th, ds));
    const mpm::DeltaFkResult fk = mpm::delta_fk(model(), th);
    ASSERT_TRUE(fk.ok);
    EXPECT_LT((fk.platform - ds.p).norm(), 1e-13) << th.transpose();
  }
  // ERRATA reference position at the start configuration.
  DeltaState ds;
  ASSERT_TRUE(delta_state(model(), Vector3d(1.3, 0.8, 1.4), ds));
  EXPECT_LT((ds.p - Vector3d(-0.1176100603272921, 0.013369270243835036, 0.3332355759827128)).norm(), 1e-14);
}

TEST(DynamicsIndependentModel, KineticEnergyEqualsSumOverMassElements) {
  Rng rng(12);
  mpm::DynamicsData data(model());
  double worst = 0, worst_M = 0;
  for (int s = 0; s < 300; ++s) {
    const Vector3d th = random_theta(rng);
    const Vector5 q = make_q(rng.uniform(-10, 10), rng.uniform(-10, 10), th);
    const Vector5 qd = rng.uniformN<5>(-2, 2);
    const BasePose base{rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-kPi, kPi)};
    const double T_ref = elements(model(), base, q, qd).kinetic();
    const Matrix5& M = mpm::mass_matrix(model(), data, q);
    const double T_M = 0.5 * qd.dot(M * qd);
    const mpm::Energy en = mpm::energy(model(), data, q, qd);
    worst = std::max({worst, std::abs(T_M - T_ref) / T_ref, std::abs(en.kinetic - T_ref) / T_ref});
    EXPECT_NEAR(T_M, T_ref, 1e-12 * T_ref);
    EXPECT_NEAR(en.kinetic, T_ref, 1e-12 * T_ref);
    // On a flat floor the base pose does not matter.
    const BasePose other{rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-kPi, kPi)};
    EXPECT_NEAR(elements(model(), other, q, qd).kinetic(), T_ref, 1e-12 * T_ref);
    // The whole matrix, by polarisation of the independent kinetic energy.
    if (s % 5 == 0) {
      const Matrix5 M_ref = independent_mass_matrix(model(), base, q);
      worst_M = std::max(worst_M, rel_err(mpm::mass_matrix(model(), data, q), M_ref));
      EXPECT_LT(rel_err(mpm::mass_matrix(model(), data, q), M_ref), 1e-12);
    }
  }
  std::printf("  kinetic energy: max relative error %.2e; M by polarisation: %.2e\n", worst, worst_M);
}

TEST(DynamicsIndependentModel, PotentialEnergyEqualsSumOverMassElements) {
  Rng rng(13);
  mpm::DynamicsData data(model());
  for (int s = 0; s < 100; ++s) {
    const Vector5 q = make_q(rng.uniform(-10, 10), rng.uniform(-10, 10), random_theta(rng));
    // energy() puts the zero level at the floor, the cart mass centre on it.
    const double V_ref = elements(model(), BasePose{}, q, Vector5::Zero()).potential(model().gravity);
    EXPECT_NEAR(mpm::energy(model(), data, q, Vector5::Zero()).potential, V_ref, 1e-12 * V_ref);
  }
}

// ------------------------------------------------------------------------------------------
// The base alone: with the Delta frozen (thdot = thddot = 0) the robot is one rigid body of mass
// m_tot, mass centre (x_G, y_G) in frame M and yaw inertia I_M about the vertical through M.
// M moves at v along X_M and turns at omega, so a body point rho (frame M) accelerates at
//   a = (vdot, v omega, 0) + omegadot e_z x rho - omega^2 rho_xy.
// Kane with the speeds (v, omega): partial velocities e_x and e_z x rho, partial angular velocity
// e_z; gravity is vertical and does no work on them:
//   F_v = m (vdot - omega^2 x_G - omegadot y_G)
//   N   = I_M omegadot - m y_G vdot + m x_G v omega.
// With v = r (qdL + qdR)/2, omega = r (qdR - qdL)/d the wheel torques are
//   tau_L = (r/2) F_v - (r/d) N + I_f qddL,   tau_R = (r/2) F_v + (r/d) N + I_f qddR.
TEST(DynamicsBase, WheelEquationsEqualTextbookDifferentialDrive) {
  const auto& g = model().geometry;
  const auto& in = model().inertia;
  Rng rng(21);
  mpm::DynamicsData data(model());
  double worst = 0, largest_gyro = 0;
  std::vector<Vector3d> configs = {Vector3d(1.3, 0.8, 1.4), Vector3d(1.1, 1.2, 1.1)};
  for (int s = 0; s < 30; ++s) configs.push_back(random_theta(rng));
  for (const Vector3d& th : configs) {
    const Vector5 q = make_q(0.3, -0.2, th);
    const Elements E = elements(model(), BasePose{}, q, Vector5::Zero());  // frame M = world
    double m_tot = 0, I_M = in.I_c + in.I_p;
    Vector3d mr = Vector3d::Zero();
    for (const Point& p : E.points) {
      m_tot += p.m;
      mr += p.m * p.r;
      I_M += p.m * (p.r.x() * p.r.x() + p.r.y() * p.r.y());
    }
    for (int i = 0; i < 3; ++i) I_M += in.m_b * g.b * g.b / 12.0 * std::pow(std::cos(th[i]), 2);
    EXPECT_NEAR(m_tot, in.m_c + in.m_p + 6 * in.m_a + 3 * in.m_b, 1e-14);
    EXPECT_NEAR(m_tot, 11.0, 1e-14);  // 7.5 + 0.8 + 6 * 0.2 + 3 * 0.5
    const double xG = mr.x() / m_tot, yG = mr.y() / m_tot;
    for (int k = 0; k < 20; ++k) {
      Vector5 qd = Vector5::Zero(), qdd = Vector5::Zero();
      qd.head<2>() << rng.uniform(-3, 3), rng.uniform(-3, 3);
      qdd.head<2>() << rng.uniform(-5, 5), rng.uniform(-5, 5);
      const double v = 0.5 * g.r * (qd[0] + qd[1]), om = g.r / g.d * (qd[1] - qd[0]);
      const double vd = 0.5 * g.r * (qdd[0] + qdd[1]), omd = g.r / g.d * (qdd[1] - qdd[0]);
      const double Fv = m_tot * (vd - om * om * xG - omd * yG);
      const double N = I_M * omd - m_tot * yG * vd + m_tot * xG * v * om;
      const double tauL = 0.5 * g.r * Fv - g.r / g.d * N + in.I_f * qdd[0];
      const double tauR = 0.5 * g.r * Fv + g.r / g.d * N + in.I_f * qdd[1];
      const Vector5& tau = mpm::inverse_dynamics(model(), data, q, qd, qdd);
      const double err = std::max(std::abs(tau[0] - tauL), std::abs(tau[1] - tauR));
      worst = std::max(worst, err);
      EXPECT_LT(err, 1e-10) << "th = " << th.transpose() << " qd = " << qd.transpose();
      // The gyroscopic part (qdd = 0) alone: tau_L,R = -(r/2) m x_G omega^2 -/+ (r/d) m x_G v omega.
      mpm::dynamics_terms(model(), data, q, qd);
      const double cL = -0.5 * g.r * m_tot * xG * om * om - g.r / g.d * m_tot * xG * v * om;
      const double cR = -0.5 * g.r * m_tot * xG * om * om + g.r / g.d * m_tot * xG * v * om;
      EXPECT_NEAR(data.coriolis[0], cL, 1e-10);
      EXPECT_NEAR(data.coriolis[1], cR, 1e-10);
      largest_gyro = std::max(largest_gyro, std::abs(cL) + std::abs(cR));
      EXPECT_EQ(data.gravity[0], 0.0);
      EXPECT_EQ(data.gravity[1], 0.0);
    }
  }
  // The gyroscopic terms are far from negligible at these rates (they are what a Christoffel
  // form of M(th) would miss: M does not depend on the wheel angles, so it gives none at thd = 0).
  EXPECT_GT(largest_gyro, 1e-2);
  std::printf("  wheel rows vs textbook: max |error| %.2e N m (largest gyroscopic pair %.3f N m)\n", worst,
              largest_gyro);
}

// ------------------------------------------------------------------------------------------
// General motion: Kane's equations evaluated from the independent model, with accelerations and
// rates of angular momentum from time derivatives of the independent velocities. Along the
// trajectory q(t) = q0 + qd0 t + qdd t^2/2 the base pose is integrated (RK4) from the no-slip
// conditions, starting at a random pose: the result must not depend on it.
BasePose base_at(const mpm::Model& m, const BasePose& b0, const Vector5& qd0, const Vector5& qdd, double t) {
  const auto& g = m.geometry;
  auto f = [&](double tt, const Vector3d& s) {
    const double wl = qd0[0] + qdd[0] * tt, wr = qd0[1] + qdd[1] * tt;
    const double v = 0.5 * g.r * (wl + wr), om = g.r / g.d * (wr - wl);
    return Vector3d(v * std::cos(s[2]), v * std::sin(s[2]), om);
  };
  Vector3d s(b0.x, b0.y, b0.phi);
  const int n = 40;
  const double hh = t / n;
  for (int k = 0; k < n; ++k) {
    const double tk = k * hh;
    const Vector3d k1 = f(tk, s), k2 = f(tk + hh / 2, s + hh / 2 * k1), k3 = f(tk + hh / 2, s + hh / 2 * k2),
                   k4 = f(tk + hh, s + hh * k3);
    s += hh / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return {s[0], s[1], s[2]};
}

Vector5 newton_euler_tau(const mpm::Model& m, const BasePose& b0, const Vector5& q0, const Vector5& qd0,
                         const Vector5& qdd) {
  auto at = [&](double t) {
    return elements(m, base_at(m, b0, qd0, qdd, t), q0 + qd0 * t + 0.5 * qdd * t * t, qd0 + qdd * t);
  };
  const Elements E0 = at(0.0);
  const std::size_t np = E0.points.size(), nb = E0.bodies.size();
  const double h = 1e-4;  // O(h^4) truncation ~1e-11 here; round-off ~1e-12
  // Stack all point velocities and angular momenta into one vector and differentiate in time.
  auto stacked = [&](double t) {
    const Elements E = at(t);
    Eigen::VectorXd x(3 * (np + nb));
    for (std::size_t k = 0; k < np; ++k) x.segment<3>(3 * k) = E.points[k].v;
    for (std::size_t b = 0; b < nb; ++b) x.segment<3>(3 * (np + b)) = E.bodies[b].I * E.bodies[b].w;
    return x;
  };
  const Eigen::VectorXd rates = central_diff(stacked, h);
  Vector5 tau = Vector5::Zero();
  for (int j = 0; j < 5; ++j) {
    const Elements Pj = elements(m, b0, q0, Vector5::Unit(j));  // partial velocities
    for (std::size_t k = 0; k < np; ++k)
      tau[j] += E0.points[k].m * (rates.segment<3>(3 * k) + m.gravity * Vector3d::UnitZ()).dot(Pj.points[k].v);
    for (std::size_t b = 0; b < nb; ++b) tau[j] += rates.segment<3>(3 * (np + b)).dot(Pj.bodies[b].w);
  }
  // Wheels: spin I_f about the axle (the gyroscopic moment of the spinning wheel goes to the floor).
  tau[0] += m.inertia.I_f * qdd[0];
  tau[1] += m.inertia.I_f * qdd[1];
  return tau;
}

TEST(DynamicsBase, InverseDynamicsEqualsIndependentNewtonEuler) {
  Rng rng(22);
  mpm::DynamicsData data(model());
  double worst = 0;
  for (int s = 0; s < 200; ++s) {
    const Vector5 q = make_q(rng.uniform(-10, 10), rng.uniform(-10, 10), random_theta(rng));
    const Vector5 qd = rng.uniformN<5>(-1.5, 1.5);
    const Vector5 qdd = rng.uniformN<5>(-4, 4);
    const BasePose b0{rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-kPi, kPi)};
    const Vector5 ref = newton_euler_tau(model(), b0, q, qd, qdd);
    const Vector5 tau = mpm::inverse_dynamics(model(), data, q, qd, qdd);
    const double e = (tau - ref).cwiseAbs().maxCoeff() / std::max(1.0, ref.cwiseAbs().maxCoeff());
    worst = std::max(worst, e);
    EXPECT_LT(e, 1e-9) << "q = " << q.transpose() << "\nqd = " << qd.transpose() << "\nqdd = " << qdd.transpose()
                       << "\ntau = " << tau.transpose() << "\nref = " << ref.transpose();
    // The same motion started from another base pose gives the same torques.
    if (s % 10 == 0) {
      const BasePose b1{rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-kPi, kPi)};
      EXPECT_LT((newton_euler_tau(model(), b1, q, qd, qdd) - ref).cwiseAbs().maxCoeff(), 1e-9);
    }
  }
  std::printf("  inverse dynamics vs independent Newton-Euler: max error %.2e (N m, relative above 1)\n", worst);
}

// The Delta coordinates are holonomic and the no-slip constraints do not involve them, so their
// rows obey Lagrange's equations of the reduced kinetic energy T = 1/2 qd^T M(th) qd:
//   tau_i = (M qdd)_i + (Mdot qd)_i - 1/2 qd^T dM/dth_i qd + dV/dth_i.
// (The wheel rows do not: M does not depend on the wheel angles, yet the gyroscopic terms exist.)
TEST(DynamicsBase, DeltaRowsObeyLagrangeEquations) {
  Rng rng(23);
  mpm::DynamicsData data(model());
  double worst = 0;
  for (int s = 0; s < 40; ++s) {
    const Vector3d th = random_theta(rng);
    const Vector5 q = make_q(0, 0, th);
    const Vector5 qd = rng.uniformN<5>(-1.5, 1.5), qdd = rng.uniformN<5>(-4, 4);
    const double h = 1e-4;
    Matrix5 dM[3];
    Vector5 dV = Vector5::Zero();
    for (int i = 0; i < 3; ++i) {
      auto Mi = [&](double t) { return independent_mass_matrix(model(), BasePose{}, q + t * Vector5::Unit(2 + i)); };
      dM[i] = central_diff(Mi, h);
      auto Vi = [&](double t) {
        return elements(model(), BasePose{}, q + t * Vector5::Unit(2 + i), Vector5::Zero()).potential(model().gravity);
      };
      dV[2 + i] = (Vi(-2 * h) - Vi(2 * h) + 8 * (Vi(h) - Vi(-h))) / (12 * h);
    }
    const Matrix5 M = independent_mass_matrix(model(), BasePose{}, q);
    const Matrix5 Mdot = dM[0] * qd[2] + dM[1] * qd[3] + dM[2] * qd[4];
    const Vector5& tau = mpm::inverse_dynamics(model(), data, q, qd, qdd);
    for (int i = 0; i < 3; ++i) {
      const double ref = (M * qdd)[2 + i] + (Mdot * qd)[2 + i] - 0.5 * qd.dot(dM[i] * qd) + dV[2 + i];
      const double e = std::abs(tau[2 + i] - ref) / std::max(1.0, std::abs(ref));
      worst = std::max(worst, e);
      EXPECT_LT(e, 1e-8) << "th = " << th.transpose() << " row " << i;
    }
  }
  std::printf("  Delta rows vs Lagrange: max error %.2e\n", worst);
}

}  // namespace
