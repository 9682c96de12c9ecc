// Planning tasks: the thesis cases, limit overrides and the semantic checks of a task against a
// robot (docs/task-file.md).
#include "mpm/planning/task.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "mpm/io/error.hpp"
#include "mpm/kinematics/delta.hpp"
#include "mpm/kinematics/kinematics.hpp"

namespace mpm::planning {

// The measured optima of the single-objective thesis cases at N = 50 on the embedded robot
// (default discretisation and solver): case 1's minimum duration T* (s) and case 2's minimum
// energy E* = sum tau^T tau h (N^2 m^2 s). Case 3 divides time and energy by them.
// T* = 1.0 s is also the analytic jerk-limited time of thL (tests/test_planner.cpp); both are
// re-measured by that test, which fails if they drift by more than 1 %.
constexpr double kThesisMinTimeDuration = 1.0;
constexpr double kThesisMinEnergyEnergy = 5.0413;

const char* to_string(Discretisation d) {
  switch (d) {
    case Discretisation::piecewise_linear: return "piecewise_linear";
    case Discretisation::piecewise_constant: return "piecewise_constant";
    case Discretisation::adams_bashforth: return "adams_bashforth";
  }
  return "?";
}

std::optional<Discretisation> discretisation_from_string(const std::string& name) {
  for (Discretisation d :
       {Discretisation::piecewise_linear, Discretisation::piecewise_constant, Discretisation::adams_bashforth})
    if (name == to_string(d)) return d;
  return std::nullopt;
}

bool is_solver_name(const std::string& name) {
  return std::any_of(std::begin(kSolverNames), std::end(kSolverNames), [&](const char* s) { return name == s; });
}

Task thesis_task(const Weights& weights, int N) {
  Task t;
  t.name = "thesis";
  t.start_q << 0, 0, 1.3, 0.8, 1.4;
  t.start_qd.setZero();
  t.start_qdd.setZero();
  t.start_base = BasePose{0, 0, 0};
  t.goal.kind = Goal::Kind::joints;
  t.goal.q << 1, 0.8, 1.1, 1.2, 1.1;
  t.goal.qdd.setZero();
  t.weights = weights;
  t.N = N;
  return t;
}

Task thesis_case(ThesisCase c, int N) {
  Weights w;
  std::string name;
  switch (c) {
    case ThesisCase::min_time:
      w.U.setZero();
      w.w_t = 1;
      name = "thesis case 1 (minimum time)";
      break;
    case ThesisCase::min_energy:
      w.U.setOnes();
      w.w_t = 0;
      name = "thesis case 2 (minimum energy)";
      break;
    case ThesisCase::time_energy:
      w.U = Vector5::Constant(1.0 / kThesisMinEnergyEnergy);
      w.w_t = 1.0 / kThesisMinTimeDuration;
      name = "thesis case 3 (time and energy 1:1)";
      break;
    default: throw InputError("thesis case", "expected 1, 2 or 3, got " + std::to_string(static_cast<int>(c)));
  }
  w.Q.setZero();
  w.delta = 0;
  Task t = thesis_task(w, N);
  t.name = name;
  return t;
}

Model apply_limit_overrides(const Model& model, const Task& task) {
  Model m = model;
  const LimitOverrides& o = task.limits;
  Limits& L = m.limits;
  if (o.q_min) L.q_min = *o.q_min;
  if (o.q_max) L.q_max = *o.q_max;
  if (o.qd_max) L.qd_max = *o.qd_max;
  if (o.qdd_max) L.qdd_max = *o.qdd_max;
  if (o.qddd_max) L.qddd_max = *o.qddd_max;
  if (o.tau_min) L.tau_min = *o.tau_min;
  if (o.tau_max) L.tau_max = *o.tau_max;
  if (o.h_min) L.h_min = *o.h_min;
  if (o.h_max) L.h_max = *o.h_max;
  return m;
}

namespace {

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

[[noreturn]] void fail(const std::string& key, const std::string& reason) { throw InputError(key, reason); }

std::string idx(const std::string& key, int i) { return key + "[" + std::to_string(i) + "]"; }

void check_finite(const Vector5& v, const std::string& key) {
  for (int i = 0; i < 5; ++i)
    if (!std::isfinite(v[i])) fail(idx(key, i), "value must be finite");
}

// |v_i| <= bound_i for every joint; `bound_name` names the limit in the message.
void check_rate(const Vector5& v, const Vector5& bound, const std::string& key, const char* bound_name) {
  check_finite(v, key);
  for (int i = 0; i < 5; ++i)
    if (std::abs(v[i]) > bound[i])
      fail(key + " " + kJointNames[i],
           "|value| " + num(std::abs(v[i])) + " exceeds " + bound_name + " " + num(bound[i]));
}

// The overridden limits must still be a valid set (an override may invert a pair together with
// the robot's other value).
void check_limits(const Limits& L) {
  if (const auto problem = limits_problem(L)) fail(problem->key, problem->reason + " (after the overrides)");
}

// The Delta must assemble at q (with the base pose: the world pose must be finite too).
void check_assembles(const Model& m, const BasePose& base, const Vector5& q, const std::string& key) {
  Data data(m);
  const FkFailure f = forward_kinematics(m, data, base, q);
  if (f != FkFailure::none)
    fail(key, std::string("the Delta does not assemble at th = [") + num(q[2]) + ", " + num(q[3]) + ", " + num(q[4]) +
                  "] (" + to_string(f) + ")");
}

// Reachability of a world height z for some base pose (docs/task-file.md, "Reachability").
//
// The base moves anywhere in the plane and turns to any heading, so a world point (x, y, z) (and
// a heading phi) is reachable iff some platform position ^Bp = (x_p, y_p, z - h) in frame B is
// accepted by delta_ik (both roots tried, inside the Delta joint limits, the working assembly
// mode): the base is then placed so that its Delta base B lies at (x, y) - R(phi)(x_p, y_p).
// The candidate x_p, y_p come from the reachable set itself: the platform positions of delta_fk
// over a 17^3 grid of the Delta joint box, each moved to the height z_p and tried by delta_ik,
// nearest heights first; then the closest few are refined by Newton steps on th (clamped to
// the joint box) until their FK height is z_p, which finds the thin slices near the top and
// bottom of the workspace.
class HeightReach {
 public:
  explicit HeightReach(const Model& m) : m_(m) {}

