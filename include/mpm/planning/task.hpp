#pragma once
/// \file
/// A planning task (SPEC §5): start, goal, via-points, cost weights, discretisation, limit
/// overrides and solver options. Read from YAML by mpm::load_task (io/task_yaml.hpp); the
/// format is documented in docs/task-file.md.
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "mpm/model/data.hpp"

namespace mpm::planning {

/// How the accelerations are parametrised between knots.
enum class Discretisation {
  piecewise_linear,    ///< continuous qdd, constant jerk per interval (|jerk| <= qddd_max); default
  piecewise_constant,  ///< constant qdd per interval (|qdd| <= qdd_max), exact integration
  adams_bashforth,     ///< thesis eq. 7.8: two-step Adams–Bashforth on (q, qd), constant qdd
};
const char* to_string(Discretisation d);
/// The inverse of to_string (the task-file names); nullopt for anything else.
std::optional<Discretisation> discretisation_from_string(const std::string& name);

/// Cost (thesis eq. 6.5): sum_k [tau_k^T U tau_k + w_t + qd_k^T Q qd_k + delta * omega(s_k)] h_k.
struct Weights {
  Vector5 U = Vector5::Ones();  ///< diagonal of U
  double w_t = 1;               ///< weight of time
  Vector5 Q = Vector5::Zero();  ///< diagonal of Q
  double delta = 0;             ///< weight of the singularity measure omega
};

struct Goal {
  enum class Kind { joints, pose };
  Kind kind = Kind::joints;
  Vector5 q = Vector5::Zero();     ///< kind == joints: q_N
  Vector4 pose = Vector4::Zero();  ///< kind == pose: world [x, y, z, phi] of the end-effector
  Vector5 qdd = Vector5::Zero();   ///< final acceleration (piecewise_linear only); qd_N = 0 always
};

struct ViaPoint {
  enum class Kind { joints, position, pose };
  Kind kind = Kind::position;
  Vector5 q = Vector5::Zero();     ///< kind == joints
  Vector4 pose = Vector4::Zero();  ///< world [x, y, z, phi]; position uses x, y, z only
  /// Time at which the via-point is passed (NaN: a free knot, the time is the optimiser's).
  double time = std::numeric_limits<double>::quiet_NaN();
  /// Knot index (1..N-1) carrying the constraint; -1: chosen by the planner (evenly spaced among
  /// the via-points, or in proportion to `time` over the warm start's duration).
  int knot = -1;
  bool timed() const { return std::isfinite(time); }
};

/// Optional overrides of the robot's limits (unset fields keep the robot file's values).
struct LimitOverrides {
  std::optional<Vector5> q_min, q_max, qd_max, qdd_max, qddd_max, tau_min, tau_max;
  std::optional<double> h_min, h_max;
};

/// The most intervals N of a plan (task files, datasets): a solve of 2000 intervals already
/// takes minutes.
inline constexpr int kMaxIntervals = 2000;

/// The names SolverOptions::solver accepts.
inline constexpr const char* kSolverNames[] = {"default",     "newton",       "lbfgs",        "ipopt",
                                               "ipopt-dense", "ipopt-sparse", "nlopt-auglag", "nlopt-slsqp"};
bool is_solver_name(const std::string& name);

struct SolverOptions {
  std::string solver = "default";  ///< default | newton | lbfgs | ipopt | ipopt-dense |
                                   ///< ipopt-sparse | nlopt-auglag | nlopt-slsqp
  double tolerance = 1e-6;         ///< feasibility and stationarity tolerance (scaled rows)
  int max_iterations = 20000;      ///< inner iterations (AL) or NLP iterations (peers)
  double time_limit = 60;          ///< seconds, for the whole plan (dense refinements included)
  bool verbose = false;
  /// Re-solves allowed for limits that fail between the knots: each tightens the offending
  /// intervals' midpoint rows and re-solves from the previous solution (0 = off).
  int dense_refinements = 8;
};

struct Task {
  std::string name;   ///< for messages (the file name when loaded)
  std::string robot;  ///< robot file named by the task (empty: embedded default)
  Vector5 start_q = Vector5::Zero();
  Vector5 start_qd = Vector5::Zero();
  Vector5 start_qdd = Vector5::Zero();  ///< piecewise_linear only
  BasePose start_base;
  Goal goal;
  std::vector<ViaPoint> via_points;
  Weights weights;
  int N = 50;
  Discretisation discretisation = Discretisation::piecewise_linear;
  LimitOverrides limits;
  double manipulability_min = 0;  ///< floor on sqrt(det J J^T) at every knot (0: off)
  SolverOptions solver;
};

/// The thesis's start/target (Sec. 7.5) with the given weights.
Task thesis_task(const Weights& weights, int N = 50);

/// The thesis's three planning cases (7.5). Case 3 scales time and energy by the single-objective
/// optima (docs/planning.md): w_t = 1/T*, U = I/E*.
enum class ThesisCase { min_time = 1, min_energy = 2, time_energy = 3 };
Task thesis_case(ThesisCase c, int N = 50);

/// The model with the task's limit overrides applied.
Model apply_limit_overrides(const Model& model, const Task& task);

/// Semantic checks against a (resolved, overridden) model: start inside the limits, the goal and
/// via-points reachable and inside the limits, N >= 2, weights finite and non-negative,
/// h_min <= h_max, knots in range. Throws InputError naming the task key and the reason.
void validate_task(const Model& model, const Task& task);

}  // namespace mpm::planning
