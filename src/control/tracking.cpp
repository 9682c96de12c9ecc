#include "mpm/control/tracking.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include "mpm/dynamics/dynamics.hpp"
#include "mpm/io/error.hpp"
#include "mpm/io/json.hpp"
#include "mpm/io/plan_json.hpp"
#include "mpm/kinematics/base.hpp"
#include "mpm/kinematics/kinematics.hpp"
#include "mpm/planning/transcription.hpp"

namespace mpm {

namespace {

using planning::Discretisation;
using planning::Knot;
using planning::PlanResult;

const char* const kJoint[5] = {"thL", "thR", "th1", "th2", "th3"};

Discretisation discretisation_of(const PlanResult& plan, const std::string& source) {
  const auto d = planning::discretisation_from_string(plan.discretisation);
  if (!d)
    throw InputError(source + ": discretisation",
                     plan.discretisation.empty() ? std::string("missing (needed to interpolate between the knots)")
                                                 : "unknown '" + plan.discretisation +
                                                       "' (piecewise_linear, piecewise_constant or adams_bashforth)");
  return *d;
}

// The desired motion on interval k: the discretisation's interpolation of (q, qd, qdd) and the
// base integrated from the wheel rates of that interpolation, exactly as planning::sample_plan.
struct Interval {
  Discretisation disc;
  const Knot* a = nullptr;
  const Knot* b = nullptr;
  Eigen::Vector2d qd0, qdd0, qddd;  // wheel-rate polynomial from the knot

  Interval(Discretisation d, const Knot& ka, const Knot& kb) : disc(d), a(&ka), b(&kb) {
    const planning::IntervalState s0 = planning::interval_state(d, ka, kb, 0.0);
    qd0 = s0.qd.head<2>();
    qdd0 = s0.qdd.head<2>();
    qddd = s0.qddd.head<2>();
  }

