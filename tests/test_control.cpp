// Task-space dynamics and the model-based controller (SPEC.md §4, thesis 5.1 and 5.3).
//
//  * Task-space form: the joint acceleration of forward_dynamics, mapped to the extended task
//    space by xdd_E = J_E qdd + Jdot_E qd (J_E = [J; n^T], ndot by finite differences of the
//    unit null vector along the motion, the base pose moving by the no-slip conditions), must
//    satisfy Hbar xdd_E + Vbar xd_E + Gbar = J_E^{+T} tau.
//  * Controller: with the exact model, tau = J_E^T[Hbar(xdd_d + K_D edot + K_P e) + Vbar xd_E + Gbar]
//    makes every task coordinate obey edd + K_D edot + K_P e = 0. With K_D = 10, K_P = 25 the
//    roots are a double -5, so e(t) = (e0 + (edot0 + 5 e0) t) e^{-5t}; the recorded position
//    error must follow it.
//  * The base obeys the no-slip condition (ydot_m cos phi - xdot_m sin phi = 0), estimated by
//    finite differences of the recorded base poses, i.e. independently of the simulator's ODE.
//  * The thesis's condition-number experiment (hold the pose, drive the self-motion).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <string>

#include "mpm/control/simulation.hpp"
#include "mpm/control/task_space.hpp"
#include "mpm/dynamics/dynamics.hpp"
#include "mpm/io/error.hpp"
#include "mpm/kinematics/base.hpp"
#include "mpm/kinematics/kinematics.hpp"
#include "test_util.hpp"