  bool reachable(double z_p) {
    if (!std::isfinite(z_p)) return false;
    sample();
    std::vector<std::pair<double, int>> order;
    order.reserve(points_.size());
    for (int i = 0; i < static_cast<int>(points_.size()); ++i) order.emplace_back(std::abs(points_[i].z() - z_p), i);
    std::sort(order.begin(), order.end());
    for (const auto& [dz, i] : order)
      if (delta_ik(m_, Vector3(points_[i].x(), points_[i].y(), z_p)).reachable) return true;
    const int refine = std::min<int>(64, static_cast<int>(order.size()));
    for (int k = 0; k < refine; ++k)
      if (refine_to(thetas_[order[k].second], z_p)) return true;
    return false;
  }

 private:
  void sample() {
    if (sampled_) return;
    sampled_ = true;
    constexpr int n = 17;
    const Vector3 lo = m_.limits.q_min.tail<3>(), hi = m_.limits.q_max.tail<3>();
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) {
          const Vector3 th(lo[0] + (hi[0] - lo[0]) * i / (n - 1), lo[1] + (hi[1] - lo[1]) * j / (n - 1),
                           lo[2] + (hi[2] - lo[2]) * k / (n - 1));
          const DeltaFkResult fk = delta_fk(m_, th);
          if (!fk.ok) continue;
          points_.push_back(fk.platform);
          thetas_.push_back(th);
        }
  }