  PlanState at(const Model& model, double s) const {
    const planning::IntervalState st = planning::interval_state(disc, *a, *b, s);
    return {st.q, st.qd, st.qdd, integrate_base_polynomial(model, a->base, qd0, qdd0, qddd, s * a->h)};
  }
};

// After the plan: the final knot held at rest.
PlanState held(const Knot& last) { return {last.q, Vector5::Zero(), Vector5::Zero(), last.base}; }

template <int N>
void require_finite(const Eigen::Matrix<double, N, 1>& v, const std::string& field) {
  for (int i = 0; i < N; ++i)
    if (!std::isfinite(v[i])) throw InputError(field + "[" + std::to_string(i) + "]", "not a finite number");
}

}  // namespace

Vector5 torque_tolerance(const Model& robot) {
  // The planner's "active" band (planner.cpp): 1e-4 max(1, |bound|).
  return 1e-4 * robot.limits.tau_max.cwiseAbs().cwiseMax(robot.limits.tau_min.cwiseAbs()).cwiseMax(1.0);
}

PlanState plan_state(const Model& plan_model, const PlanResult& plan, double t) {
  if (plan.knots.size() < 2) throw InputError("plan", "has fewer than two knots");
  const Discretisation d = discretisation_of(plan, "plan");
  size_t k = 0;
  while (k + 2 < plan.knots.size() && t >= plan.knots[k + 1].t) ++k;
  const Knot& a = plan.knots[k];
  const double s = a.h > 0 ? std::clamp((t - a.t) / a.h, 0.0, 1.0) : 0.0;
  return Interval(d, a, plan.knots[k + 1]).at(plan_model, s);
}

void validate_plan_for_tracking(const Model& plan_model, const PlanResult& plan, const std::string& source) {
  const auto& K = plan.knots;
  if (K.size() < 2)
    throw InputError(source + ": knots", "has " + std::to_string(K.size()) +
                                             " knots; a trajectory needs at least two (status '" + plan.status + "')");
  const Discretisation d = discretisation_of(plan, source);
  for (size_t k = 0; k < K.size(); ++k) {
    const std::string p = source + ": knots[" + std::to_string(k) + "]";
    if (!std::isfinite(K[k].t)) throw InputError(p + ".t", "not a finite number");
    if (!std::isfinite(K[k].h)) throw InputError(p + ".h", "not a finite number");
    require_finite(K[k].q, p + ".q");
    require_finite(K[k].qd, p + ".qd");
    require_finite(K[k].qdd, p + ".qdd");
    require_finite(K[k].tau, p + ".tau");
    require_finite(Vector3(K[k].base.x, K[k].base.y, K[k].base.phi), p + ".base");
  }
  if (K[0].t != 0) throw InputError(source + ": knots[0].t", "must be 0, got " + std::to_string(K[0].t));
  for (size_t k = 0; k + 1 < K.size(); ++k) {
    const std::string p = source + ": knots[" + std::to_string(k) + "].h";
    if (!(K[k].h > 0)) throw InputError(p, "must be > 0 before the last knot, got " + std::to_string(K[k].h));
    const double gap = K[k + 1].t - K[k].t;
    if (std::abs(gap - K[k].h) > 1e-9 * std::max(1.0, K[k + 1].t))
      throw InputError(p,
                       "is " + std::to_string(K[k].h) + " s but the next knot is " + std::to_string(gap) + " s later");
  }
  // The interpolation must join the knots, or the desired motion would jump.
  for (size_t k = 0; k + 1 < K.size(); ++k) {
    const planning::IntervalState end = planning::interval_state(d, K[k], K[k + 1], 1.0);
    const double dq = (end.q - K[k + 1].q).cwiseAbs().maxCoeff();
    const double dqd = (end.qd - K[k + 1].qd).cwiseAbs().maxCoeff();
    const double tol = 1e-7 * (1 + K[k + 1].q.cwiseAbs().maxCoeff() + K[k + 1].qd.cwiseAbs().maxCoeff());
    if (dq > tol || dqd > tol)
      throw InputError(source + ": knots[" + std::to_string(k + 1) + "]",
                       "q, qd do not follow from knots[" + std::to_string(k) + "] by the " + plan.discretisation +
                           " interpolation (off by " + std::to_string(std::max(dq, dqd)) + ")");
  }
  // The planned torques must be the planning robot's inverse dynamics at the knots.
  DynamicsData dyn(plan_model);
  for (size_t k = 0; k < K.size(); ++k) {
    Vector5 tau;
    try {
      tau = inverse_dynamics(plan_model, dyn, K[k].q, K[k].qd, K[k].qdd);
    } catch (const InputError& e) {
      throw InputError(source + ": knots[" + std::to_string(k) + "].q", e.what());
    }
    const double diff = (tau - K[k].tau).cwiseAbs().maxCoeff();
    if (!(diff <= 1e-6 * (1 + K[k].tau.cwiseAbs().maxCoeff())))
      throw InputError(source + ": knots[" + std::to_string(k) + "].tau",
                       "differs by " + std::to_string(diff) +
                           " N m from the inverse dynamics of the planning robot: the plan was made with another "
                           "robot (give it as the planning robot, --plan-robot FILE)");
  }
}

namespace {

// State: base pose (3), q (5), qd (5).
using State = Eigen::Matrix<double, 13, 1>;

struct Closed {
  const Model& plan_model;
  const Model& robot;
  double kp, kd;
  DynamicsData ctrl, plant;

  // Computed torque with the planning robot's model: tau = ID(q, qd, qdd_d + kd edot + kp e).
  Vector5 torque(const PlanState& d, const Vector5& q, const Vector5& qd) {
    const Vector5 v = d.qdd + kd * (d.qd - qd) + kp * (d.q - q);
    return inverse_dynamics(plan_model, ctrl, q, qd, v);
  }

  State derivative(const PlanState& d, const State& y, Vector5* tau_out = nullptr) {
    const BasePose base{y[0], y[1], y[2]};
    const Vector5 q = y.segment<5>(3), qd = y.segment<5>(8);
    const Vector5 tau = torque(d, q, qd);
    if (tau_out) *tau_out = tau;
    State dydt;
    dydt.head<3>() = base_velocity(robot, base, qd[0], qd[1]);
    dydt.segment<5>(3) = qd;
    dydt.segment<5>(8) = forward_dynamics(robot, plant, q, qd, tau);
    return dydt;
  }
};

struct Accumulator {
  const Model& plan_model;
  const Model& robot;
  TrackingResult& r;
  Data kin_plan, kin_robot;
  DynamicsData ff;
  double prev_t = 0;
  Vector5 prev_e2 = Vector5::Zero();
  double prev_p2 = 0;
  bool first = true;