namespace {

using mpm::Matrix4x5;
using mpm::Matrix5;
using mpm::Vector3;
using mpm::Vector4;
using mpm::Vector5;

const mpm::Model& model() { return mpm::default_model(); }

std::string sci(double v) { return mpm_test::sci(v, 3); }

// ------------------------------------------------------------------------------------------
// Kinematics at a point of a straight joint-space motion q(t) = q + qd t, the base integrated
// exactly for constant wheel rates (an arc).
struct KinAt {
  Matrix4x5 J;
  Vector5 n;
};
KinAt kin_at(const mpm::BasePose& base, const Vector5& q, const Vector5& qd, double t, const Vector5& n_ref) {
  const mpm::BasePose b = mpm::integrate_base(model(), base, qd[0], qd[1], t);
  const Vector5 qt = q + qd * t;
  mpm::Data d(model());
  EXPECT_EQ(mpm::kinematic_analysis(model(), d, b, qt), mpm::FkFailure::none);
  KinAt k{d.J, d.null_space};
  if (k.n.dot(n_ref) < 0) k.n = -k.n;  // a continuous branch of the unit null vector
  return k;
}

TEST(TaskSpaceDynamics, ForwardDynamicsSatisfiesTaskSpaceEquation) {
  mpm_test::Rng rng(7);
  const mpm::Model& m = model();
  int checked = 0;
  double worst = 0, worst_jdot = 0, worst_inv = 0;
  for (int c = 0; c < 200 && checked < 60; ++c) {
    Vector5 q, qd, tau;
    q << rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(0.8, 1.5), rng.uniform(0.8, 1.5), rng.uniform(0.8, 1.5);
    qd = rng.uniformN<5>(-1.5, 1.5);
    tau = rng.uniformN<5>(-3, 3);
    const mpm::BasePose base{rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-3, 3)};
    mpm::Data kin(m);
    if (mpm::kinematic_analysis(m, kin, base, q) != mpm::FkFailure::none) continue;
    if (!(kin.condition_number < 1e3)) continue;
    ++checked;

    mpm::DynamicsData dyn(m);
    mpm::TaskSpaceDynamics ts;
    mpm::task_space_dynamics(m, kin, dyn, base, q, qd, ts);

    // J_E = [J; n^T] and its inverse [J^+, n], J^+ = J^T (J J^T)^{-1}.
    Matrix5 JE;
    JE.topRows<4>() = kin.J;
    JE.row(4) = kin.null_space.transpose();
    EXPECT_LE((ts.JE - JE).norm(), 1e-14 * JE.norm());
    EXPECT_LE((kin.J * kin.null_space).norm(), 1e-12 * kin.J.norm());
    EXPECT_NEAR(kin.null_space.norm(), 1.0, 1e-14);
    const Eigen::Matrix<double, 5, 4> Jpinv = kin.J.transpose() * (kin.J * kin.J.transpose()).inverse();
    EXPECT_LE((ts.JE_inv.leftCols<4>() - Jpinv).norm(), 1e-10 * Jpinv.norm());
    EXPECT_LE((ts.JE_inv.col(4) - kin.null_space).norm(), 1e-14);
    const double inv_err = (ts.JE * ts.JE_inv - Matrix5::Identity()).norm();
    worst_inv = std::max(worst_inv, inv_err);
    EXPECT_LE(inv_err, 1e-10 * kin.condition_number) << "J_E J_E^+ = I";
    EXPECT_LE((ts.JE_inv * ts.JE - Matrix5::Identity()).norm(), 1e-10 * kin.condition_number);
    EXPECT_LE((ts.xd_E - JE * qd).norm(), 1e-13 * (1 + (JE * qd).norm()));

    // Hbar symmetric positive definite, and equal to J_E^{+T} M J_E^+.
    EXPECT_LE((ts.H_bar - ts.H_bar.transpose()).norm(), 1e-12 * ts.H_bar.norm());
    const Eigen::SelfAdjointEigenSolver<Matrix5> es(0.5 * (ts.H_bar + ts.H_bar.transpose()));
    EXPECT_GT(es.eigenvalues().minCoeff(), 0) << es.eigenvalues().transpose();
    mpm::DynamicsData dyn2(m);
    mpm::mass_matrix(m, dyn2, q);
    const Matrix5 Hbar_ref = ts.JE_inv.transpose() * dyn2.M * ts.JE_inv;
    EXPECT_LE((ts.H_bar - Hbar_ref).norm(), 1e-12 * Hbar_ref.norm());

    // Forward dynamics, then the task-space acceleration.
    mpm::DynamicsData fd(m);
    const Vector5 qdd = mpm::forward_dynamics(m, fd, q, qd, tau);
    const double phidot = m.geometry.r / m.geometry.d * (qd[1] - qd[0]);
    mpm::jacobian_derivatives(m, kin, base, q);
    const Matrix4x5 Jdot = mpm::jacobian_time_derivative(kin, qd, phidot);
    const double h = 1e-4;
    const Vector5 n0 = kin.null_space;
    const Vector5 ndot = mpm_test::central_diff([&](double t) -> Vector5 { return kin_at(base, q, qd, t, n0).n; }, h);
    const Matrix4x5 Jdot_fd =
        mpm_test::central_diff([&](double t) -> Matrix4x5 { return kin_at(base, q, qd, t, n0).J; }, h);
    const double jd_err = (Jdot - Jdot_fd).norm() / std::max(1.0, Jdot.norm());
    worst_jdot = std::max(worst_jdot, jd_err);
    EXPECT_LT(jd_err, 1e-7) << "jacobian_time_derivative against finite differences";
    // A unit vector: ndot is orthogonal to n.
    EXPECT_LT(std::abs(ndot.dot(n0)), 1e-8);

    Vector5 xdd_E;
    xdd_E.head<4>() = kin.J * qdd + Jdot * qd;
    xdd_E[4] = n0.dot(qdd) + ndot.dot(qd);
    const Vector5 lhs_h = ts.H_bar * xdd_E;
    const Vector5 lhs = lhs_h + ts.V_bar_xd + ts.G_bar;
    const Vector5 rhs = ts.JE_inv.transpose() * tau;
    const double scale = std::max({rhs.norm(), lhs_h.norm(), ts.V_bar_xd.norm(), ts.G_bar.norm()});
    const double err = (lhs - rhs).norm() / scale;
    worst = std::max(worst, err);
    EXPECT_LT(err, 1e-9) << "case " << c;
  }
  EXPECT_GE(checked, 40);
  ::testing::Test::RecordProperty("cases", checked);
  ::testing::Test::RecordProperty("worst_task_space_relative_residual", sci(worst));
  ::testing::Test::RecordProperty("worst_jdot_relative_error", sci(worst_jdot));
  ::testing::Test::RecordProperty("worst_JE_JEinv_minus_I", sci(worst_inv));
}