  // Newton steps on the FK height z(th) = z_p along its gradient (row 2 of J_p), th clamped to
  // the joint box; true when a point at height z_p is found and delta_ik accepts it. Where the
  // steps stall (a bound, or the parallel singularity that borders the bottom of the
  // workspace), the last point's neighbourhood is scanned at height z_p.
  bool refine_to(Vector3 th, double z_p) const {
    const Vector3 lo = m_.limits.q_min.tail<3>(), hi = m_.limits.q_max.tail<3>();
    Data data(m_);
    Vector3 last = Vector3::Constant(std::numeric_limits<double>::quiet_NaN());
    for (int it = 0; it < 30; ++it) {
      const DeltaFkResult fk = delta_fk(m_, th);
      if (!fk.ok) break;
      last = fk.platform;
      const double err = z_p - fk.platform.z();
      if (std::abs(err) < 1e-10) {
        if (delta_ik(m_, Vector3(fk.platform.x(), fk.platform.y(), z_p)).reachable) return true;
        break;
      }
      delta_jacobians(m_, data, th, fk.platform);
      if (!data.Jp.allFinite()) break;
      Vector3 g = data.Jp.row(2).transpose();
      // Joints pinned at a bound in the direction of the step do not move.
      for (int i = 0; i < 3; ++i)
        if ((th[i] <= lo[i] && g[i] * err < 0) || (th[i] >= hi[i] && g[i] * err > 0)) g[i] = 0;
      const double gg = g.squaredNorm();
      if (!(gg > 1e-20)) break;
      const Vector3 next = (th + g * (err / gg)).cwiseMax(lo).cwiseMin(hi);
      if ((next - th).norm() < 1e-14) break;
      th = next;
    }
    if (!last.allFinite()) return false;
    constexpr int n = 10;          // (2n + 1)^2 points
    const double step = 5e-3 / n;  // over +-5 mm
    for (int i = -n; i <= n; ++i)
      for (int j = -n; j <= n; ++j)
        if (delta_ik(m_, Vector3(last.x() + i * step, last.y() + j * step, z_p)).reachable) return true;
    return false;
  }

  const Model& m_;
  bool sampled_ = false;
  std::vector<Vector3> points_, thetas_;
};

void check_world_point(const Model& m, HeightReach& reach, const Vector3& p, const std::string& key) {
  if (!p.allFinite()) fail(key, "values must be finite");
  const double z_p = p.z() - m.geometry.h;
  if (!reach.reachable(z_p))
    fail(key, "unreachable: no platform position at height z = " + num(p.z()) + " (z_p = " + num(z_p) +
                  " in frame B) is reachable within the Delta's joint limits");
}

bool all_zero(const Vector5& v) { return (v.array() == 0).all(); }

void check_weight(const Vector5& v, const std::string& key) {
  for (int i = 0; i < 5; ++i) {
    if (!std::isfinite(v[i])) fail(idx(key, i), "weight must be finite");
    if (v[i] < 0) fail(idx(key, i), "weight must be >= 0, got " + num(v[i]));
  }
}
void check_weight(double v, const std::string& key) {
  if (!std::isfinite(v)) fail(key, "weight must be finite");
  if (v < 0) fail(key, "weight must be >= 0, got " + num(v));
}

}  // namespace

