#pragma once
/// \file
/// One switch over every solver of optim/ (ours and the peers), for the tests that run the same
/// problem through each of them.
#include <Eigen/Dense>
#include <ostream>
#include <vector>

#include "mpm/optim/augmented_lagrangian.hpp"
#include "mpm/optim/peers.hpp"

namespace mpm_test {

enum class SolverId { al_newton, al_lbfgs, ipopt_dense, ipopt_sparse, nlopt_auglag, nlopt_slsqp };

// The name as a test-name suffix (letters, digits and '_' only).
inline const char* solver_id_name(SolverId s) {
  switch (s) {
    case SolverId::al_newton: return "al_newton";
    case SolverId::al_lbfgs: return "al_lbfgs";
    case SolverId::ipopt_dense: return "ipopt_dense";
    case SolverId::ipopt_sparse: return "ipopt_sparse";
    case SolverId::nlopt_auglag: return "nlopt_auglag";
    case SolverId::nlopt_slsqp: return "nlopt_slsqp";
  }
  return "unknown";
}

// For GoogleTest's messages about a parameterised test (found by argument-dependent lookup).
inline void PrintTo(SolverId s, std::ostream* os) { *os << solver_id_name(s); }

// Settings that are not SolverSettings' own (the AL's inner solver) are taken from the id; the
// AL's other settings keep their defaults.
inline mpm::optim::SolverResults run_solver(SolverId s, const mpm::optim::Problem& problem,
                                            const std::vector<Eigen::VectorXd>& us0,
                                            const mpm::optim::SolverSettings& settings) {
  using namespace mpm::optim;
  switch (s) {
    case SolverId::al_newton:
    case SolverId::al_lbfgs: {
      AlSettings a;
      static_cast<SolverSettings&>(a) = settings;
      a.inner = s == SolverId::al_newton ? InnerSolver::newton : InnerSolver::lbfgs;
      return solve_augmented_lagrangian(problem, us0, a);
    }
    case SolverId::ipopt_dense: return solve_ipopt(problem, us0, settings, IpoptForm::dense);
    case SolverId::ipopt_sparse: return solve_ipopt(problem, us0, settings, IpoptForm::sparse);
    case SolverId::nlopt_auglag: return solve_nlopt(problem, us0, settings, NloptAlgorithm::auglag_lbfgs);
    case SolverId::nlopt_slsqp: return solve_nlopt(problem, us0, settings, NloptAlgorithm::slsqp);
  }
  return {};
}

}  // namespace mpm_test