// With the exact model the control law decouples the task: the closed-loop task acceleration is
// xdd_d + K_D edot + K_P e exactly, whatever the state.
TEST(TaskSpaceControl, ClosedLoopTaskAccelerationIsTheCommand) {
  mpm_test::Rng rng(8);
  const mpm::Model& m = model();
  int checked = 0;
  for (int c = 0; c < 100 && checked < 30; ++c) {
    Vector5 q, qd;
    q << rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(0.9, 1.4), rng.uniform(0.9, 1.4), rng.uniform(0.9, 1.4);
    qd = rng.uniformN<5>(-1, 1);
    const mpm::BasePose base{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-3, 3)};
    mpm::Data kin(m);
    if (mpm::kinematic_analysis(m, kin, base, q) != mpm::FkFailure::none) continue;
    if (!(kin.condition_number < 1e3)) continue;
    ++checked;
    mpm::DynamicsData dyn(m);
    mpm::TaskSpaceDynamics ts;
    mpm::task_space_dynamics(m, kin, dyn, base, q, qd, ts);
    mpm::TaskReference ref;
    ref.x.head<4>() = kin.pose + Eigen::Vector4d(rng.uniform(-0.01, 0.01), rng.uniform(-0.01, 0.01),
                                                 rng.uniform(-0.01, 0.01), rng.uniform(-0.1, 0.1));
    const double x_n = rng.uniform(-1, 1);
    ref.x[4] = x_n + rng.uniform(-0.01, 0.01);
    ref.xd = rng.uniformN<5>(-0.1, 0.1);
    ref.xdd = rng.uniformN<5>(-0.1, 0.1);
    const mpm::ControllerGains gains;  // thesis: kp 25, kd 10
    EXPECT_EQ(gains.kp, 25);
    EXPECT_EQ(gains.kd, 10);
    const Vector5 tau = mpm::task_space_control(ts, kin.pose, x_n, ref, gains);
    // Closed loop: joint acceleration, then task acceleration.
    mpm::DynamicsData fd(m);
    const Vector5 qdd = mpm::forward_dynamics(m, fd, q, qd, tau);
    mpm::jacobian_derivatives(m, kin, base, q);
    const double phidot = m.geometry.r / m.geometry.d * (qd[1] - qd[0]);
    const Vector5 ndot = -ts.JE_inv.leftCols<4>() * (mpm::jacobian_time_derivative(kin, qd, phidot) * kin.null_space);
    Vector5 xdd;
    xdd.head<4>() = kin.J * qdd + mpm::jacobian_time_derivative(kin, qd, phidot) * qd;
    xdd[4] = kin.null_space.dot(qdd) + ndot.dot(qd);
    Vector5 e;
    e.head<4>() = ref.x.head<4>() - kin.pose;
    e[4] = ref.x[4] - x_n;
    const Vector5 edot = ref.xd - ts.JE * qd;
    const Vector5 cmd = ref.xdd + 10 * edot + 25 * e;
    EXPECT_LE((xdd - cmd).norm(), 1e-9 * (1 + cmd.norm())) << "case " << c;
  }
  EXPECT_GE(checked, 20);
}

