// Failure behaviour of every solver of an optim::Problem (ours with both inner solvers, IPOPT
// dense and sparse, NLopt AUGLAG and SLSQP), issue 9 item 6: a NaN or an infinity that appears in
// the middle of a solve (not only at the start) is reported as numerical_error and never handed
// back as a trajectory; iteration and time caps end a solve that would otherwise run on, and say
// so. The problems are the toy double integrators of toy_problems.hpp, wrapped in a stage that
// starts returning non-finite values after a given number of evaluations.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "mpm/optim/augmented_lagrangian.hpp"
#include "mpm/optim/peers.hpp"
#include "run_solver.hpp"
#include "toy_problems.hpp"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using mpm::optim::Problem;
using mpm::optim::SolverResults;
using mpm::optim::SolverSettings;
using mpm::optim::StageData;
using mpm::optim::StageModel;
using mpm::optim::Status;
using mpm::optim::VecRef;
namespace toy = mpm_test::toy;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Where the poison goes once the evaluation budget is spent.
enum class Poison { cost_nan, state_nan, constraint_inf, jacobian_inf };

const char* poison_name(Poison p) {
  switch (p) {
    case Poison::cost_nan: return "cost_nan";
    case Poison::state_nan: return "state_nan";
    case Poison::constraint_inf: return "constraint_inf";
    case Poison::jacobian_inf: return "jacobian_inf";
  }
  return "?";
}

// A stage that behaves like `inner` for the first `healthy_calls` evaluations shared by all
// stages of the problem (counted in *calls), then poisons its output. The count is shared so that
// the failure starts part-way through a sweep, as a real overflow would.
class PoisonedStage final : public StageModel {
 public:
  PoisonedStage(std::shared_ptr<const StageModel> inner, Poison poison, long healthy_calls,
                std::shared_ptr<std::atomic<long>> calls)
      : StageModel(inner->nx(), inner->nu(), inner->n_eq(), inner->n_in()),
        inner_(std::move(inner)),
        poison_(poison),
        healthy_(healthy_calls),
        calls_(std::move(calls)) {
    u_lower = inner_->u_lower;
    u_upper = inner_->u_upper;
  }
  void calc(StageData& d, const VecRef& x, const VecRef& u) const override {
    inner_->calc(d, x, u);
    if (!poisoned()) return;
    if (poison_ == Poison::cost_nan) d.cost = kNaN;
    if (poison_ == Poison::state_nan) d.x_next[0] = kNaN;
    if (poison_ == Poison::constraint_inf && d.c.size() > 0) d.c[0] = kInf;
  }
  void calc_diff(StageData& d, const VecRef& x, const VecRef& u) const override {
    inner_->calc_diff(d, x, u);
    if (poison_ == Poison::jacobian_inf && poisoned()) {
      d.Fu(0, 0) = kInf;
      d.lu[0] = kInf;
    }
  }
  void add_transition_hessian(StageData& d, const VecRef& x, const VecRef& u, const VecRef& lambda,
                              MatrixXd& Hzz) const override {
    inner_->add_transition_hessian(d, x, u, lambda, Hzz);
  }
  std::string constraint_name(int row) const override { return inner_->constraint_name(row); }

 private:
  // Counts one evaluation; true once the healthy budget is spent (and for ever after).
  bool poisoned() const { return calls_->fetch_add(1) >= healthy_; }

  std::shared_ptr<const StageModel> inner_;
  Poison poison_;
  long healthy_;
  std::shared_ptr<std::atomic<long>> calls_;
};

// The box-constrained LQR of toy_problems.hpp with the box as constraint rows (so that rows
// exist to poison), every stage wrapped; *calls counts the evaluations made.
Problem poisoned_problem(Poison poison, long healthy_calls, std::shared_ptr<std::atomic<long>> calls) {
  Problem p = toy::box_lqr_problem(true);
  for (auto& stage : p.stages) stage = std::make_shared<PoisonedStage>(stage, poison, healthy_calls, calls);
  return p;
}

