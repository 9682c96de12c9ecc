#include "mpm/control/simulation.hpp"

#include <algorithm>
#include <cmath>

#include "mpm/io/error.hpp"
#include "mpm/kinematics/redundancy.hpp"

namespace mpm {

const char* to_string(Scenario s) {
  switch (s) {
    case Scenario::line: return "line";
    case Scenario::parabola: return "parabola";
    case Scenario::hold: return "hold";
  }
  return "?";
}

namespace {
constexpr double kSpeed = 0.03;    // base speed along the loci (m/s)
constexpr double kTurnRate = 0.1;  // phi_d = 0.1 t on the parabola-like locus (rad/s)

// P relative to M, in the base frame, at the home configuration.
Vector3 home_offset(const Model& model, const Vector5& q_home) {
  const DeltaFkResult fk = delta_fk(model, q_home.tail<3>());
  if (!fk.ok) throw InputError("q_home", "the Delta cannot be assembled at the home configuration");
  return Vector3(-model.geometry.l_b, 0, model.geometry.h) + fk.platform;
}
}  // namespace

TaskReference scenario_reference(const Model& model, const SimulationOptions& o, double t) {
  const Vector3 d = home_offset(model, o.q_home);
  TaskReference ref;
  Vector3 p, pd, pdd;
  double phi = 0, phid = 0;
  if (o.scenario == Scenario::hold) {
    p = d;
    pd.setZero();
    pdd.setZero();
  } else if (o.scenario == Scenario::line) {
    p = Vector3(kSpeed * t, 0, 0) + d + Vector3(0, 0.004 * t, 0.002 * t);
    pd = Vector3(kSpeed, 0.004, 0.002);
    pdd.setZero();
  } else {
    // The base on an arc of radius R = v/w with the heading along the tangent; P rides along
    // with the Delta fixed (a feasible locus), plus a vertical oscillation of the Delta.
    const double w = kTurnRate, R = kSpeed / w;
    phi = w * t;
    phid = w;
    const double c = std::cos(phi), s = std::sin(phi);
    const Vector3 m(R * s, R * (1 - c), 0), md(R * w * c, R * w * s, 0), mdd(-R * w * w * s, R * w * w * c, 0);
    const Vector3 r(c * d.x() - s * d.y(), s * d.x() + c * d.y(), d.z());
    const Vector3 rd(-w * r.y(), w * r.x(), 0), rdd(-w * w * r.x(), -w * w * r.y(), 0);
    p = m + r + Vector3(0, 0, 0.01 * std::sin(0.5 * t));
    pd = md + rd + Vector3(0, 0, 0.005 * std::cos(0.5 * t));
    pdd = mdd + rdd + Vector3(0, 0, -0.0025 * std::sin(0.5 * t));
  }
  ref.x.head<3>() = p + o.initial_error;
  ref.x[3] = phi;
  ref.xd.head<3>() = pd;
  ref.xd[3] = phid;
  ref.xdd.head<3>() = pdd;
  return ref;
}

namespace {

// State: base (3), q (5), qd (5), x_n (1), x_nd (1).
using State = Eigen::Matrix<double, 15, 1>;

struct Evaluation {
  State dydt;
  Vector5 tau;
  Vector4 pose;
  Vector4 pose_desired;
  double condition_number;
};

struct Stepper {
  const Model& model;
  const SimulationOptions& o;
  Data kin;
  DynamicsData dyn;
  TaskSpaceDynamics ts;

