// IPOPT on an optim::Problem (dense and sparse forms). Stub until implemented.
#include <stdexcept>

#include "mpm/optim/peers.hpp"

namespace mpm::optim {
bool have_ipopt() { return false; }
SolverResults solve_ipopt(const Problem&, const std::vector<VectorXd>&, const SolverSettings&, IpoptForm) {
  throw std::runtime_error("IPOPT peer not implemented yet");
}
}  // namespace mpm::optim
