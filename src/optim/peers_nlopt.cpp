// NLopt on an optim::Problem, single-shooting form of shooting.hpp: AUGLAG with an L-BFGS
// inner solver, and SLSQP. docs/peers.md lists what NLopt is given.
#include <nlopt.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <new>
#include <stdexcept>
#include <string>

#include "mpm/optim/peers.hpp"
#include "mpm/optim/shooting.hpp"

namespace mpm::optim {

bool have_nlopt() { return true; }

namespace {

using Clock = std::chrono::steady_clock;

struct Context {
  SingleShooting& view;
  long objective_evals = 0;
  bool nonfinite = false;
};

// A non-finite value anywhere stops NLopt (it has no way to reject a trial point).
[[noreturn]] void stop_nonfinite(Context& c) {
  c.nonfinite = true;
  throw nlopt::forced_stop();
}

double objective(unsigned, const double* x, double* grad, void* data) {
  Context& c = *static_cast<Context*>(data);
  ++c.objective_evals;
  if (!c.view.evaluate(x)) stop_nonfinite(c);
  if (grad && !c.view.gradient(x, grad)) stop_nonfinite(c);
  return c.view.objective();
}

template <bool Equalities>
void constraints(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  Context& c = *static_cast<Context*>(data);
  if (!c.view.evaluate(x)) stop_nonfinite(c);
  const std::vector<int>& rows = Equalities ? c.view.equality_rows() : c.view.inequality_rows();
  const VectorXd& values = c.view.constraints();
  for (unsigned i = 0; i < m; ++i) result[i] = values[rows[i]];
  if (!grad) return;
  if (!c.view.jacobian(x)) stop_nonfinite(c);
  const MatrixXd& J = c.view.jacobian_matrix();
  for (unsigned i = 0; i < m; ++i)
    for (unsigned j = 0; j < n; ++j) grad[i * n + j] = J(rows[i], j);  // row-major m x n
}

const char* result_name(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "SUCCESS";
    case nlopt::STOPVAL_REACHED: return "STOPVAL_REACHED";
    case nlopt::FTOL_REACHED: return "FTOL_REACHED";
    case nlopt::XTOL_REACHED: return "XTOL_REACHED";
    case nlopt::MAXEVAL_REACHED: return "MAXEVAL_REACHED";
    case nlopt::MAXTIME_REACHED: return "MAXTIME_REACHED";
    default: return "?";
  }
}

}  // namespace