  Evaluation eval(double t, const State& y) {
    const BasePose base{y[0], y[1], y[2]};
    const Vector5 q = y.segment<5>(3), qd = y.segment<5>(8);
    task_space_dynamics(model, kin, dyn, base, q, qd, ts);
    TaskReference ref = scenario_reference(model, o, t);
    const Vector5 qs = Vector5::Constant(o.self_motion_rate) + o.joint_limit_gain * joint_limit_gradient(model, q);
    ref.x[4] = y[14];
    ref.xd[4] = kin.null_space.dot(qs);
    Evaluation ev;
    ev.tau = task_space_control(ts, kin.pose, y[13], ref, o.gains);
    const Vector5 qdd = dyn.M.llt().solve(ev.tau - dyn.coriolis - dyn.gravity - dyn.friction);
    ev.dydt.head<3>() = base_velocity(model, base, qd[0], qd[1]);
    ev.dydt.segment<5>(3) = qd;
    ev.dydt.segment<5>(8) = qdd;
    ev.dydt[13] = kin.null_space.dot(qd);
    ev.dydt[14] = ref.xd[4];
    ev.pose = kin.pose;
    ev.pose_desired = ref.x.head<4>();
    ev.condition_number = kin.condition_number;
    return ev;
  }
};

}  // namespace

SimulationResult simulate(const Model& model, const SimulationOptions& o) {
  if (!(o.duration > 0) || !std::isfinite(o.duration) || o.duration > 3600)
    throw InputError("duration", "must lie in (0, 3600] s");
  if (!(o.dt > 0) || !(o.dt <= 0.1) || !std::isfinite(o.dt)) throw InputError("dt", "must lie in (0, 0.1] s");
  if (!(o.gains.kp > 0) || !std::isfinite(o.gains.kp)) throw InputError("kp", "must be positive and finite");
  if (!(o.gains.kd > 0) || !std::isfinite(o.gains.kd)) throw InputError("kd", "must be positive and finite");
  if (!std::isfinite(o.self_motion_rate)) throw InputError("self-motion", "must be finite");
  if (!std::isfinite(o.joint_limit_gain) || o.joint_limit_gain < 0)
    throw InputError("joint-limit-gain", "must be finite and >= 0");
  if (o.sample_every < 1) throw InputError("sample_every", "must be >= 1");
  // As the tracking simulator: a tiny dt must not run for days.
  if (o.duration / o.dt > 5e7) throw InputError("dt", "gives more than 5e7 steps (duration / dt)");
  if (model.dynamics != DynamicsVariant::coupled)
    throw InputError("dynamics", "the simulator integrates the coupled model only");
  Stepper st{model, o, Data(model), DynamicsData(model), {}};
  State y = State::Zero();
  y.segment<5>(3) = o.q_home;
  const long steps = std::max(1L, std::lround(o.duration / o.dt));  // a duration below dt/2: one step
  const double h = o.duration / steps;
  SimulationResult res;
  for (long k = 0; k <= steps; ++k) {
    const double t = k * h;
    Evaluation e1;
    try {
      e1 = st.eval(t, y);
    } catch (const InputError& err) {
      throw InputError("simulate", "at t = " + std::to_string(t) + " s: " + err.what());
    }
    const double pos_err = (e1.pose_desired.head<3>() - e1.pose.head<3>()).norm();
    const double head_err = std::remainder(e1.pose_desired[3] - e1.pose[3], 2 * M_PI);
    res.max_position_error = std::max(res.max_position_error, pos_err);
    res.max_heading_error = std::max(res.max_heading_error, std::abs(head_err));
    res.max_condition_number = std::max(res.max_condition_number, e1.condition_number);
    const Vector5 qk = y.segment<5>(3);
    res.max_joint_limit_violation = std::max(
        {res.max_joint_limit_violation, (qk - model.limits.q_max).maxCoeff(), (model.limits.q_min - qk).maxCoeff()});
    if (k % o.sample_every == 0 || k == steps) {
      SimulationSample s;
      s.t = t;
      s.base = {y[0], y[1], y[2]};
      s.q = y.segment<5>(3);
      s.qd = y.segment<5>(8);
      s.tau = e1.tau;
      s.pose = e1.pose;
      s.pose_desired = e1.pose_desired;
      s.position_error = pos_err;
      s.heading_error = head_err;
      s.condition_number = e1.condition_number;
      res.samples.push_back(s);
    }
    if (k == steps) {
      res.final_position_error = pos_err;
      res.final_heading_error = head_err;
      res.final_condition_number = e1.condition_number;
      break;
    }
    try {
      const State k1 = e1.dydt;
      const State k2 = st.eval(t + h / 2, y + h / 2 * k1).dydt;
      const State k3 = st.eval(t + h / 2, y + h / 2 * k2).dydt;
      const State k4 = st.eval(t + h, y + h * k3).dydt;
      y += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    } catch (const InputError& err) {
      throw InputError("simulate", "at t = " + std::to_string(t) + " s: " + err.what());
    }
  }
  return res;
}

}  // namespace mpm