// ------------------------------------------------------------------------------------------
// Simulations (each ~0.1-0.3 s), run once and shared by the tests below.
mpm::SimulationOptions options(mpm::Scenario s) {
  mpm::SimulationOptions o;
  o.scenario = s;
  o.sample_every = 1;  // every RK4 step (1 ms), for the finite differences below
  return o;
}
const mpm::SimulationResult& run(const std::string& key, const mpm::SimulationOptions& o) {
  static std::map<std::string, mpm::SimulationResult> cache;
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, mpm::simulate(model(), o)).first;
  return it->second;
}
const mpm::SimulationResult& line() { return run("line", options(mpm::Scenario::line)); }
const mpm::SimulationResult& parabola() { return run("parabola", options(mpm::Scenario::parabola)); }
mpm::SimulationOptions hold_options(double rate) {
  mpm::SimulationOptions o = options(mpm::Scenario::hold);
  o.self_motion_rate = rate;
  o.joint_limit_gain = 0;
  return o;
}

// e(t) = (e0 + (edot0 + 5 e0) t) e^{-5t}: the solution of edd + 10 edot + 25 e = 0.
double critically_damped(double e0, double edot0, double t) { return (e0 + (edot0 + 5 * e0) * t) * std::exp(-5 * t); }

void check_error_dynamics(const mpm::SimulationResult& r, const mpm::SimulationOptions& o, const char* name) {
  ASSERT_FALSE(r.samples.empty());
  EXPECT_EQ(r.samples.front().t, 0);
  // The robot starts at rest, so edot(0) = xd_d(0); e(0) = initial_error (position), 0 (heading).
  const mpm::TaskReference ref0 = mpm::scenario_reference(model(), o, 0);
  const Vector3 e0 = o.initial_error;
  const Vector3 ed0 = ref0.xd.head<3>();
  const double eh0 = 0, ehd0 = ref0.xd[3];
  const mpm::SimulationSample& s0 = r.samples.front();
  EXPECT_LE((s0.pose_desired.head<3>() - s0.pose.head<3>() - e0).norm(), 1e-15);
  EXPECT_EQ(s0.qd, Vector5::Zero());
  double worst = 0, worst_12 = 0;
  for (const mpm::SimulationSample& s : r.samples) {
    if (s.t > 3.0) break;
    const Vector3 e = s.pose_desired.head<3>() - s.pose.head<3>();
    Vector3 ref;
    for (int i = 0; i < 3; ++i) ref[i] = critically_damped(e0[i], ed0[i], s.t);
    const double dev = (e - ref).cwiseAbs().maxCoeff();
    const double dev_h = std::abs(s.heading_error - critically_damped(eh0, ehd0, s.t));
    worst = std::max({worst, dev, dev_h});
    EXPECT_NEAR(s.position_error, e.norm(), 1e-15);
    if (std::abs(s.t - 1.0) < 1e-9 || std::abs(s.t - 2.0) < 1e-9) {
      worst_12 = std::max({worst_12, dev, dev_h});
      EXPECT_LT(dev, 1e-6) << name << " t = " << s.t << ": e = " << e.transpose() << ", analytic " << ref.transpose();
      EXPECT_LT(dev_h, 1e-6) << name << " heading at t = " << s.t;
    }
  }
  EXPECT_LT(worst, 1e-6) << name;
  ::testing::Test::RecordProperty(std::string(name) + "_max_deviation_from_analytic_0_3s", sci(worst));
  ::testing::Test::RecordProperty(std::string(name) + "_deviation_at_1s_2s", sci(worst_12));
}

TEST(Simulation, LineErrorFollowsCriticallyDampedResponse) {
  check_error_dynamics(line(), options(mpm::Scenario::line), "line");
}

TEST(Simulation, ParabolaErrorFollowsCriticallyDampedResponse) {
  check_error_dynamics(parabola(), options(mpm::Scenario::parabola), "parabola");
}