SolverResults solve_nlopt(const Problem& problem, const std::vector<VectorXd>& us_init, const SolverSettings& settings,
                          NloptAlgorithm algorithm) {
  const auto t0 = Clock::now();
  problem.check();
  const int N = problem.horizon();
  if (static_cast<int>(us_init.size()) != N)
    throw std::invalid_argument("solve_nlopt: us_init has " + std::to_string(us_init.size()) +
                                " entries, the problem has " + std::to_string(N) + " stages");
  SingleShooting view(problem);
  const unsigned n = static_cast<unsigned>(view.n());
  Context ctx{view};

  std::vector<double> lo(n), hi(n), z(n);
  view.bounds(lo.data(), hi.data());
  view.pack(us_init, z.data());
  for (unsigned j = 0; j < n; ++j) z[j] = std::min(std::max(z[j], lo[j]), hi[j]);  // start inside the box

  const bool auglag = algorithm == NloptAlgorithm::auglag_lbfgs;
  const char* name = auglag ? "NLopt AUGLAG/LBFGS" : "NLopt SLSQP";
  nlopt::opt opt(auglag ? nlopt::AUGLAG : nlopt::LD_SLSQP, n);
  opt.set_lower_bounds(lo);
  opt.set_upper_bounds(hi);
  opt.set_min_objective(objective, &ctx);
  const auto n_eq = view.equality_rows().size(), n_in = view.inequality_rows().size();
  if (n_eq > 0)
    opt.add_equality_mconstraint(constraints<true>, &ctx, std::vector<double>(n_eq, settings.tol_feasibility));
  if (n_in > 0)
    opt.add_inequality_mconstraint(constraints<false>, &ctx, std::vector<double>(n_in, settings.tol_feasibility));
  opt.set_ftol_rel(1e-10);
  opt.set_xtol_rel(1e-10);
  opt.set_maxeval(std::max(1, settings.max_iterations));  // NLopt counts evaluations, not iterations
  // NLopt reads maxtime <= 0 as "no limit".
  opt.set_maxtime(std::isfinite(settings.time_limit_s) ? std::max(settings.time_limit_s, 1e-6) : 0.0);
  if (auglag) {
    nlopt::opt local(nlopt::LD_LBFGS, n);
    local.set_ftol_rel(1e-10);
    local.set_xtol_rel(1e-10);
    local.set_vector_storage(10);
    opt.set_local_optimizer(local);
  }

  SolverResults r;
  double f = 0;
  std::string outcome;
  enum class Ending { tolerance, roundoff, maxeval, maxtime, nonfinite, failure } ending = Ending::failure;
  try {
    const nlopt::result res = opt.optimize(z, f);
    outcome = result_name(res);
    if (res == nlopt::MAXEVAL_REACHED)
      ending = Ending::maxeval;
    else if (res == nlopt::MAXTIME_REACHED)
      ending = Ending::maxtime;
    else
      ending = Ending::tolerance;  // SUCCESS, STOPVAL, FTOL, XTOL
  } catch (const nlopt::roundoff_limited&) {
    outcome = "ROUNDOFF_LIMITED";
    ending = Ending::roundoff;
  } catch (const nlopt::forced_stop&) {
    outcome = ctx.nonfinite ? "FORCED_STOP (a non-finite value at an evaluated point)" : "FORCED_STOP";
    ending = Ending::nonfinite;
  } catch (const std::bad_alloc&) {
    outcome = "OUT_OF_MEMORY";
  } catch (const std::invalid_argument& e) {  // INVALID_ARGS
    outcome = std::string("INVALID_ARGS: ") + e.what();
  } catch (const std::runtime_error& e) {
    // NLOPT_FAILURE. With AUGLAG this is mostly the inner L-BFGS ending in a failed line search
    // (Luksan's iterm -10) once the subproblem is solved as far as rounding allows: judged like
    // ROUNDOFF_LIMITED, by the feasibility of the point NLopt returns.
    outcome = std::string("FAILURE (") + e.what() + ")";
    ending = Ending::roundoff;
  }
  // AUGLAG's inner L-BFGS can turn our forced stop into a plain FAILURE: a non-finite value seen
  // at any evaluated point ends the solve as a numerical error, whatever NLopt called it.
  if (ctx.nonfinite && ending != Ending::nonfinite) {
    outcome += " after a non-finite value at an evaluated point";
    ending = Ending::nonfinite;
  }

  std::vector<VectorXd> us = us_init;
  view.unpack(z.data(), us);
  const bool finite = finish_peer_results(problem, us, nullptr, r);
  const bool feasible = finite && r.feasibility <= settings.tol_feasibility;
  r.outer_iterations = 0;  // AUGLAG's outer loop is not visible
  r.inner_iterations = static_cast<int>(ctx.objective_evals);
  r.function_evaluations = static_cast<int>(view.value_evaluations());
  r.message = std::string(name) + ": " + outcome;
  char buf[160];
  switch (ending) {
    case Ending::tolerance:
      r.status = feasible ? Status::converged : Status::infeasible;
      if (!feasible) {
        std::snprintf(buf, sizeof buf, "; stopped at a point violating the constraints by %.3g", r.feasibility);
        r.message += buf;
      }
      break;
    case Ending::roundoff:
      r.status = feasible ? Status::converged : Status::numerical_error;
      if (feasible) r.message += "; the returned point is feasible within tol_feasibility";
      break;
    case Ending::maxeval: r.status = Status::max_iterations; break;
    case Ending::maxtime: r.status = Status::time_limit; break;
    case Ending::nonfinite:
    case Ending::failure: r.status = Status::numerical_error; break;
  }
  r.solve_time_ms = 1e3 * std::chrono::duration<double>(Clock::now() - t0).count();
  if (settings.verbose) {
    char line[320];
    std::snprintf(
        line, sizeof line, "%s: %ld objective evaluations, %d rollouts, objective %.10g, violation %.3g, %.1f ms",
        r.message.c_str(), ctx.objective_evals, r.function_evaluations, r.objective, r.feasibility, r.solve_time_ms);
    if (settings.log)
      settings.log(line);
    else
      std::cerr << line << '\n';
  }
  return r;
}

}  // namespace mpm::optim
