#pragma once
/// \file
/// General-purpose NLP solvers on the same optim::Problem, for the race against our augmented
/// Lagrangian (docs/peers.md says what each was given). All return SolverResults with the
/// same meaning of the fields; us/xs are the final iterate.
///
///  - IPOPT, dense (single-shooting) form: variables u_0..u_{N-1}, every stage and terminal
///    constraint as a function of u through the rollout, exact first derivatives (forward
///    sensitivities), limited-memory Hessian.
///  - IPOPT, sparse (multiple-shooting) form: variables (u_0, x_1, u_1, ..., x_N), the transitions
///    as equality "defect" constraints x_{k+1} - f(x_k, u_k) = 0, a sparse Jacobian, a
///    limited-memory Hessian.
///  - NLopt AUGLAG (local L-BFGS inner solver) and SLSQP, on the single-shooting form.
#include "mpm/optim/solver.hpp"

namespace mpm::optim {

enum class IpoptForm { dense, sparse };

/// True if this build has the peer (IPOPT/NLopt found at configure time).
bool have_ipopt();
bool have_nlopt();

SolverResults solve_ipopt(const Problem& problem, const std::vector<VectorXd>& us_init, const SolverSettings& settings,
                          IpoptForm form);

enum class NloptAlgorithm { auglag_lbfgs, slsqp };
SolverResults solve_nlopt(const Problem& problem, const std::vector<VectorXd>& us_init, const SolverSettings& settings,
                          NloptAlgorithm algorithm);

}  // namespace mpm::optim
