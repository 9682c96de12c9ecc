#pragma once
/// \file
/// plan(model, task): the one call users need (SPEC §5, §7). It transcribes the task into an
/// optim::Problem (planning/transcription.hpp), warm-starts from the cycloidal minimum-time
/// trajectory, solves with the chosen solver, checks every limit densely between the knots and
/// returns the result contract of SPEC §7.
#include <string>
#include <vector>

#include "mpm/optim/solver.hpp"
#include "mpm/planning/task.hpp"

namespace mpm::planning {

/// One knot of the result (SPEC §7 names). h is the period to the next knot (0 on the last);
/// qdd the acceleration at the knot (the interval's constant value for piecewise-constant).
struct Knot {
  double t = 0;
  double h = 0;
  Vector5 q = Vector5::Zero(), qd = Vector5::Zero(), qdd = Vector5::Zero(), tau = Vector5::Zero();
  BasePose base;
  Vector4 pose = Vector4::Zero();  ///< world [x, y, z, phi] of the end-effector
};

/// The cost split into the terms of eq. 6.5 (weighted as in the task).
struct Objective {
  double total = 0;
  double time = 0;         ///< w_t * sum h
  double energy = 0;       ///< sum tau^T U tau h
  double kinetic = 0;      ///< sum qd^T Q qd h
  double singularity = 0;  ///< sum delta omega h
};

/// A limit that is active (within 1e-4 of its bound, relative) somewhere along the plan.
struct BindingLimit {
  std::string name;  ///< e.g. "tau_max th2", "qd_max thL", "h_min", "qddd_max th1"
  int knots = 0;     ///< number of knots/intervals where it is active
};

/// What a primal-dual warm start of our solver needs from a previous plan: the augmented
/// Lagrangian's multipliers (constraint rows per stage + terminal, control bounds per stage) and
/// its final penalty. Filled by the `newton` and `lbfgs` solvers, empty for the peers; not part
/// of the JSON result contract.
struct PlanDuals {
  std::vector<Eigen::VectorXd> rows, lower, upper;
  double penalty = 0;
};

/// PlanResult::solver of a task that is infeasible before any solve (a state it fixes needs a
/// torque beyond a limit): no solver ran.
inline constexpr const char* kInfeasibleTaskSolver = "none (infeasible task)";

struct PlanResult {
  std::string status;   ///< converged | max_iterations | infeasible | time_limit | numerical_error
  std::string message;  ///< why, for anything but converged (names the violated constraint)
  std::string solver;   ///< which solver produced it
  std::string discretisation;
  double duration = 0;
  Objective objective;
  /// Largest violation of any limit or goal, in physical units (rad, rad/s, rad/s^2, rad/s^3,
  /// N m, m, s), measured at the knots and on a dense grid between them.
  double max_violation = 0;
  std::string worst_violation;     ///< which limit max_violation comes from
  double max_violation_knots = 0;  ///< the same measure at the knots only
  int outer_iterations = 0;
  int inner_iterations = 0;
  double solve_time_ms = 0;
  /// Re-solves with tightened midpoint rows after limits failed between the knots (their
  /// iterations and time are included above).
  int dense_refinements = 0;
  bool duration_at_max = false;  ///< every h_k at h_max: the duration is capped by N h_max
  std::vector<BindingLimit> binding;
  std::vector<Knot> knots;
  std::vector<optim::IterationLog> history;
  PlanDuals duals;  ///< for PlanOptions::warm_start (same task structure)
};

struct PlanOptions {
  /// Warm start: empty = the cycloidal minimum-time trajectory; otherwise a previous result
  /// (same N and discretisation) whose controls are reused (used by the Pareto sweep).
  const PlanResult* warm_start = nullptr;
  /// With warm_start and our solver: start from its multipliers and penalty as well, where its
  /// rows match the task's (a primal-dual warm start). It pays for re-solving the same or a
  /// slightly changed task (docs/planning.md, "Warm starts"), not for distant ones.
  bool warm_start_duals = false;
  /// Dense check: samples per interval for max_violation (besides the knots); at least one
  /// per millisecond of the interval is taken in any case.
  int dense_samples = 10;
};

/// Plans the task on the model (limit overrides already applied or not: plan applies them).
/// Throws InputError for an invalid task (validate_task); a solve that fails is a status.
PlanResult plan(const Model& model, const Task& task, const PlanOptions& options = {});

/// Samples a plan at a fixed rate (Hz) with the discretisation's exact interpolation
/// between knots (positions, rates, accelerations and inverse-dynamics torques).
std::vector<Knot> sample_plan(const Model& model, const PlanResult& result, double rate);

/// One point of the time–energy front.
struct ParetoPoint {
  double weight_time = 0;  ///< alpha: cost = alpha * T/T* + (1 - alpha) * E/E*
  double weight_energy = 0;
  double duration = 0;
  double energy = 0;  ///< sum tau^T tau h (U = I)
  std::string status;
  PlanResult result;
};

/// K points (2 <= K <= 1000) along the front between the minimum-time and minimum-energy
/// solutions of the task's start/goal, each warm-started from its neighbour (docs/planning.md).
/// An anchor with no usable optimum (e.g. infeasible before solving) gives K points that all
/// carry its failed status, with a message saying so.
std::vector<ParetoPoint> pareto_front(const Model& model, const Task& task, int points);

}  // namespace mpm::planning
