#pragma once
/// \file
/// Our solver: the augmented Lagrangian method with PHR terms for equalities and inequalities
/// (thesis eq. 7.2; Hestenes, Powell, Rockafellar) and the LANCELOT outer loop (Conn, Gould &
/// Toint 1991; Nocedal & Wright alg. 17.4), with two inner solvers on the same AL function:
///  - lbfgs:  bound-constrained L-BFGS-B (LBFGS++) over u with the gradient from the backward
///            co-state (adjoint) sweep — the thesis's method;
///  - newton: a Gauss–Newton step of the AL computed by a backward Riccati recursion over the
///            stages (iLQR/DDP-like, as in ALTRO / aligator), forward rollout with feedback and
///            an Armijo line search; cost linear in N. Bounds on u enter the AL as inequalities.
#include <memory>

#include "mpm/optim/solver.hpp"

namespace mpm::optim {

enum class InnerSolver { newton, lbfgs };
const char* to_string(InnerSolver s);

/// The outer loop's parameters (defaults follow Nocedal & Wright alg. 17.4).
struct AlSettings : SolverSettings {
  InnerSolver inner = InnerSolver::newton;
  double penalty_initial = 10;          ///< rho_0
  double penalty_factor = 10;           ///< rho <- factor * rho when feasibility did not improve enough
  double penalty_max = 1e9;             ///< beyond this the problem is declared infeasible
  double eta_initial_exponent = 0.1;    ///< eta_0 = 1/rho^0.1 (feasibility target)
  double eta_exponent_success = 0.9;    ///< eta <- eta / rho^0.9 after a multiplier update
  double omega_exponent_success = 1.0;  ///< omega <- omega / rho after a multiplier update
  int max_outer_iterations = 200;
  /// newton: inner iterations of one outer iteration at most (0 = no cap). Past it, the outer
  /// loop goes on as after an inner solve to its target: multipliers updated if the violation
  /// is within eta, the penalty raised otherwise. A guard against the saddle tails of the AL
  /// subproblem (docs/planning.md), which can take thousands of iterations at one penalty.
  int max_inner_per_outer = 2000;
  /// Stop with `infeasible` after this many penalty increases in a row that each failed to
  /// halve the violation (0 = off, run to penalty_max): the iterate is then at a local minimiser
  /// of the violation, where raising the penalty only inflates the multipliers. Such a point
  /// need not mean the problem has no feasible point (another start may find one); the message
  /// says so.
  int stagnant_penalty_increases = 2;
  int lbfgs_memory = 10;
  double newton_regularization = 1e-8;  ///< initial Levenberg–Marquardt term on Q_uu
  /// newton: add the transition's second derivatives weighted by the value gradient (DDP) where
  /// the stage provides them; false gives the Gauss–Newton (iLQR) step.
  bool second_order_dynamics = true;
  /// newton: passes of the primal-dual active-set search for the rows active at the step
  /// (1 = the plain Gauss–Newton step on the current active set).
  int newton_active_set_passes = 8;
  /// newton: when the full step is accepted, try 2, 4, ... up to this factor times it while the
  /// merit keeps falling (near saddles of the AL the regularised step is short); 1 = off.
  double newton_step_extension = 8;
};

/// Scratch and per-stage data, sized once by setup(); solve() allocates nothing after that.
class AlSolver {
 public:
  AlSolver();
  ~AlSolver();
  AlSolver(AlSolver&&) noexcept;
  AlSolver& operator=(AlSolver&&) noexcept;

  void setup(const Problem& problem, const AlSettings& settings);
  /// Solves from the initial controls us_init (N entries); writes into results(). With `duals`
  /// (a previous AL result of a problem with the same rows, e.g. the neighbouring point of a
  /// sweep), the outer loop also starts from its multipliers and penalty instead of zero and
  /// penalty_initial: a primal-dual warm start (docs/planning.md). Duals whose sizes do not
  /// match the problem's are ignored (a cold start of the dual side).
  const SolverResults& solve(const std::vector<VectorXd>& us_init, const SolverResults* duals = nullptr);
  /// Whether `duals` fits this problem's rows (what solve() checks before using them).
  bool duals_fit(const SolverResults& duals) const;
  const SolverResults& results() const;
  /// Allocation-free re-solve from the current results (for the no-allocation test).
  const SolverResults& resolve_in_place();

  /// The AL merit of the current multipliers/penalty at us and its gradient by the adjoint sweep
  /// (exposed for the finite-difference test of the transcription's gradient).
  double al_value_and_gradient(const std::vector<VectorXd>& us, std::vector<VectorXd>* gradient);
  /// Sets multipliers (per stage nc vectors + terminal) and penalty for al_value_and_gradient.
  void set_multipliers(const std::vector<VectorXd>& multipliers, double penalty);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One-shot convenience: setup + solve.
SolverResults solve_augmented_lagrangian(const Problem& problem, const std::vector<VectorXd>& us_init,
                                         const AlSettings& settings, const SolverResults* duals = nullptr);

}  // namespace mpm::optim
