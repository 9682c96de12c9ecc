#include "mpm/planning/planner.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

#include "mpm/dynamics/dynamics.hpp"
#include "mpm/io/error.hpp"
#include "mpm/kinematics/kinematics.hpp"
#include "mpm/optim/augmented_lagrangian.hpp"
#include "mpm/optim/peers.hpp"
#include "mpm/planning/transcription.hpp"

namespace mpm::planning {
namespace {

Discretisation discretisation_from(const std::string& s) {
  for (auto d : {Discretisation::piecewise_linear, Discretisation::piecewise_constant, Discretisation::adams_bashforth})
    if (s == to_string(d)) return d;
  throw InputError("discretisation", "unknown '" + s + "'");
}

/// Largest violation of the limits along the plan, at the knots and on a dense grid between
/// them, in physical units; also the goal and via-point residuals.
struct Violation {
  double value = 0;
  std::string name;
  void consider(double v, const std::string& what) {
    if (v > value) {
      value = v;
      name = what;
    }
  }
};

void check_state(Violation& viol, const Model& m, const Vector5& q, const Vector5& qd, const Vector5& qdd,
                 const Vector5* qddd, const Vector5& tau, const std::string& where) {
  const Limits& L = m.limits;
  for (int j = 0; j < 5; ++j) {
    const std::string jn = kJointNames[j];
    viol.consider(q[j] - L.q_max[j], "q_max " + jn + where);
    viol.consider(L.q_min[j] - q[j], "q_min " + jn + where);
    viol.consider(std::abs(qd[j]) - L.qd_max[j], "qd_max " + jn + where);
    viol.consider(std::abs(qdd[j]) - L.qdd_max[j], "qdd_max " + jn + where);
    if (qddd) viol.consider(std::abs((*qddd)[j]) - L.qddd_max[j], "qddd_max " + jn + where);
    viol.consider(tau[j] - L.tau_max[j], "tau_max " + jn + where);
    viol.consider(L.tau_min[j] - tau[j], "tau_min " + jn + where);
  }
}

/// Points inside an interval of length h where the limits are checked: at least `dense`, and at
/// least one per millisecond (long intervals).
int dense_points(double h, int dense) { return std::max(dense, static_cast<int>(std::ceil(h * 1000.0))); }

void measure(const Transcription& tr, PlanResult& r, int dense) {
  const Model& m = tr.model;
  const Task& task = tr.task;
  const Discretisation disc = task.discretisation;
  const int N = task.N;
  DynamicsData dyn(m);
  Violation knots_v, all_v;
  for (int k = 0; k <= N; ++k) {
    const Knot& kn = r.knots[k];
    const std::string where = " at knot " + std::to_string(k);
    Vector5 jerk;
    const Vector5* jp = nullptr;
    if (k < N && disc == Discretisation::piecewise_linear) {
      jerk = (r.knots[k + 1].qdd - kn.qdd) / kn.h;
      jp = &jerk;
    }
    check_state(knots_v, m, kn.q, kn.qd, kn.qdd, jp, kn.tau, where);
    if (k < N) {
      knots_v.consider(m.limits.h_min - kn.h, "h_min" + where);
      knots_v.consider(kn.h - m.limits.h_max, "h_max" + where);
    }
  }
  all_v = knots_v;
  for (int k = 0; k < N; ++k) {
    const int n = dense_points(r.knots[k].h, dense);
    for (int i = 1; i <= n; ++i) {
      const double s = double(i) / (n + 1);
      const IntervalState st = interval_state(disc, r.knots[k], r.knots[k + 1], s);
      Vector5 tau;
      try {
        tau = inverse_dynamics(m, dyn, st.q, st.qd, st.qdd);
      } catch (const InputError&) {
        all_v.consider(
            1e9, "the Delta cannot be assembled between knots " + std::to_string(k) + " and " + std::to_string(k + 1));
        continue;
      }
      check_state(all_v, m, st.q, st.qd, st.qdd, nullptr, tau,
                  " between knots " + std::to_string(k) + " and " + std::to_string(k + 1));
    }
  }
  // Goal and via-points (their residuals count in both measures).
  Violation goal_v;
  const Knot& last = r.knots[N];
  if (task.goal.kind == Goal::Kind::joints) {
    for (int j = 0; j < 5; ++j)
      goal_v.consider(std::abs(last.q[j] - task.goal.q[j]), std::string("goal q ") + kJointNames[j]);
  } else {
    static const char* axes[] = {"x", "y", "z", "phi"};
    for (int i = 0; i < 4; ++i)
      goal_v.consider(std::abs(last.pose[i] - task.goal.pose[i]), std::string("goal pose ") + axes[i]);
  }
  for (int j = 0; j < 5; ++j) goal_v.consider(std::abs(last.qd[j]), std::string("final rate ") + kJointNames[j]);
  if (disc == Discretisation::piecewise_linear)
    for (int j = 0; j < 5; ++j)
      goal_v.consider(std::abs(last.qdd[j] - task.goal.qdd[j]), std::string("final acceleration ") + kJointNames[j]);
  for (size_t i = 0; i < task.via_points.size(); ++i) {
    const ViaPoint& vp = task.via_points[i];
    const Knot& kn = r.knots[tr.via_knots[i]];
    const std::string name = "via_points[" + std::to_string(i) + "]";
    if (vp.kind == ViaPoint::Kind::joints)
      goal_v.consider((kn.q - vp.q).cwiseAbs().maxCoeff(), name);
    else
      goal_v.consider((kn.pose - vp.pose).head(vp.kind == ViaPoint::Kind::pose ? 4 : 3).cwiseAbs().maxCoeff(), name);
    if (vp.timed()) goal_v.consider(std::abs(kn.t - vp.time), name + ".time");
  }
  knots_v.consider(goal_v.value, goal_v.name);
  all_v.consider(goal_v.value, goal_v.name);
  r.max_violation = all_v.value;
  r.worst_violation = all_v.name;
  r.max_violation_knots = knots_v.value;
}

void find_binding(const Transcription& tr, PlanResult& r) {
  const Limits& L = tr.model.limits;
  const int N = tr.task.N;
  std::map<std::string, int> count;
  auto near = [](double v, double bound) { return std::abs(v - bound) <= 1e-4 * std::max(1.0, std::abs(bound)); };
  bool all_at_max = true;
  for (int k = 0; k < N; ++k) {
    const Knot& a = r.knots[k];
    if (near(a.h, L.h_min)) ++count["h_min"];
    if (near(a.h, L.h_max))
      ++count["h_max"];
    else
      all_at_max = false;
    for (int j = 0; j < 5; ++j) {
      const std::string jn = kJointNames[j];
      if (near(a.tau[j], L.tau_max[j])) ++count["tau_max " + jn];
      if (near(a.tau[j], L.tau_min[j])) ++count["tau_min " + jn];
      if (near(std::abs(a.qd[j]), L.qd_max[j])) ++count["qd_max " + jn];
      if (near(std::abs(a.qdd[j]), L.qdd_max[j])) ++count["qdd_max " + jn];
      if (tr.task.discretisation == Discretisation::piecewise_linear &&
          near(std::abs(r.knots[k + 1].qdd[j] - a.qdd[j]) / a.h, L.qddd_max[j]))
        ++count["qddd_max " + jn];
      if (near(a.q[j], L.q_max[j])) ++count["q_max " + jn];
      if (near(a.q[j], L.q_min[j])) ++count["q_min " + jn];
    }
  }
  // The dense refinement's rows that are active count as well: a limit that binds between the
  // knots is binding (e.g. a torque peak the refinement holds at the limit).
  DynamicsData dyn(tr.model);
  for (int k = 0; k < N && !tr.refinement_rows.empty(); ++k)
    for (const RefinementRow& row : tr.refinement_rows[k]) {
      const IntervalState st = interval_state(tr.task.discretisation, r.knots[k], r.knots[k + 1], row.at);
      const Vector5* y = &st.q;
      if (row.which == LimitedQuantity::qd) y = &st.qd;
      if (row.which == LimitedQuantity::tau) {
        if (!try_inverse_dynamics(tr.model, dyn, st.q, st.qd, st.qdd)) continue;
        y = &dyn.tau;
      }
      const int j = row.joint;
      const QuantityLimits ql = quantity_limits(tr.model, row.which);
      const double limit = row.upper ? ql.hi[j] : ql.lo[j];
      const double bound = row.upper ? limit - row.margin : limit + row.margin;
      if (!near((*y)[j], bound)) continue;
      const char* names[3][2] = {{"q_min ", "q_max "}, {"qd_max ", "qd_max "}, {"tau_min ", "tau_max "}};
      ++count[names[static_cast<int>(row.which)][row.upper ? 1 : 0] + std::string(kJointNames[j])];
    }
  r.duration_at_max = all_at_max;
  r.binding.clear();
  for (const auto& [name, n] : count) r.binding.push_back({name, n});
  std::sort(r.binding.begin(), r.binding.end(), [](const BindingLimit& a, const BindingLimit& b) {
    return a.knots != b.knots ? a.knots > b.knots : a.name < b.name;
  });
}

/// The torque a state fixed by the task needs: the start (its given rate and, for the
/// jerk-limited discretisation, acceleration; otherwise at rest it holds against gravity) and a
/// joint goal, held at rest. No trajectory can change these, so a limit they break makes the task
/// infeasible before any solve. Returns the first such limit, or an empty string.
std::string fixed_state_torque_violation(const Model& m, const Task& task) {
  DynamicsData dyn(m);
  const Limits& L = m.limits;
  const bool pl = task.discretisation == Discretisation::piecewise_linear;
  auto check = [&](const char* what, const Vector5& q, const Vector5& qd, const Vector5& qdd) -> std::string {
    Vector5 tau;
    try {
      tau = inverse_dynamics(m, dyn, q, qd, qdd);
    } catch (const InputError&) {
      return "";  // validate_task reports configurations the Delta cannot assemble
    }
    for (int j = 0; j < 5; ++j) {
      if (tau[j] <= L.tau_max[j] + 1e-9 && tau[j] >= L.tau_min[j] - 1e-9) continue;
      char buf[200];
      std::snprintf(buf, sizeof buf, "%s needs tau %s = %.6g N m, outside the limits [%.6g, %.6g]", what,
                    kJointNames[j], tau[j], L.tau_min[j], L.tau_max[j]);
      return buf;
    }
    return "";
  };
  const bool start_at_rest = task.start_qd.isZero(0);
  if (pl || start_at_rest) {
    const std::string v =
        check(pl ? "the start state (start.q, start.qd, start.qdd)" : "holding the start (start.q) at rest",
              task.start_q, task.start_qd, pl ? task.start_qdd : Vector5::Zero());
    if (!v.empty()) return v;
  }
  if (task.goal.kind == Goal::Kind::joints)
    return check(pl ? "the goal state (goal.q at rest, goal.qdd)" : "holding the goal (goal.q) at rest", task.goal.q,
                 Vector5::Zero(), pl ? task.goal.qdd : Vector5::Zero());
  return "";
}

/// Dense refinement, one round (docs/planning.md, "Between the knots"). Wherever a limit of q, qd
/// or tau fails on the dense grid inside an interval by more than the solver's tolerance (in the
/// row's units), rows for that joint and side are added at the worst grid point and its two
/// neighbours; where the interval has such a row at that point already, its bound is tightened
/// by 1.5 x the excess instead.
struct RefinementRound {
  bool fails = false;    ///< a limit fails between the knots (or the grid cannot be evaluated)
  bool changed = false;  ///< rows were added or tightened
};
RefinementRound refine_rows(const Transcription& tr, const PlanResult& r, int dense,
                            std::vector<std::vector<RefinementRow>>& rows) {
  const Model& m = tr.model;
  const Discretisation disc = tr.task.discretisation;
  const int N = tr.task.N;
  if (rows.empty()) rows.assign(N, {});
  DynamicsData dyn(m);
  constexpr LimitedQuantity kQuantities[] = {LimitedQuantity::q, LimitedQuantity::qd, LimitedQuantity::tau};
  Vector5 lo[3], hi[3], tol[3];
  for (int c = 0; c < 3; ++c) {
    const QuantityLimits ql = quantity_limits(m, kQuantities[c]);
    lo[c] = ql.lo;
    hi[c] = ql.hi;
    tol[c] = tr.task.solver.tolerance * ql.scale;
  }
  RefinementRound round;
  for (int k = 0; k < N; ++k) {
    const Knot& a = r.knots[k];
    const Knot& b = r.knots[k + 1];
    const int n = dense_points(a.h, dense);
    const double step = 1.0 / (n + 1);
    // Per quantity, side and joint: the largest excess over the limit on the grid, and where.
    struct Worst {
      double excess = 0, at = 0;
    };
    std::array<std::array<Worst, 10>, 3> worst{};
    for (int i = 1; i <= n; ++i) {
      const double s = double(i) / (n + 1);
      const IntervalState st = interval_state(disc, a, b, s);
      if (!try_inverse_dynamics(m, dyn, st.q, st.qd, st.qdd)) return {true, false};
      const Vector5* y[] = {&st.q, &st.qd, &dyn.tau};
      for (int c = 0; c < 3; ++c)
        for (int j = 0; j < 5; ++j) {
          const double up = (*y[c])[j] - hi[c][j] - tol[c][j], down = lo[c][j] - (*y[c])[j] - tol[c][j];
          if (up > worst[c][j].excess) worst[c][j] = {up, s};
          if (down > worst[c][5 + j].excess) worst[c][5 + j] = {down, s};
        }
    }
    for (int c = 0; c < 3; ++c)
      for (int i = 0; i < 10; ++i) {
        const Worst& w = worst[c][i];
        if (!(w.excess > 0)) continue;
        round.fails = true;
        const int j = i % 5;
        const bool upper = i < 5;
        const auto row_at = [&](double s) -> RefinementRow* {  // this limit's row at grid point s
          for (RefinementRow& row : rows[k])
            if (row.which == kQuantities[c] && row.joint == j && row.upper == upper &&
                std::abs(row.at - s) < 0.5 * step)
              return &row;
          return nullptr;
        };
        RefinementRow* here = row_at(w.at);
        if (!here) {
          // The peak lies between grid points and moves a little with the next solve (h moves
          // the grid too): rows at the worst point and at its two neighbours bracket it.
          for (double s : {w.at - step, w.at, w.at + step})
            if (s > 0.5 * step && s < 1 - 0.5 * step && !row_at(s))
              rows[k].push_back({kQuantities[c], j, upper, s, 0.0});
          round.changed = true;
        } else if (const double cap = 0.25 * (hi[c][j] - lo[c][j]); here->margin < cap) {
          // Held at its own point to the tolerance and still over there: tighten (a margin is a
          // correction, never more than a quarter of the range).
          here->margin = std::min(cap, here->margin + 1.5 * (w.excess + tol[c][j]));
          round.changed = true;
        }
      }
  }
  return round;
}

/// The previous solve's multipliers for a re-solve whose stages have more rows (appended after
/// the old ones): the new rows start at zero.
PlanResult with_padded_duals(const PlanResult& r, const Transcription& next) {
  PlanResult warm = r;
  const int N = next.task.N;
  if (static_cast<int>(warm.duals.rows.size()) != N + 1) return warm;
  for (int k = 0; k < N; ++k) {
    Eigen::VectorXd& lam = warm.duals.rows[k];
    const int nc = next.problem.stages[k]->nc();
    if (lam.size() > nc) return r;  // not the same task structure: leave them to be ignored
    const Eigen::Index old = lam.size();
    lam.conservativeResize(nc);
    lam.tail(nc - old).setZero();
  }
  return warm;
}

/// How a solve of our solver differs from the task's own settings (the retries in plan()).
struct SolveVariant {
  double penalty_initial = 0;  ///< 0: AlSettings' default
  bool gauss_newton = false;   ///< the Gauss–Newton step instead of DDP's
  int max_iterations = 0;      ///< 0: the task's
  double time_limit = 0;       ///< 0: the task's
};

PlanResult solve_transcription(const Transcription& tr, const PlanOptions& options, const SolveVariant& variant = {});

/// Adds a sentence to the result's message ("; " between sentences).
void append_message(PlanResult& r, const std::string& text) { r.message += (r.message.empty() ? "" : "; ") + text; }

/// A re-solve's result counts the work of the solves before it (iterations, time, history).
void add_earlier_work(PlanResult& again, const PlanResult& before) {
  again.outer_iterations += before.outer_iterations;
  again.inner_iterations += before.inner_iterations;
  again.solve_time_ms += before.solve_time_ms;
  again.history.insert(again.history.begin(), before.history.begin(), before.history.end());
}

/// A failed re-solve's work (iterations, time, history, which include the solves before it)
/// goes to the result that is kept instead of it.
void keep_work_of(PlanResult& kept, PlanResult&& failed) {
  kept.outer_iterations = failed.outer_iterations;
  kept.inner_iterations = failed.inner_iterations;
  kept.solve_time_ms = failed.solve_time_ms;
  kept.history = std::move(failed.history);
}

/// What is left of the task's iteration and time budgets after `spent` (both shared by a plan's
/// first solve, its retries and its dense refinement's re-solves).
struct Budget {
  int max_iterations;
  double time_limit;
  bool left() const { return max_iterations >= 1 && time_limit > 0; }
};
Budget budget_left(const Task& task, const PlanResult& spent) {
  return {task.solver.max_iterations - spent.inner_iterations, task.solver.time_limit - 1e-3 * spent.solve_time_ms};
}

/// Dense refinement (docs/planning.md, "Between the knots"): the rows hold the limits at the
/// knots and midpoints; where they fail between them, add rows there (refine_rows) and re-solve
/// from the solution with its multipliers, up to task.solver.dense_refinements times. `tr` and
/// `r` are the first solve's.
PlanResult refine_between_knots(const Model& model, const Task& task, const PlanOptions& options, Transcription tr,
                                PlanResult r) {
  const int dense = std::max(1, options.dense_samples);
  std::vector<std::vector<RefinementRow>> rows;
  if (task.solver.dense_refinements == 0 || r.status != "converged") return r;
  // Each round checks the current plan on the dense grid (refine_rows) and, where a limit fails,
  // re-solves with the rows it added; the check of the last plan ends the rounds.
  const char* ran_out = "solver.dense_refinements ran out";  // what ended the rounds, if a limit still fails
  const char* status_if_failing = "max_iterations";
  bool fails = false;
  for (int round = 0;; ++round) {
    const RefinementRound step = refine_rows(tr, r, dense, rows);
    fails = step.fails;
    if (!fails || round == task.solver.dense_refinements) break;
    if (!step.changed) {
      ran_out = "no row left to add or tighten";
      break;
    }
    // One budget of time and of inner iterations for the first solve and all re-solves.
    const Budget left = budget_left(task, r);
    Task next = task;
    next.solver.time_limit = left.time_limit;
    next.solver.max_iterations = left.max_iterations;
    if (!(left.time_limit > 0)) {
      ran_out = "solver.time_limit ran out";
      status_if_failing = "time_limit";
      break;
    }
    if (left.max_iterations < 1) {
      ran_out = "solver.max_iterations ran out";
      break;
    }
    Transcription tr_next = transcribe(model, next, rows);
    const PlanResult warm = with_padded_duals(r, tr_next);
    PlanOptions o = options;
    o.warm_start = &warm;
    o.warm_start_duals = true;
    PlanResult again = solve_transcription(tr_next, o);
    if (task.solver.verbose)
      std::fprintf(stderr, "dense refinement %d: %s, max violation %.3g (%s), %d inner iterations, objective %.9g\n",
                   round + 1, again.status.c_str(), again.max_violation, again.worst_violation.c_str(),
                   again.inner_iterations, again.objective.total);
    add_earlier_work(again, r);
    again.dense_refinements = round + 1;
    if (again.status != "converged") {
      // Keep the plan that held the limits at the knots, with the work spent, but not the word
      // `converged`: a limit fails between its knots. The status is the re-solve's.
      r.status = again.status;
      r.dense_refinements = again.dense_refinements;
      append_message(r, "converged at the knots, but a dense refinement ended " + again.status +
                            " (limits fail between the knots: " + r.worst_violation + ")");
      keep_work_of(r, std::move(again));
      return r;
    }
    r = std::move(again);
    tr = std::move(tr_next);
  }
  if (fails) {
    r.status = status_if_failing;
    append_message(r, "converged at the knots, but after " + std::to_string(r.dense_refinements) +
                          " dense refinements (" + ran_out +
                          ") a limit still fails between the knots: " + r.worst_violation);
  }
  return r;
}

/// For an infeasible plan whose periods sit at h_max (to 0.1 %) on nine intervals in ten or
/// more: the motion may need longer than N h_max, which only a larger N allows. Empty otherwise.
std::string horizon_hint(const PlanResult& r, double h_max) {
  if (r.knots.size() < 2) return "";
  const int N = static_cast<int>(r.knots.size()) - 1;
  int at_max = 0;
  for (int k = 0; k < N; ++k) at_max += r.knots[k].h >= (1 - 1e-3) * h_max;
  if (10 * at_max < 9 * N) return "";
  char text[200];
  std::snprintf(text, sizeof text,
                "the periods are at h_max on %d of %d intervals: the motion may need longer than N h_max = %.4g s "
                "(a larger N)",
                at_max, N, N * h_max);
  return text;
}

/// Where our solver ends `infeasible` or `numerical_error` from the warm start, it may be at a
/// local minimiser of the violation of a feasible task (world-pose goals that need the base to
/// turn: docs/planning.md, "Retries"). Re-solve from the same warm start with a stiffer initial
/// penalty, which keeps the early iterates nearer the constraints, then with the Gauss–Newton
/// step; the first that converges is kept. One budget of iterations and time for all.
/// `note` gets what happened, for the final result's message (a dense refinement that follows
/// replaces the result, and its message, by its re-solve's).
PlanResult retry_failed_solve(const Transcription& tr, const PlanOptions& options, PlanResult r, std::string& note) {
  const Task& task = tr.task;
  const std::string& name = task.solver.solver;
  if ((name != "default" && name != "newton") || (r.status != "infeasible" && r.status != "numerical_error") ||
      r.solver == kInfeasibleTaskSolver)
    return r;
  struct Retry {
    SolveVariant variant;
    const char* what;
  };
  const Retry retries[] = {{{100, false, 0, 0}, "an initial penalty of 100"},
                           {{100, true, 0, 0}, "an initial penalty of 100 and the Gauss-Newton step"}};
  for (const Retry& retry : retries) {
    const Budget left = budget_left(task, r);
    if (!left.left()) {
      append_message(
          r, std::string("no retry with ") + retry.what + ": solver.max_iterations or solver.time_limit ran out");
      break;
    }
    SolveVariant v = retry.variant;
    v.max_iterations = left.max_iterations;
    v.time_limit = left.time_limit;
    PlanResult again = solve_transcription(tr, options, v);
    if (task.solver.verbose)
      std::fprintf(stderr, "retry with %s: %s, %d inner iterations\n", retry.what, again.status.c_str(),
                   again.inner_iterations);
    add_earlier_work(again, r);
    if (again.status == "converged") {
      note = std::string("converged on a retry with ") + retry.what + "; the solve before it ended " + r.status +
             (r.message.empty() ? "" : " (" + r.message + ")");
      return again;
    }
    append_message(r, std::string("a retry with ") + retry.what + " ended " + again.status);
    keep_work_of(r, std::move(again));
  }
  return r;
}

}  // namespace

PlanResult plan(const Model& model, const Task& task, const PlanOptions& options) {
  Transcription tr = transcribe(model, task);
  std::string retry_note;
  PlanResult r = retry_failed_solve(tr, options, solve_transcription(tr, options), retry_note);
  const double h_max = tr.model.limits.h_max;
  r = refine_between_knots(model, task, options, std::move(tr), std::move(r));
  if (!retry_note.empty()) append_message(r, retry_note);
  if (r.status == "infeasible") {
    const std::string hint = horizon_hint(r, h_max);
    if (!hint.empty()) append_message(r, hint);
  }
  return r;
}

namespace {

PlanResult solve_transcription(const Transcription& tr, const PlanOptions& options, const SolveVariant& variant) {
  const Task& task = tr.task;
  std::vector<Eigen::VectorXd> us0 =
      options.warm_start ? controls_from_knots(tr, options.warm_start->knots) : tr.warm_start;
  const std::string& name = task.solver.solver;
  optim::SolverSettings base;
  base.tol_feasibility = task.solver.tolerance;
  base.tol_stationarity = task.solver.tolerance;
  base.max_iterations = variant.max_iterations > 0 ? variant.max_iterations : task.solver.max_iterations;
  base.time_limit_s = variant.time_limit > 0 ? variant.time_limit : task.solver.time_limit;
  base.verbose = task.solver.verbose;
  optim::SolverResults res;
  PlanResult r;
  const std::string fixed_violation = fixed_state_torque_violation(tr.model, task);
  if (!fixed_violation.empty()) {
    // Report the warm start with the status, without a solve that cannot succeed.
    std::vector<std::unique_ptr<optim::StageData>> datas;
    for (const auto& stage : tr.problem.stages) datas.push_back(stage->create_data());
    auto tdata = tr.problem.terminal->create_data();
    res.us = us0;
    res.xs.assign(task.N + 1, Eigen::VectorXd());
    const bool rolled_out = optim::rollout(tr.problem, res.us, res.xs, datas, *tdata);
    if (!rolled_out) {
      // The warm start itself leaves the workspace or goes non-finite: no trajectory to report.
      r.status = "infeasible";
      r.message = "infeasible before solving: " + fixed_violation;
      r.solver = kInfeasibleTaskSolver;
      r.discretisation = to_string(task.discretisation);
      return r;
    }
    res.status = optim::Status::infeasible;
    res.message = "infeasible before solving: " + fixed_violation;
    res.worst_constraint = fixed_violation;
    for (const auto& d : datas) res.objective += d->cost;
    r.solver = kInfeasibleTaskSolver;
  } else if (name == "default" || name == "newton" || name == "lbfgs") {
    optim::AlSettings s;
    static_cast<optim::SolverSettings&>(s) = base;
    s.inner = name == "lbfgs" ? optim::InnerSolver::lbfgs : optim::InnerSolver::newton;
    if (variant.penalty_initial > 0) s.penalty_initial = variant.penalty_initial;
    if (variant.gauss_newton) s.second_order_dynamics = false;
    optim::SolverResults duals;  // a previous plan's multipliers and penalty, if any
    const bool warm_duals = options.warm_start && options.warm_start_duals && !options.warm_start->duals.rows.empty();
    if (warm_duals) {
      duals.multipliers = options.warm_start->duals.rows;
      duals.bound_multipliers_lower = options.warm_start->duals.lower;
      duals.bound_multipliers_upper = options.warm_start->duals.upper;
      duals.penalty = options.warm_start->duals.penalty;
    }
    res = optim::solve_augmented_lagrangian(tr.problem, us0, s, warm_duals ? &duals : nullptr);
    r.duals = {res.multipliers, res.bound_multipliers_lower, res.bound_multipliers_upper, res.penalty};
    r.solver = std::string("al-") + optim::to_string(s.inner);
  } else if (name == "ipopt" || name == "ipopt-sparse" || name == "ipopt-dense") {
    const auto form = name == "ipopt-dense" ? optim::IpoptForm::dense : optim::IpoptForm::sparse;
    res = optim::solve_ipopt(tr.problem, us0, base, form);
    r.solver = name == "ipopt" ? "ipopt-sparse" : name;
  } else if (name == "nlopt-auglag" || name == "nlopt-slsqp") {
    res =
        optim::solve_nlopt(tr.problem, us0, base,
                           name == "nlopt-slsqp" ? optim::NloptAlgorithm::slsqp : optim::NloptAlgorithm::auglag_lbfgs);
    r.solver = name;
  } else {
    throw InputError("solver",
                     "unknown solver '" + name +
                         "' (default, newton, lbfgs, ipopt, ipopt-dense, ipopt-sparse, nlopt-auglag, nlopt-slsqp)");
  }
  r.status = optim::to_string(res.status);
  r.message = res.message;
  if (r.message.empty() && !res.worst_constraint.empty()) r.message = "worst constraint: " + res.worst_constraint;
  r.discretisation = to_string(task.discretisation);
  r.outer_iterations = res.outer_iterations;
  r.inner_iterations = res.inner_iterations;
  r.solve_time_ms = res.solve_time_ms;
  r.history = res.history;
  if (static_cast<int>(res.xs.size()) != task.N + 1 || static_cast<int>(res.us.size()) != task.N) {
    r.status = "numerical_error";
    if (r.message.empty()) r.message = "the solver returned no trajectory";
    return r;
  }
  // A NaN or an infinity met during the solve: whatever iterate the solver kept is not handed
  // back as a trajectory (issue 9; docs/cli-errors.md).
  if (res.status == optim::Status::numerical_error) {
    if (r.message.empty()) r.message = "non-finite values during the solve";
    return r;
  }
  // A solver that stopped inside a rollout (e.g. on a NaN) may hand back states it never filled:
  // never turn those into knots.
  for (int k = 0; k <= task.N; ++k) {
    const bool bad_x = res.xs[k].size() != tr.layout.nx || !res.xs[k].allFinite();
    const bool bad_u = k < task.N && (res.us[k].size() != us0[k].size() || !res.us[k].allFinite());
    if (bad_x || bad_u) {
      const std::string prev = r.status;
      r.status = "numerical_error";
      r.message = "the solver (status " + prev + ") returned an incomplete or non-finite " +
                  (bad_x ? "state" : "control") + " at knot " + std::to_string(k) +
                  (r.message.empty() ? "" : "; " + r.message);
      return r;
    }
  }
  r.knots = knots_from_solution(tr, res.xs, res.us);
  r.duration = r.knots.back().t;
  // Objective split (eq. 6.5); the singularity term is what remains of the solver's total.
  const Weights& w = task.weights;
  for (int k = 0; k < task.N; ++k) {
    const Knot& kn = r.knots[k];
    r.objective.time += w.w_t * kn.h;
    r.objective.energy += kn.tau.dot(w.U.cwiseProduct(kn.tau)) * kn.h;
    r.objective.kinetic += kn.qd.dot(w.Q.cwiseProduct(kn.qd)) * kn.h;
  }
  r.objective.total = res.objective;
  r.objective.singularity =
      w.delta > 0 ? res.objective - r.objective.time - r.objective.energy - r.objective.kinetic : 0.0;
  measure(tr, r, std::max(1, options.dense_samples));
  find_binding(tr, r);
  if (res.status == optim::Status::infeasible && r.message.find(res.worst_constraint) == std::string::npos)
    r.message += "; worst constraint: " + res.worst_constraint;
  return r;
}

}  // namespace

std::vector<Knot> sample_plan(const Model& model, const PlanResult& result, double rate) {
  if (!(rate > 0) || !std::isfinite(rate)) throw InputError("rate", "must be a positive number of samples per second");
  if (result.knots.size() < 2) throw InputError("result", "has fewer than two knots");
  const Discretisation disc = discretisation_from(result.discretisation);
  const double T = result.knots.back().t;
  // Checked before the conversion to a count: a NaN, huge or negative end time (a damaged result
  // file) has no sample count.
  if (!std::isfinite(T) || T < 0)
    throw InputError("knots[" + std::to_string(result.knots.size() - 1) + "].t",
                     "must be finite and >= 0 to sample the plan, got " + std::to_string(T));
  const double count = std::floor(T * rate + 1e-9) + 1;
  if (count > 50'000'000) throw InputError("rate", "gives more than 5e7 samples");
  const long n = static_cast<long>(count);
  std::vector<Knot> out;
  out.reserve(n + 1);
  DynamicsData dyn(model);
  Data kin(model);
  size_t k = 0;
  for (long i = 0; i < n; ++i) {
    const double t = i / rate;
    while (k + 2 < result.knots.size() && t >= result.knots[k + 1].t) ++k;
    const Knot& a = result.knots[k];
    const Knot& b = result.knots[k + 1];
    const double s = a.h > 0 ? std::clamp((t - a.t) / a.h, 0.0, 1.0) : 0.0;
    const IntervalState st = interval_state(disc, a, b, s);
    Knot smp;
    smp.t = t;
    smp.h = 1 / rate;
    smp.q = st.q;
    smp.qd = st.qd;
    smp.qdd = st.qdd;
    // Base: wheel rates qd(tau) = qd_a + qdd_a tau + qddd tau^2/2 from the knot.
    const IntervalState s0 = interval_state(disc, a, b, 0.0);
    smp.base = integrate_base_polynomial(model, a.base, s0.qd.head<2>(), s0.qdd.head<2>(), s0.qddd.head<2>(), s * a.h);
    try {
      smp.tau = inverse_dynamics(model, dyn, smp.q, smp.qd, smp.qdd);
    } catch (const InputError&) {
      smp.tau.setConstant(std::numeric_limits<double>::quiet_NaN());
    }
    if (forward_kinematics(model, kin, smp.base, smp.q) == FkFailure::none)
      smp.pose = kin.pose;
    else
      smp.pose.setConstant(std::numeric_limits<double>::quiet_NaN());
    out.push_back(smp);
  }
  return out;
}

}  // namespace mpm::planning