using Solver = mpm_test::SolverId;
constexpr auto solver_name = mpm_test::solver_id_name;

SolverResults run(Solver s, const Problem& problem, const SolverSettings& settings) {
  return mpm_test::run_solver(s, problem, toy::box_lqr_warm_start(), settings);
}

SolverSettings tight() {
  SolverSettings s;
  s.tol_feasibility = 1e-7;
  s.tol_stationarity = 1e-7;
  s.max_iterations = 5000;
  s.time_limit_s = 60;
  return s;
}

// Whatever a failed solve hands back must not look like a usable answer.
void expect_no_trajectory_passed_off(const SolverResults& r) {
  EXPECT_NE(r.status, Status::converged) << r.message;
  EXPECT_FALSE(r.message.empty()) << "a failed solve says why";
}

class PoisonTest : public ::testing::TestWithParam<std::tuple<Solver, Poison>> {};

// The poison starts half-way through the evaluations the same solver makes on the healthy
// problem: after its first iterations, before it could have converged.
TEST_P(PoisonTest, NonFiniteValueMidSolveIsANumericalError) {
  const auto [solver, poison] = GetParam();
  auto calls = std::make_shared<std::atomic<long>>(0);
  const SolverResults healthy = run(solver, poisoned_problem(poison, std::numeric_limits<long>::max(), calls), tight());
  ASSERT_EQ(healthy.status, Status::converged) << solver_name(solver) << ": " << healthy.message;
  const long healthy_calls = calls->load();
  ASSERT_GE(healthy_calls, 8) << "too few evaluations to poison mid-solve";

  auto calls2 = std::make_shared<std::atomic<long>>(0);
  const SolverResults r = run(solver, poisoned_problem(poison, healthy_calls / 2, calls2), tight());
  EXPECT_EQ(r.status, Status::numerical_error) << solver_name(solver) << ": " << r.message;
  expect_no_trajectory_passed_off(r);
}

INSTANTIATE_TEST_SUITE_P(all, PoisonTest,
                         ::testing::Combine(::testing::Values(Solver::al_newton, Solver::al_lbfgs, Solver::ipopt_dense,
                                                              Solver::ipopt_sparse, Solver::nlopt_auglag,
                                                              Solver::nlopt_slsqp),
                                            ::testing::Values(Poison::cost_nan, Poison::state_nan,
                                                              Poison::constraint_inf, Poison::jacobian_inf)),
                         [](const ::testing::TestParamInfo<std::tuple<Solver, Poison>>& info) {
                           return std::string(solver_name(std::get<0>(info.param))) + "_" +
                                  poison_name(std::get<1>(info.param));
                         });

class CapTest : public ::testing::TestWithParam<Solver> {};

// Every solver needs more than 2 iterations on this problem at these tolerances; the caps end
// the solve early and the status says which cap.
TEST_P(CapTest, IterationCapEndsTheSolveAndIsReported) {
  SolverSettings s = tight();
  s.max_iterations = 2;
  const SolverResults r = run(GetParam(), toy::box_lqr_problem(true), s);
  EXPECT_EQ(r.status, Status::max_iterations) << r.message;
}

TEST_P(CapTest, TimeCapEndsTheSolveAndIsReported) {
  SolverSettings s = tight();
  s.time_limit_s = 1e-9;
  const SolverResults r = run(GetParam(), toy::box_lqr_problem(true), s);
  EXPECT_EQ(r.status, Status::time_limit) << r.message;
}

INSTANTIATE_TEST_SUITE_P(all, CapTest,
                         ::testing::Values(Solver::al_newton, Solver::al_lbfgs, Solver::ipopt_dense,
                                           Solver::ipopt_sparse, Solver::nlopt_auglag, Solver::nlopt_slsqp),
                         [](const ::testing::TestParamInfo<Solver>& info) { return solver_name(info.param); });

}  // namespace