void check_final(const mpm::SimulationResult& r, const mpm::SimulationOptions& o, const char* name) {
  ASSERT_FALSE(r.samples.empty());
  const mpm::SimulationSample& last = r.samples.back();
  EXPECT_NEAR(last.t, 10.0, 1e-9) << name;
  EXPECT_LT(r.final_position_error, 1e-4) << name;
  EXPECT_LT(std::abs(r.final_heading_error), 1e-4) << name;
  EXPECT_EQ(r.final_position_error, last.position_error);
  EXPECT_EQ(r.final_heading_error, last.heading_error);
  // The largest position error is that of the analytic response (it first grows: the desired
  // point moves away at t = 0 while the robot is at rest).
  const Vector3 e0 = o.initial_error, ed0 = mpm::scenario_reference(model(), o, 0).xd.head<3>();
  double analytic_max = 0;
  for (int k = 0; k <= 3000; ++k) {
    const double t = k * 1e-3;
    Vector3 e;
    for (int i = 0; i < 3; ++i) e[i] = critically_damped(e0[i], ed0[i], t);
    analytic_max = std::max(analytic_max, e.norm());
  }
  EXPECT_NEAR(r.max_position_error, analytic_max, 1e-6) << name;
  EXPECT_GE(r.max_position_error, e0.norm());
  double max_pe = 0, max_he = 0, max_cn = 0;
  for (const auto& s : r.samples) {
    max_pe = std::max(max_pe, s.position_error);
    max_he = std::max(max_he, std::abs(s.heading_error));
    max_cn = std::max(max_cn, s.condition_number);
    EXPECT_TRUE(s.q.allFinite() && s.qd.allFinite() && s.tau.allFinite());
    for (int j = 2; j < 5; ++j) {
      EXPECT_GE(s.q[j], model().limits.q_min[j]) << name << " t = " << s.t;
      EXPECT_LE(s.q[j], model().limits.q_max[j]) << name << " t = " << s.t;
    }
  }
  EXPECT_LE(max_pe, r.max_position_error);
  EXPECT_LE(max_he, r.max_heading_error);
  EXPECT_LE(max_cn, r.max_condition_number);
  ::testing::Test::RecordProperty(std::string(name) + "_final_position_error", sci(r.final_position_error));
  ::testing::Test::RecordProperty(std::string(name) + "_final_heading_error", sci(r.final_heading_error));
}

TEST(Simulation, LineConvergesAfterTenSeconds) { check_final(line(), options(mpm::Scenario::line), "line"); }
TEST(Simulation, ParabolaConvergesAfterTenSeconds) {
  check_final(parabola(), options(mpm::Scenario::parabola), "parabola");
}

// The base pose is integrated from the wheel rates: it must move, and only along its heading.
// Velocities by the five-point central difference of the recorded base poses (1 ms apart).
void check_nonholonomic(const mpm::SimulationResult& r, double min_travel, const char* name) {
  ASSERT_GE(r.samples.size(), 5u);
  double worst_lateral = 0, worst_forward = 0, max_speed = 0, travel = 0;
  for (size_t k = 2; k + 2 < r.samples.size(); ++k) {
    const auto& S = r.samples;
    const double h = S[k + 1].t - S[k].t;
    auto d5 = [&](auto get) {
      return (get(S[k - 2]) - 8 * get(S[k - 1]) + 8 * get(S[k + 1]) - get(S[k + 2])) / (12 * h);
    };
    const double xd = d5([](const mpm::SimulationSample& s) { return s.base.x; });
    const double yd = d5([](const mpm::SimulationSample& s) { return s.base.y; });
    const double phi = S[k].base.phi;
    const double lateral = yd * std::cos(phi) - xd * std::sin(phi);
    const double forward = xd * std::cos(phi) + yd * std::sin(phi);
    // The recorded wheel rates give the forward speed r/2 (qdL + qdR).
    const double v = 0.5 * model().geometry.r * (S[k].qd[0] + S[k].qd[1]);
    worst_lateral = std::max(worst_lateral, std::abs(lateral));
    worst_forward = std::max(worst_forward, std::abs(forward - v));
    max_speed = std::max(max_speed, std::abs(v));
    travel += std::hypot(S[k + 1].base.x - S[k].base.x, S[k + 1].base.y - S[k].base.y);
  }
  EXPECT_GT(travel, min_travel) << name;
  EXPECT_LT(worst_lateral, 1e-8 * max_speed) << name;
  EXPECT_LT(worst_forward, 1e-8 * max_speed) << name;
  ::testing::Test::RecordProperty(std::string(name) + "_base_travel_m", sci(travel));
  ::testing::Test::RecordProperty(std::string(name) + "_max_base_speed", sci(max_speed));
  ::testing::Test::RecordProperty(std::string(name) + "_worst_lateral_speed", sci(worst_lateral));
  ::testing::Test::RecordProperty(std::string(name) + "_worst_forward_speed_vs_wheels", sci(worst_forward));
}

