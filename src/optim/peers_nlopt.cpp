// NLopt on an optim::Problem (AUGLAG+LBFGS, SLSQP). Stub until implemented.
#include <stdexcept>

#include "mpm/optim/peers.hpp"

namespace mpm::optim {
bool have_nlopt() { return false; }
SolverResults solve_nlopt(const Problem&, const std::vector<VectorXd>&, const SolverSettings&, NloptAlgorithm) {
  throw std::runtime_error("NLopt peer not implemented yet");
}
}  // namespace mpm::optim