void validate_task(const Model& model, const Task& task) {
  // The overrides are applied here (apply_limit_overrides is idempotent), so a model that has
  // them already and the robot's own model give the same verdict.
  const Model m = apply_limit_overrides(model, task);
  const Limits& L = m.limits;
  check_limits(L);

  // ---- discretisation, N, weights, options ---------------------------------------------------
  if (task.N < 2) fail("N", "must be at least 2, got " + std::to_string(task.N));
  const Weights& w = task.weights;
  check_weight(w.U, "weights.U");
  check_weight(w.w_t, "weights.w_t");
  check_weight(w.Q, "weights.Q");
  check_weight(w.delta, "weights.delta");
  if (all_zero(w.U) && w.w_t == 0 && all_zero(w.Q) && w.delta == 0)
    fail("weights", "the cost is identically zero (U, w_t, Q and delta are all 0)");
  if (!std::isfinite(task.manipulability_min) || task.manipulability_min < 0)
    fail("manipulability_min", "must be finite and >= 0, got " + num(task.manipulability_min));
  const SolverOptions& so = task.solver;
  if (!is_solver_name(so.solver)) {
    std::string list;
    for (const char* s : kSolverNames) list += (list.empty() ? "" : ", ") + std::string(s);
    fail("solver.name", "unknown solver '" + so.solver + "' (expected one of: " + list + ")");
  }
  if (!std::isfinite(so.tolerance) || !(so.tolerance > 0))
    fail("solver.tolerance", "must be positive, got " + num(so.tolerance));
  if (so.max_iterations < 1)
    fail("solver.max_iterations", "must be at least 1, got " + std::to_string(so.max_iterations));
  if (!std::isfinite(so.time_limit) || !(so.time_limit > 0))
    fail("solver.time_limit", "must be positive, got " + num(so.time_limit));
  if (so.dense_refinements < 0 || so.dense_refinements > 100)
    fail("solver.dense_refinements", "must be in [0, 100], got " + std::to_string(so.dense_refinements));

  // ---- start ---------------------------------------------------------------------------------
  const BasePose& b = task.start_base;
  if (!std::isfinite(b.x) || !std::isfinite(b.y) || !std::isfinite(b.phi)) fail("start.base", "values must be finite");
  check_joint_limits(m, task.start_q, "start.q");
  check_rate(task.start_qd, L.qd_max, "start.qd", "qd_max");
  check_rate(task.start_qdd, L.qdd_max, "start.qdd", "qdd_max");
  check_assembles(m, b, task.start_q, "start.q");

  auto check_manipulability = [&](const Vector5& q, const std::string& key) {
    if (!(task.manipulability_min > 0)) return;
    Data data(m);
    if (kinematic_analysis(m, data, b, q) != FkFailure::none) return;  // reported elsewhere
    if (data.manipulability < task.manipulability_min)
      fail("manipulability_min", "the manipulability " + num(data.manipulability) + " at " + key +
                                     " is below the floor " + num(task.manipulability_min));
  };
  check_manipulability(task.start_q, "start.q");

  // ---- goal ----------------------------------------------------------------------------------
  HeightReach reach(m);
  const Goal& g = task.goal;
  check_rate(g.qdd, L.qdd_max, "goal.qdd", "qdd_max");
  if (g.kind == Goal::Kind::joints) {
    check_joint_limits(m, g.q, "goal.q");
    check_assembles(m, b, g.q, "goal.q");
    check_manipulability(g.q, "goal.q");
  } else {
    if (!g.pose.allFinite()) fail("goal.pose", "values must be finite");
    check_world_point(m, reach, g.pose.head<3>(), "goal.pose");
  }

  // ---- via-points ----------------------------------------------------------------------------
  double last_time = 0;
  int last_knot = 0;
  for (std::size_t i = 0; i < task.via_points.size(); ++i) {
    const ViaPoint& v = task.via_points[i];
    const std::string key = "via_points[" + std::to_string(i) + "]";
    switch (v.kind) {
      case ViaPoint::Kind::joints:
        check_joint_limits(m, v.q, key + ".q");
        check_assembles(m, b, v.q, key + ".q");
        break;
      case ViaPoint::Kind::position: check_world_point(m, reach, v.pose.head<3>(), key + ".position"); break;
      case ViaPoint::Kind::pose:
        if (!v.pose.allFinite()) fail(key + ".pose", "values must be finite");
        check_world_point(m, reach, v.pose.head<3>(), key + ".pose");
        break;
    }
    if (v.knot != -1) {
      if (v.knot < 1 || v.knot > task.N - 1)
        fail(key + ".knot",
             "must lie in 1..N-1 = 1.." + std::to_string(task.N - 1) + ", got " + std::to_string(v.knot));
      if (v.knot <= last_knot)
        fail(key + ".knot", "via-points are passed in order: knot " + std::to_string(v.knot) +
                                " must be after the previous via-point's knot " + std::to_string(last_knot));
      last_knot = v.knot;
    }
    if (!std::isnan(v.time)) {
      if (!std::isfinite(v.time) || !(v.time > 0)) fail(key + ".time", "must be positive, got " + num(v.time));
      if (v.time <= last_time)
        fail(key + ".time", "via-points are passed in order: time " + num(v.time) +
                                " must be after the previous via-point's time " + num(last_time));
      last_time = v.time;
      // The knot's time lies between knot*h_min and knot*h_max (a free knot: 1..N-1).
      const int k_lo = v.knot != -1 ? v.knot : 1, k_hi = v.knot != -1 ? v.knot : task.N - 1;
      if (v.time < k_lo * L.h_min || v.time > k_hi * L.h_max)
        fail(key + ".time", "time " + num(v.time) + " s cannot be reached at knot " +
                                (v.knot != -1 ? std::to_string(v.knot) : "1..N-1") + ": it lies outside [" +
                                num(k_lo * L.h_min) + ", " + num(k_hi * L.h_max) + "] s (h_min, h_max)");
    }
  }
}

}  // namespace mpm::planning