  // Records the errors and torques at one step point; returns the sample (pose, ...).
  TrackingSample measure(double t, const PlanState& d, const State& y, const Vector5& tau) {
    TrackingSample s;
    s.t = t;
    s.q_desired = d.q;
    s.qd_desired = d.qd;
    s.base_desired = d.base;
    s.q = y.segment<5>(3);
    s.qd = y.segment<5>(8);
    s.base = {y[0], y[1], y[2]};
    s.tau = tau;
    s.tau_feedforward = inverse_dynamics(plan_model, ff, d.q, d.qd, d.qdd);
    if (forward_kinematics(plan_model, kin_plan, d.base, d.q) != FkFailure::none)
      throw InputError("plan", "the planning robot cannot be assembled at the planned q");
    s.pose_desired = kin_plan.pose;
    if (forward_kinematics(robot, kin_robot, s.base, s.q) != FkFailure::none)
      throw InputError("robot", "the Delta cannot be assembled (outside the workspace)");
    s.pose = kin_robot.pose;
    s.position_error = (s.pose_desired.head<3>() - s.pose.head<3>()).norm();
    s.heading_error = std::remainder(s.pose_desired[3] - s.pose[3], 2 * M_PI);

    const Vector5 e = s.q_desired - s.q;
    r.joint_error_max = r.joint_error_max.cwiseMax(e.cwiseAbs());
    r.max_position_error = std::max(r.max_position_error, s.position_error);
    r.max_heading_error = std::max(r.max_heading_error, std::abs(s.heading_error));
    r.max_abs_tau = r.max_abs_tau.cwiseMax(tau.cwiseAbs());
    const Vector5 excess = (tau - robot.limits.tau_max).cwiseMax(robot.limits.tau_min - tau).cwiseMax(0.0);
    r.max_torque_excess = r.max_torque_excess.cwiseMax(excess);
    r.max_feedback_torque = r.max_feedback_torque.cwiseMax((tau - s.tau_feedforward).cwiseAbs());
    r.max_joint_limit_violation = std::max(
        {r.max_joint_limit_violation, (s.q - robot.limits.q_max).maxCoeff(), (robot.limits.q_min - s.q).maxCoeff()});
    // Time-weighted RMS by the trapezoidal rule over the (non-uniform) step points.
    const Vector5 e2 = e.cwiseAbs2();
    const double p2 = s.position_error * s.position_error;
    if (!first) {
      const double h = t - prev_t;
      r.joint_error_rms += 0.5 * h * (e2 + prev_e2);
      r.rms_position_error += 0.5 * h * (p2 + prev_p2);
    }
    first = false;
    prev_t = t;
    prev_e2 = e2;
    prev_p2 = p2;
    r.final_joint_error = e;
    r.final_joint_rate_error = s.qd_desired - s.qd;
    r.final_position_error = s.position_error;
    r.final_heading_error = s.heading_error;
    return s;
  }
};

}  // namespace

TrackingResult track_plan(const Model& plan_model, const Model& robot, const PlanResult& plan,
                          const TrackingOptions& o) {
  if (!(o.dt > 0) || !(o.dt <= 0.1) || !std::isfinite(o.dt)) throw InputError("dt", "must lie in (0, 0.1] s");
  if (!(o.kp > 0) || !std::isfinite(o.kp)) throw InputError("kp", "must be positive and finite");
  if (!(o.kd > 0) || !std::isfinite(o.kd)) throw InputError("kd", "must be positive and finite");
  if (!(o.hold >= 0) || !(o.hold <= 3600)) throw InputError("hold", "must lie in [0, 3600] s");
  if (o.sample_every < 1) throw InputError("sample_every", "must be >= 1");
  require_finite(o.initial_offset, "initial-offset");
  if (robot.dynamics != DynamicsVariant::coupled)
    throw InputError("robot", "the simulator integrates the coupled model only (dynamics: coupled)");
  validate_plan_for_tracking(plan_model, plan, "plan");
  const Discretisation disc = discretisation_of(plan, "plan");
  const auto& K = plan.knots;
  const double T = K.back().t;
  // Step count first, to refuse absurd sizes before any work; counted in double, since a huge h
  // (a damaged result file: h = 1e300 passes the checks above) has no step count in a long.
  double total = 0;
  for (size_t k = 0; k + 1 < K.size(); ++k) total += std::max(1.0, std::ceil(K[k].h / o.dt - 1e-9));
  const double hold = o.hold > 0 ? std::max(1.0, std::ceil(o.hold / o.dt - 1e-9)) : 0;
  total += hold;
  if (!(total <= 50'000'000)) throw InputError("dt", "gives more than 5e7 steps");
  const long hold_steps = static_cast<long>(hold);

  TrackingResult r;
  r.plan_duration = T;
  r.duration = T + o.hold;
  Closed cl{plan_model, robot, o.kp, o.kd, DynamicsData(plan_model), DynamicsData(robot)};
  Accumulator acc{plan_model, robot, r, Data(plan_model), Data(robot), DynamicsData(plan_model)};

  State y;
  y << K[0].base.x, K[0].base.y, K[0].base.phi, K[0].q + o.initial_offset, K[0].qd;
  long step = 0;
  auto where = [](double t, const InputError& e) {
    return InputError("simulate", "at t = " + std::to_string(t) + " s: " + e.what());
  };
  // One RK4 step of length h from t between the desired states d0, dm, d1 (start, middle, end).
  // Every sample_every-th step's start point is recorded.
  auto advance = [&](double t, double h, const PlanState& d0, const PlanState& dm,
                     const PlanState& d1) -> TrackingSample {
    try {
      Vector5 tau;
      const State k1 = cl.derivative(d0, y, &tau);
      const TrackingSample s = acc.measure(t, d0, y, tau);
      if (step % o.sample_every == 0) r.samples.push_back(s);
      const State k2 = cl.derivative(dm, y + h / 2 * k1);
      const State k3 = cl.derivative(dm, y + h / 2 * k2);
      const State k4 = cl.derivative(d1, y + h * k3);
      y += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      ++step;
      return s;
    } catch (const InputError& e) {
      throw where(t, e);
    }
  };
  for (size_t k = 0; k + 1 < K.size(); ++k) {
    const Interval iv(disc, K[k], K[k + 1]);
    const long n = std::max(1L, static_cast<long>(std::ceil(K[k].h / o.dt - 1e-9)));
    for (long i = 0; i < n; ++i) {
      const double s0 = static_cast<double>(i) / n, s1 = static_cast<double>(i + 1) / n;
      advance(K[k].t + s0 * K[k].h, K[k].h / n, iv.at(plan_model, s0), iv.at(plan_model, 0.5 * (s0 + s1)),
              iv.at(plan_model, s1));
    }
  }
  // The end of the plan, evaluated on the last interval (s = 1).
  const Interval last(disc, K[K.size() - 2], K.back());
  const PlanState d_end = last.at(plan_model, 1.0);
  const PlanState d_hold = held(K.back());
  auto finish_point = [&](double t, const PlanState& d) {
    try {
      Vector5 tau;
      cl.derivative(d, y, &tau);
      return acc.measure(t, d, y, tau);
    } catch (const InputError& e) {
      throw where(t, e);
    }
  };
  // At t = T: the first hold step's start point, or the final point when there is no hold.
  TrackingSample at_plan_end;
  for (long i = 0; i < hold_steps; ++i) {
    const double h = o.hold / hold_steps;
    const TrackingSample s = advance(T + i * h, h, d_hold, d_hold, d_hold);
    if (i == 0) at_plan_end = s;
  }
  const TrackingSample s_end = finish_point(r.duration, hold_steps > 0 ? d_hold : d_end);
  if (hold_steps == 0) at_plan_end = s_end;
  r.joint_error_at_plan_end = at_plan_end.q_desired - at_plan_end.q;
  r.position_error_at_plan_end = at_plan_end.position_error;
  if (r.samples.empty() || r.samples.back().t != s_end.t) r.samples.push_back(s_end);
  r.steps = step;
  r.joint_error_rms = (r.joint_error_rms / r.duration).cwiseSqrt();
  r.rms_position_error = std::sqrt(r.rms_position_error / r.duration);
  r.torque_tolerance = torque_tolerance(robot);
  r.torque_limits_exceeded = (r.max_torque_excess - r.torque_tolerance).maxCoeff() > 0;
  return r;
}

planning::PlanResult read_plan_result_file(const std::string& path) {
  const std::string text = read_input_file(path, "the result file");
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) throw InputError(path, "empty result file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    const bool truncated = e.byte >= text.size();
    throw InputError(path, std::string(truncated ? "truncated JSON (the file ends inside a value)" : "malformed JSON") +
                               ": " + e.what());
  } catch (const nlohmann::json::exception& e) {  // out_of_range.406: a number beyond a double (1e999)
    throw InputError(path, std::string("malformed JSON: ") + e.what());
  }
  return plan_result_from_json(j, path);
}