TEST(Simulation, LineBaseMovesAlongItsHeadingOnly) {
  check_nonholonomic(line(), 0.2, "line");  // the locus travels 0.3 m in 10 s
  // Straight line: the heading stays ~0.
  for (const auto& s : line().samples) EXPECT_LT(std::abs(s.base.phi), 1e-3);
}

TEST(Simulation, ParabolaBaseMovesAlongItsHeadingOnly) {
  check_nonholonomic(parabola(), 0.2, "parabola");
  // phi_d = 0.1 t: the base has turned by ~1 rad at the end.
  EXPECT_NEAR(parabola().samples.back().base.phi, 1.0, 1e-3);
}

// xd and xdd of the reference are the time derivatives of x.
TEST(Simulation, ScenarioReferenceDerivativesAreConsistent) {
  for (mpm::Scenario sc : {mpm::Scenario::line, mpm::Scenario::parabola, mpm::Scenario::hold}) {
    const mpm::SimulationOptions o = options(sc);
    for (double t : {0.3, 1.0, 2.7, 5.0, 9.5}) {
      const double h = 1e-3;
      const Vector5 x_fd = mpm_test::central_diff(
          [&](double dt) -> Vector5 { return mpm::scenario_reference(model(), o, t + dt).x; }, h);
      const Vector5 xd_fd = mpm_test::central_diff(
          [&](double dt) -> Vector5 { return mpm::scenario_reference(model(), o, t + dt).xd; }, h);
      const mpm::TaskReference ref = mpm::scenario_reference(model(), o, t);
      EXPECT_LE((ref.xd - x_fd).cwiseAbs().maxCoeff(), 1e-10) << "scenario " << int(sc) << " t = " << t;
      EXPECT_LE((ref.xdd - xd_fd).cwiseAbs().maxCoeff(), 1e-10) << "scenario " << int(sc) << " t = " << t;
      EXPECT_EQ(ref.x[4], 0);
      EXPECT_EQ(ref.xd[4], 0);
    }
    // At t = 0 the desired pose is the home pose plus the initial error.
    mpm::Data d(model());
    ASSERT_EQ(mpm::forward_kinematics(model(), d, mpm::BasePose{}, o.q_home), mpm::FkFailure::none);
    const mpm::TaskReference r0 = mpm::scenario_reference(model(), o, 0);
    EXPECT_LE((r0.x.head<3>() - d.pose.head<3>() - o.initial_error).norm(), 1e-15);
    EXPECT_EQ(r0.x[3], 0);
  }
  // Line: straight, phi_d = 0; parabola: phi_d = 0.1 t.
  EXPECT_EQ(mpm::scenario_reference(model(), options(mpm::Scenario::line), 4.0).x[3], 0);
  EXPECT_NEAR(mpm::scenario_reference(model(), options(mpm::Scenario::parabola), 4.0).x[3], 0.4, 1e-15);
  EXPECT_EQ(mpm::scenario_reference(model(), options(mpm::Scenario::hold), 4.0).xd, Vector5::Zero());
}

