#pragma once
/// \file
/// What every solver of an optim::Problem returns, and the settings they share, so the
/// augmented Lagrangian (ours) and the peers (IPOPT, NLopt) are called and compared alike.
#include <functional>
#include <string>
#include <vector>

#include "mpm/optim/problem.hpp"

namespace mpm::optim {

enum class Status {
  converged,        ///< first-order KKT measures within tolerance
  max_iterations,   ///< iteration cap reached first
  infeasible,       ///< the constraints could not be satisfied (penalty at its cap, or a
                    ///< stationary point of the infeasibility)
  time_limit,       ///< wall-clock cap reached first
  numerical_error,  ///< a NaN/Inf appeared, or the inner solver could not make progress
};
const char* to_string(Status s);

/// One line of the per-iteration log (one per outer iteration of the AL; peers may log less).
struct IterationLog {
  int outer = 0;
  int inner = 0;               ///< inner iterations so far (cumulative)
  double objective = 0;        ///< cost sum at the iterate
  double feasibility = 0;      ///< max constraint violation (inequalities: max(0, c); bounds included)
  double stationarity = 0;     ///< inf-norm of the projected gradient of the Lagrangian wrt u
  double complementarity = 0;  ///< max |lambda_i * c_i| over inequalities
  double penalty = 0;          ///< rho
};

/// Options common to all solvers. Tolerances are on the problem's (scaled) constraint rows.
struct SolverSettings {
  double tol_feasibility = 1e-6;
  double tol_stationarity = 1e-6;
  int max_iterations = 3000;  ///< inner iterations in total (AL), or NLP iterations (peers)
  double time_limit_s = 30;
  bool verbose = false;
  std::function<void(const std::string&)> log;  ///< where verbose lines go (default: stderr)
};

struct SolverResults {
  Status status = Status::numerical_error;
  std::vector<VectorXd> us;           ///< controls, N entries
  std::vector<VectorXd> xs;           ///< states, N+1 entries (rolled out from x0)
  std::vector<VectorXd> multipliers;  ///< per stage constraint multipliers (+ terminal last)
  /// Multipliers of the control bounds per stage (lower, upper; the AL's, where the bounds are
  /// rows of the AL; empty for the peers), and the final penalty rho (AL; 0 for the peers):
  /// with `multipliers` what a primal-dual warm start of the AL needs (AlSolver::solve).
  std::vector<VectorXd> bound_multipliers_lower, bound_multipliers_upper;
  double penalty = 0;
  double objective = 0;  ///< sum of stage costs + terminal cost
  double feasibility = 0;
  double stationarity = 0;
  double complementarity = 0;
  int outer_iterations = 0;
  int inner_iterations = 0;  ///< inner iterations (AL) or NLP iterations (peers)
  int function_evaluations = 0;
  double solve_time_ms = 0;
  std::string worst_constraint;  ///< name of the most violated constraint row (if any)
  std::string message;
  std::vector<IterationLog> history;
};

/// Max constraint violation of a rolled-out trajectory (bounds on u included) and the name of
/// the worst row.
double max_violation(const Problem& problem, const std::vector<VectorXd>& us,
                     const std::vector<std::unique_ptr<StageData>>& datas, const TerminalData& terminal_data,
                     std::string* worst = nullptr);

}  // namespace mpm::optim