nlohmann::json tracking_to_json(const std::string& trajectory, const PlanResult& plan, const Model& robot,
                                const TrackingOptions& o, const TrackingResult& r) {
  nlohmann::json j;
  j["trajectory"] = trajectory;
  j["plan_status"] = plan.status;
  j["discretisation"] = plan.discretisation;
  j["plan_duration"] = json_number(r.plan_duration);
  j["hold"] = o.hold;
  j["duration"] = json_number(r.duration);
  j["dt"] = o.dt;
  j["steps"] = r.steps;
  j["kp"] = o.kp;
  j["kd"] = o.kd;
  j["initial_offset"] = json_vector(o.initial_offset);
  j["joint_error_rms"] = json_vector(r.joint_error_rms);
  j["joint_error_max"] = json_vector(r.joint_error_max);
  j["max_joint_error"] = json_number(r.joint_error_max.maxCoeff());
  j["final_joint_error"] = json_vector(r.final_joint_error);
  j["final_joint_rate_error"] = json_vector(r.final_joint_rate_error);
  j["joint_error_at_plan_end"] = json_vector(r.joint_error_at_plan_end);
  j["max_position_error"] = json_number(r.max_position_error);
  j["rms_position_error"] = json_number(r.rms_position_error);
  j["final_position_error"] = json_number(r.final_position_error);
  j["position_error_at_plan_end"] = json_number(r.position_error_at_plan_end);
  j["max_heading_error"] = json_number(r.max_heading_error);
  j["final_heading_error"] = json_number(r.final_heading_error);
  j["tau_min"] = json_vector(robot.limits.tau_min);
  j["tau_max"] = json_vector(robot.limits.tau_max);
  j["max_abs_tau"] = json_vector(r.max_abs_tau);
  j["max_torque_excess"] = json_vector(r.max_torque_excess);
  j["torque_tolerance"] = json_vector(r.torque_tolerance);
  j["torque_limits_exceeded"] = r.torque_limits_exceeded;
  j["max_feedback_torque"] = json_vector(r.max_feedback_torque);
  j["max_joint_limit_violation"] = json_number(r.max_joint_limit_violation);
  j["joint_limits_ok"] = r.max_joint_limit_violation <= 0;
  nlohmann::json samples = nlohmann::json::array();
  for (const TrackingSample& s : r.samples)
    samples.push_back({{"t", s.t},
                       {"q_desired", json_vector(s.q_desired)},
                       {"q", json_vector(s.q)},
                       {"qd_desired", json_vector(s.qd_desired)},
                       {"qd", json_vector(s.qd)},
                       {"tau", json_vector(s.tau)},
                       {"tau_feedforward", json_vector(s.tau_feedforward)},
                       {"base_desired", {s.base_desired.x, s.base_desired.y, s.base_desired.phi}},
                       {"base", {s.base.x, s.base.y, s.base.phi}},
                       {"pose_desired", json_vector(s.pose_desired)},
                       {"pose", json_vector(s.pose)},
                       {"position_error", json_number(s.position_error)},
                       {"heading_error", json_number(s.heading_error)}});
  j["samples"] = std::move(samples);
  return j;
}

std::string tracking_csv_header() {
  std::string h = "t";
  for (const char* group : {"q_des", "q", "qd_des", "qd", "tau", "tau_ff", "e"})
    for (const char* n : kJoint) h += std::string(",") + group + "_" + n;
  return h + ",x_des,y_des,z_des,phi_des,x,y,z,phi,position_error,heading_error\n";
}

std::string tracking_csv(const TrackingResult& r) {
  std::string s = tracking_csv_header();
  char buf[32];
  auto put = [&](double v, bool first = false) {
    if (!first) s += ',';
    std::snprintf(buf, sizeof buf, "%.17g", v);
    s += buf;
  };
  for (const TrackingSample& m : r.samples) {
    put(m.t, true);
    const Vector5 e = m.q_desired - m.q;
    for (const Vector5* v : {&m.q_desired, &m.q, &m.qd_desired, &m.qd, &m.tau, &m.tau_feedforward, &e})
      for (int i = 0; i < 5; ++i) put((*v)[i]);
    for (int i = 0; i < 4; ++i) put(m.pose_desired[i]);
    for (int i = 0; i < 4; ++i) put(m.pose[i]);
    put(m.position_error);
    put(m.heading_error);
    s += '\n';
  }
  return s;
}

}  // namespace mpm
