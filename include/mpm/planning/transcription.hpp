#pragma once
/// \file
/// The transcription of a planning task (SPEC §5) into an optim::Problem: one stage per interval
/// with decision variables u_k = (h_k / h_scale, v_k / v_scale), v_k the jerk (piecewise-linear
/// accelerations) or the acceleration (piecewise-constant, Adams–Bashforth). The state carries
/// the joint state, and the elapsed time and the base pose where a via-point at a given time or
/// a world goal needs them, so those are stage-local constraints. docs/planning.md describes every row.
#include <vector>

#include "mpm/optim/problem.hpp"
#include "mpm/planning/planner.hpp"

namespace mpm::planning {

/// Where each part of the state lives (-1: not in this task's state). The elapsed time is there
/// only for via-points at given times, the base pose only for world goals and world via-points.
struct StateLayout {
  int nx = 0;
  int t = -1;        ///< elapsed time
  int base = -1;     ///< x_m, y_m, phi_m
  int q = 0;         ///< 5 joint angles
  int qd = 5;        ///< 5 joint rates
  int qdd = -1;      ///< 5 accelerations (piecewise_linear)
  int qd_prev = -1;  ///< previous knot's rates (adams_bashforth)
  int v_prev = -1;   ///< previous interval's acceleration (adams_bashforth)
};

/// The quantities a dense refinement row can limit.
enum class LimitedQuantity { q, qd, tau };

/// An extra limit row inside an interval, added by the planner's dense refinement where a limit
/// fails between the knots (docs/planning.md, "Between the knots"): quantity `which` of joint
/// `joint` at fraction `at` (0 < at < 1) of the interval, bounded above (`upper`) or below, the
/// bound tightened by `margin` (physical units, >= 0).
struct RefinementRow {
  LimitedQuantity which = LimitedQuantity::q;
  int joint = 0;
  bool upper = true;
  double at = 0.5;
  double margin = 0;
};

/// The quantity's bounds and the scale that divides its limit rows (1 rad, qd_max, the larger
/// |tau| limit): a row residual of the solver's tolerance is this many physical units.
struct QuantityLimits {
  Vector5 lo, hi, scale;
};
QuantityLimits quantity_limits(const Model& model, LimitedQuantity which);

struct Transcription {
  Model model;  ///< with the task's limit overrides applied
  Task task;
  StateLayout layout;
  double h_scale = 1;                 ///< h = h_scale * u[0]
  Vector5 v_scale = Vector5::Ones();  ///< v = v_scale .* u[1..5]
  optim::Problem problem;
  std::vector<Eigen::VectorXd> warm_start;  ///< controls of the cycloidal warm start
  double warm_start_duration = 0;
  std::vector<int> via_knots;  ///< knot index of each via-point
  /// Per interval (empty: none): the dense refinement's rows, after each stage's other rows.
  std::vector<std::vector<RefinementRow>> refinement_rows;
};

/// Builds the problem (validate_task first; throws InputError for an invalid task).
/// `refinement_rows`: empty, or one list per interval.
Transcription transcribe(const Model& model, const Task& task,
                         const std::vector<std::vector<RefinementRow>>& refinement_rows = {});

/// Controls reproducing a previous plan's knots (same N and discretisation).
std::vector<Eigen::VectorXd> controls_from_knots(const Transcription& tr, const std::vector<Knot>& knots);

/// The knots of a solution (t, h, q, qd, qdd, tau, base, world pose).
std::vector<Knot> knots_from_solution(const Transcription& tr, const std::vector<Eigen::VectorXd>& xs,
                                      const std::vector<Eigen::VectorXd>& us);

/// Interpolated state at fraction s in [0, 1] of interval k (exact for the discretisation).
struct IntervalState {
  Vector5 q, qd, qdd, qddd;
};
IntervalState interval_state(Discretisation d, const Knot& a, const Knot& b, double s);

}  // namespace mpm::planning
