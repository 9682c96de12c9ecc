// Our augmented Lagrangian solver on robot-free problems with paper solutions
// (tests/toy_problems.hpp): both inner solvers, KKT points and multipliers, honest statuses,
// the adjoint gradient against finite differences, and no allocation inside a solve.
#include <gtest/gtest.h>

#include "count_mallocs.hpp"  // Eigen's heap goes through malloc, not operator new: count malloc
#include "mpm/optim/augmented_lagrangian.hpp"
#include "toy_problems.hpp"

namespace {

using namespace mpm::optim;
using namespace mpm_test::toy;

AlSettings settings(InnerSolver inner) {
  AlSettings s;
  s.inner = inner;
  s.tol_feasibility = 1e-7;
  s.tol_stationarity = 1e-7;
  s.max_iterations = 20000;
  return s;
}

class BothInner : public ::testing::TestWithParam<InnerSolver> {};

// Newton only: L-BFGS-B stalls on this problem once the penalty grows (docs/planning.md).
TEST(AugmentedLagrangian, MinimumTimeDoubleIntegratorMatchesTheBangBangTime) {
  for (double v_max : {kInf, 0.8}) {
    MinTimeOptions o;
    o.v_max = v_max;
    const Problem p = min_time_problem(o);
    const double T_star = min_time_analytic(o);
    const SolverResults r =
        solve_augmented_lagrangian(p, min_time_warm_start(o, 1.5 * T_star), settings(InnerSolver::newton));
    ASSERT_EQ(r.status, Status::converged) << "v_max " << v_max << ": " << r.message;
    EXPECT_NEAR(r.objective, T_star, 1e-6 * T_star) << "v_max " << v_max;
    EXPECT_LE(r.feasibility, 1e-7);
    // The terminal state is the target (re-checked from the returned states, not the solver's word).
    EXPECT_LE((r.xs.back() - o.target).cwiseAbs().maxCoeff(), 1e-7);
  }
}

// The per-outer cap on the inner iterations (the guard against saddle tails): each outer
// iteration stops at the cap, the outer loop goes on (multipliers or penalty), and the solve
// still reaches the same optimum.
TEST(AugmentedLagrangian, InnerIterationsPerOuterCapStillConvergesToTheOptimum) {
  MinTimeOptions o;
  o.v_max = 0.8;
  const Problem p = min_time_problem(o);
  const double T_star = min_time_analytic(o);
  const auto most_inner_in_one_outer = [](const SolverResults& r) {
    int most = 0, before = 0;
    for (const auto& h : r.history) {
      most = std::max(most, h.inner - before);
      before = h.inner;
    }
    return most;
  };
  AlSettings s = settings(InnerSolver::newton);
  s.max_inner_per_outer = 0;
  const SolverResults free = solve_augmented_lagrangian(p, min_time_warm_start(o, 1.5 * T_star), s);
  ASSERT_EQ(free.status, Status::converged) << free.message;
  constexpr int kCap = 30;
  ASSERT_GT(most_inner_in_one_outer(free), kCap) << "the cap would not bind: choose a smaller one";
  s.max_inner_per_outer = kCap;
  const SolverResults capped = solve_augmented_lagrangian(p, min_time_warm_start(o, 1.5 * T_star), s);
  ASSERT_EQ(capped.status, Status::converged) << capped.message;
  EXPECT_LE(most_inner_in_one_outer(capped), kCap);
  EXPECT_GT(capped.outer_iterations, free.outer_iterations);
  EXPECT_NEAR(capped.objective, T_star, 1e-6 * T_star);
  EXPECT_LE((capped.xs.back() - o.target).cwiseAbs().maxCoeff(), 1e-7);
}

TEST_P(BothInner, BoxLqrReachesTheKktPointWithItsMultipliers) {
  const BoxLqrSolution sol = box_lqr_solution();
  for (bool rows : {false, true}) {
    const Problem p = box_lqr_problem(rows);
    const SolverResults r = solve_augmented_lagrangian(p, box_lqr_warm_start(), settings(GetParam()));
    ASSERT_EQ(r.status, Status::converged) << r.message;
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(r.us[k][0], sol.u[k], 1e-6) << "stage " << k;
    EXPECT_NEAR(r.objective, sol.objective, 1e-6);  // feasibility 1e-7 times |nu| = 0.8
    // Multipliers: the terminal equality's and, with the box as rows, the active rows'.
    EXPECT_NEAR(r.multipliers.back()[0], sol.terminal_multiplier, 1e-4);
    if (rows) {
      for (int k = 0; k < 4; ++k) {
        EXPECT_NEAR(r.multipliers[k][0], sol.row_multipliers[k].first, 1e-4) << k;
        EXPECT_NEAR(r.multipliers[k][1], sol.row_multipliers[k].second, 1e-4) << k;
      }
    }
  }
}

TEST_P(BothInner, UnreachableTargetIsNeverConverged) {
  const MinTimeOptions o = unreachable_min_time();
  const Problem p = min_time_problem(o);
  AlSettings s = settings(GetParam());
  s.time_limit_s = 20;
  const SolverResults r = solve_augmented_lagrangian(p, min_time_warm_start(o, 1.0), s);
  EXPECT_NE(r.status, Status::converged);
  EXPECT_GT(r.feasibility, 1e-3);
  if (r.status == Status::infeasible) {
    EXPECT_FALSE(r.worst_constraint.empty());
  }
}

// A target that the horizon cannot reach (N h_max too short) has a violation that no penalty
// removes. Raising the penalty then only inflates the multipliers: the solve stops as
// `infeasible` once two increases in a row failed to halve the violation, long before the
// penalty cap, at (nearly) the same violation as a solve that runs to the cap.
TEST(AugmentedLagrangian, StagnantViolationStopsAsInfeasibleBeforeThePenaltyCap) {
  const MinTimeOptions o = unreachable_min_time();
  const Problem p = min_time_problem(o);
  AlSettings s = settings(InnerSolver::newton);
  s.stagnant_penalty_increases = 0;
  const SolverResults to_cap = solve_augmented_lagrangian(p, min_time_warm_start(o, 1.0), s);
  ASSERT_EQ(to_cap.status, Status::infeasible) << to_cap.message;
  EXPECT_GT(to_cap.penalty, s.penalty_max);
  s.stagnant_penalty_increases = 2;
  const SolverResults early = solve_augmented_lagrangian(p, min_time_warm_start(o, 1.0), s);
  ASSERT_EQ(early.status, Status::infeasible) << early.message;
  EXPECT_LT(early.penalty, 1e-3 * s.penalty_max);
  EXPECT_LT(early.outer_iterations, to_cap.outer_iterations);
  EXPECT_NE(early.message.find("did not halve over 2 penalty increases in a row (a local minimiser"), std::string::npos)
      << early.message;
  EXPECT_FALSE(early.worst_constraint.empty());
  EXPECT_GT(early.feasibility, 1e-3);
  EXPECT_LT(early.feasibility, 1.1 * to_cap.feasibility);
}

// A stage whose transition curvature makes Q_uu indefinite beyond any Levenberg–Marquardt term
// (-1e14 against a cap of 1e12), with finite values everywhere: the Newton step finds no
// descent. That is a stall of a finite iterate, which the outer loop handles, not a NaN.
TEST(AugmentedLagrangian, NewtonStepWithoutDescentIsAStallNotANumericalError) {
  class HugelyIndefinite final : public StageModel {
   public:
    explicit HugelyIndefinite(int k) : StageModel(1, 1, 0, 0), lqr_(1, kInf, false, k) {}
    void calc(StageData& d, const VecRef& x, const VecRef& u) const override { lqr_.calc(d, x, u); }
    void calc_diff(StageData& d, const VecRef& x, const VecRef& u) const override { lqr_.calc_diff(d, x, u); }
    void add_transition_hessian(StageData&, const VecRef&, const VecRef&, const VecRef&, MatrixXd& Hzz) const override {
      Hzz(1, 1) -= 1e14;
    }

   private:
    BoxLqrStage lqr_;
  };
  Problem p;
  p.x0 = VectorXd::Constant(1, 1.0);
  for (int k = 0; k < 4; ++k) p.stages.push_back(std::make_shared<HugelyIndefinite>(k));
  p.terminal = std::make_shared<TargetTerminal>(VectorXd::Zero(1));
  const SolverResults r = solve_augmented_lagrangian(p, box_lqr_warm_start(), settings(InnerSolver::newton));
  EXPECT_NE(r.status, Status::numerical_error) << r.message;
  EXPECT_NE(r.status, Status::converged) << r.message;
  for (const auto& u : r.us) EXPECT_EQ(u[0], 0.0);  // no step was taken: the start stands
  EXPECT_NEAR(r.feasibility, 1.0, 1e-12);           // x_N = 1, the target 0
  // It ends at the stagnation stop, which says that no step was taken (not "a local minimiser").
  EXPECT_NE(r.message.find("the inner solver took no step"), std::string::npos) << r.message;
}

TEST_P(BothInner, IterationCapIsReportedAsSuch) {
  MinTimeOptions o;
  const Problem p = min_time_problem(o);
  AlSettings s = settings(GetParam());
  s.max_iterations = 2;
  const SolverResults r = solve_augmented_lagrangian(p, min_time_warm_start(o, 3.0), s);
  EXPECT_EQ(r.status, Status::max_iterations);
  EXPECT_LE(r.inner_iterations, 2 + 40);  // L-BFGS-B counts in whole calls
}

INSTANTIATE_TEST_SUITE_P(Inner, BothInner, ::testing::Values(InnerSolver::newton, InnerSolver::lbfgs),
                         [](const auto& info) { return std::string(to_string(info.param)); });

TEST(AugmentedLagrangian, AdjointGradientMatchesFiniteDifferences) {
  MinTimeOptions o;
  o.v_max = 0.8;
  o.energy_weight = 0.3;
  const Problem p = min_time_problem(o);
  AlSolver solver;
  solver.setup(p, settings(InnerSolver::lbfgs));  // bounds exact: the AL has no bound terms
  std::vector<VectorXd> mult;
  std::srand(7);
  for (const auto& s : p.stages) mult.push_back(VectorXd::Random(s->nc()).cwiseAbs());
  mult.push_back(VectorXd::Random(p.terminal->nc()));
  solver.set_multipliers(mult, 3.0);
  std::vector<VectorXd> us = min_time_warm_start(o, 2.5), g;
  for (auto& u : us) u += 0.05 * VectorXd::Random(u.size());
  solver.al_value_and_gradient(us, &g);
  double worst = 0;
  for (size_t k = 0; k < us.size(); ++k)
    for (int j = 0; j < us[k].size(); ++j) {
      const double e = 1e-6;
      auto up = us, um = us;
      up[k][j] += e;
      um[k][j] -= e;
      const double fd =
          (solver.al_value_and_gradient(up, nullptr) - solver.al_value_and_gradient(um, nullptr)) / (2 * e);
      worst = std::max(worst, std::abs(fd - g[k][j]) / std::max(1.0, std::abs(fd)));
    }
  EXPECT_LT(worst, 1e-6);
}

// The rate-limited minimum-time problem with a Newton solver set up on it, and its warm start.
struct NewtonOnMinTime {
  MinTimeOptions o = [] {
    MinTimeOptions m;
    m.v_max = 0.8;
    return m;
  }();
  Problem p = min_time_problem(o);
  AlSolver solver;
  std::vector<VectorXd> us0 = min_time_warm_start(o, 1.5 * min_time_analytic(o));
  NewtonOnMinTime() { solver.setup(p, settings(InnerSolver::newton)); }
};

TEST(AugmentedLagrangian, NewtonSolveAllocatesNothingAfterSetup) {
  NewtonOnMinTime t;
  AlSolver& solver = t.solver;
  const std::vector<VectorXd>& us0 = t.us0;
  ASSERT_EQ(solver.solve(us0).status, Status::converged);
  mpm_test::g_mallocs = 0;
  mpm_test::g_counting = true;
  const SolverResults& r = solver.solve(us0);
  mpm_test::g_counting = false;
  EXPECT_EQ(r.status, Status::converged);
  EXPECT_EQ(mpm_test::g_mallocs.load(), 0);
}

// A primal-dual warm start (AlSolver::solve with a previous result's multipliers and penalty)
// from the problem's own solution converges at once to the same point, allocates nothing, and
// duals of the wrong shape are ignored: the solve is then the cold one, bit for bit.
TEST(AugmentedLagrangian, PrimalDualWarmStartFromTheSolutionConvergesAtOnce) {
  NewtonOnMinTime t;
  AlSolver& solver = t.solver;
  const std::vector<VectorXd>& us0 = t.us0;
  const SolverResults cold = solver.solve(us0);
  ASSERT_EQ(cold.status, Status::converged);
  ASSERT_GT(cold.inner_iterations, 20);
  EXPECT_TRUE(solver.duals_fit(cold));
  EXPECT_GT(cold.penalty, 0.0);
  mpm_test::g_mallocs = 0;
  mpm_test::g_counting = true;
  const SolverResults& warm = solver.solve(cold.us, &cold);
  mpm_test::g_counting = false;
  EXPECT_EQ(mpm_test::g_mallocs.load(), 0);
  ASSERT_EQ(warm.status, Status::converged);
  EXPECT_LE(warm.inner_iterations, 3);
  EXPECT_NEAR(warm.objective, cold.objective, 1e-7 * cold.objective);
  for (size_t k = 0; k < cold.us.size(); ++k) EXPECT_LE((warm.us[k] - cold.us[k]).cwiseAbs().maxCoeff(), 1e-5);
  // The same controls without the duals: the outer loop starts over (penalty and multipliers).
  const int warm_iterations = warm.inner_iterations;  // `warm` is the solver's own results()
  const SolverResults primal_only = solver.solve(cold.us);
  EXPECT_GT(primal_only.inner_iterations, warm_iterations);

  SolverResults wrong = cold;
  wrong.multipliers.pop_back();
  EXPECT_FALSE(solver.duals_fit(wrong));
  wrong = cold;
  wrong.penalty = 0;
  EXPECT_FALSE(solver.duals_fit(wrong));
  const SolverResults again = solver.solve(us0, &wrong);
  EXPECT_EQ(again.inner_iterations, cold.inner_iterations);
  for (size_t k = 0; k < cold.us.size(); ++k) EXPECT_EQ(again.us[k], cold.us[k]);
}

}  // namespace