// Thesis Fig. 5.6/5.7: hold the pose and drive the self-motion with qdot_s = 0.001 or 0.0001.
TEST(Simulation, ConditionNumberExperimentSelfMotion) {
  const mpm::SimulationResult& fast = run("hold-1e-3", hold_options(1e-3));
  const mpm::SimulationResult& slow = run("hold-1e-4", hold_options(1e-4));
  const mpm::SimulationResult& none = run("hold-0", hold_options(0));
  auto base_motion = [](const mpm::SimulationResult& r) {
    // Distance rolled plus the heading change, measured over the second half (after the
    // initial error has decayed, so only the self-motion moves the base).
    double travel = 0, turn = 0;
    for (size_t k = 1; k < r.samples.size(); ++k) {
      if (r.samples[k - 1].t < 5.0) continue;
      travel +=
          std::hypot(r.samples[k].base.x - r.samples[k - 1].base.x, r.samples[k].base.y - r.samples[k - 1].base.y);
      turn += std::abs(r.samples[k].base.phi - r.samples[k - 1].base.phi);
    }
    return travel + 0.5 * model().geometry.d * turn;
  };
  for (const mpm::SimulationResult* r : {&fast, &slow, &none}) {
    EXPECT_LT(r->final_position_error, 1e-4);
    EXPECT_LT(std::abs(r->final_heading_error), 1e-4);
    // The end-effector stays at the held pose.
    const auto& last = r->samples.back();
    EXPECT_LT((last.pose_desired - last.pose).head<3>().norm(), 1e-4);
  }
  const double m_fast = base_motion(fast), m_slow = base_motion(slow), m_none = base_motion(none);
  EXPECT_GT(m_fast, m_slow) << "the base rolls further with the larger self-motion rate";
  EXPECT_GT(m_slow, m_none);
  EXPECT_GT(m_fast, 5 * m_none + 1e-6);
  // Once the initial error has decayed only the self-motion moves the base, and for a rate this
  // small the motion is linear in it: ten times the rate rolls the base ten times as far.
  EXPECT_NEAR(m_fast / m_slow, 10, 1);
  ::testing::Test::RecordProperty("base_motion_rate_1e-3", sci(m_fast));
  ::testing::Test::RecordProperty("base_motion_rate_1e-4", sci(m_slow));
  ::testing::Test::RecordProperty("base_motion_rate_0", sci(m_none));
  ::testing::Test::RecordProperty("max_condition_number_rate_1e-3", sci(fast.max_condition_number));
  ::testing::Test::RecordProperty("max_condition_number_rate_1e-4", sci(slow.max_condition_number));
  ::testing::Test::RecordProperty("final_condition_number_rate_1e-3", sci(fast.final_condition_number));
  ::testing::Test::RecordProperty("final_condition_number_rate_1e-4", sci(slow.final_condition_number));
  EXPECT_TRUE(std::isfinite(fast.max_condition_number) && fast.max_condition_number >= 1);
  EXPECT_TRUE(std::isfinite(slow.max_condition_number) && slow.max_condition_number >= 1);
}

void expect_bad_option(const mpm::SimulationOptions& o, const std::string& name) {
  try {
    (void)mpm::simulate(model(), o);
    ADD_FAILURE() << "no InputError for " << name;
  } catch (const mpm::InputError& e) {
    EXPECT_NE(e.input().find(name), std::string::npos) << e.what();
  }
}

TEST(Simulation, BadOptionsThrowInputError) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  mpm::SimulationOptions o;
  o.duration = -1;
  expect_bad_option(o, "duration");
  o = {};
  o.duration = nan;
  expect_bad_option(o, "duration");
  o = {};
  o.gains.kp = nan;
  expect_bad_option(o, "kp");
  o = {};
  o.gains.kd = -1;
  expect_bad_option(o, "kd");
  o = {};
  o.dt = 0;
  expect_bad_option(o, "dt");
  o = {};
  o.dt = nan;
  expect_bad_option(o, "dt");
  o = {};
  o.self_motion_rate = std::numeric_limits<double>::infinity();
  expect_bad_option(o, "self-motion");
  mpm::Model thesis = model();
  thesis.dynamics = mpm::DynamicsVariant::thesis;
  EXPECT_THROW((void)mpm::simulate(thesis, mpm::SimulationOptions{}), mpm::InputError);
}

}  // namespace
