// Single- and multiple-shooting views of an optim::Problem for the peer solvers (helper-owned).
#include "mpm/optim/problem.hpp"
