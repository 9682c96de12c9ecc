// The peers' problem views (single/multiple shooting) against finite differences, and the peer
// solvers (IPOPT dense/sparse, NLopt AUGLAG/SLSQP) against the paper solutions of the toy
// problems in toy_problems.hpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "mpm/optim/peers.hpp"
#include "mpm/optim/shooting.hpp"
#include "run_solver.hpp"
#include "toy_problems.hpp"

#include "count_mallocs.hpp"  // every heap allocation of the process, Eigen's included

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using mpm::optim::MultipleShooting;
using mpm::optim::SingleShooting;
using mpm::optim::SolverResults;
using mpm::optim::SolverSettings;
using mpm::optim::Status;
namespace toy = mpm_test::toy;

// Central differences of a vector function of z.
MatrixXd fd_jacobian(const std::function<VectorXd(const VectorXd&)>& f, const VectorXd& z, double step = 1e-6) {
  const VectorXd f0 = f(z);
  MatrixXd J(f0.size(), z.size());
  for (int j = 0; j < z.size(); ++j) {
    VectorXd zp = z, zm = z;
    zp[j] += step;
    zm[j] -= step;
    J.col(j) = (f(zp) - f(zm)) / (2 * step);
  }
  return J;
}

toy::MinTimeOptions rich_min_time() {
  toy::MinTimeOptions o;
  o.N = 6;
  o.v_max = 0.8;
  o.energy_weight = 0.3;
  return o;
}

// A point away from the kinks: h in [0.2, 0.6], a in [-0.9, 0.9].
VectorXd random_controls(int N, std::mt19937& gen) {
  std::uniform_real_distribution<double> h(0.2, 0.6), a(-0.9, 0.9);
  VectorXd z(3 * N);
  for (int k = 0; k < N; ++k) z.segment(3 * k, 3) << h(gen), a(gen), a(gen);
  return z;
}

TEST(peersSingleShooting, LayoutFollowsTheStages) {
  const auto o = rich_min_time();
  const auto problem = toy::min_time_problem(o);
  SingleShooting ss(problem);
  EXPECT_EQ(ss.n(), 3 * o.N);
  EXPECT_EQ(ss.m(), 4 * o.N + 4);
  EXPECT_EQ(static_cast<int>(ss.equality_rows().size()), 4);
  EXPECT_EQ(static_cast<int>(ss.inequality_rows().size()), 4 * o.N);
  for (int k = 0; k < o.N; ++k) {
    EXPECT_EQ(ss.var_offset(k), 3 * k);
    EXPECT_EQ(ss.row_offset(k), 4 * k);
  }
  EXPECT_TRUE(ss.is_equality(4 * o.N));
  EXPECT_FALSE(ss.is_equality(0));
  EXPECT_EQ(ss.row_name(4 * 2 + 3), "v2 >= -v_max at knot 3");
  // Lower-triangular blocks: stage k has 4 rows over 3(k+1) columns, the terminal 4 over all.
  int nnz = 0;
  for (int k = 0; k < o.N; ++k) nnz += 4 * 3 * (k + 1);
  nnz += 4 * 3 * o.N;
  EXPECT_EQ(ss.jacobian_nnz(), nnz);
}

TEST(peersSingleShooting, ObjectiveAndConstraintsAreTheRollout) {
  // Hand rollout of the double integrator, independent of the model code.
  const auto o = rich_min_time();
  const auto problem = toy::min_time_problem(o);
  SingleShooting ss(problem);
  std::mt19937 gen(1);
  const VectorXd z = random_controls(o.N, gen);
  ASSERT_TRUE(ss.evaluate(z.data()));
  double p[2] = {0, 0}, v[2] = {0, 0}, cost = 0;
  for (int k = 0; k < o.N; ++k) {
    const double h = z[3 * k];
    cost += h + o.energy_weight * h * (z[3 * k + 1] * z[3 * k + 1] + z[3 * k + 2] * z[3 * k + 2]);
    for (int i = 0; i < 2; ++i) {
      const double a = z[3 * k + 1 + i];
      p[i] += h * v[i] + 0.5 * h * h * a;
      v[i] += h * a;
      EXPECT_NEAR(ss.constraints()[4 * k + 2 * i], v[i] - o.v_max, 1e-14);
      EXPECT_NEAR(ss.constraints()[4 * k + 2 * i + 1], -v[i] - o.v_max, 1e-14);
    }
  }
  EXPECT_NEAR(ss.objective(), cost, 1e-13);
  const int t = 4 * o.N;
  EXPECT_NEAR(ss.constraints()[t + 0], p[0] - 1.0, 1e-14);
  EXPECT_NEAR(ss.constraints()[t + 1], v[0], 1e-14);
  EXPECT_NEAR(ss.constraints()[t + 2], p[1] - 0.5, 1e-14);
  EXPECT_NEAR(ss.constraints()[t + 3], v[1], 1e-14);
}

TEST(peersSingleShooting, GradientMatchesFiniteDifferences) {
  const auto o = rich_min_time();
  const auto problem = toy::min_time_problem(o);
  SingleShooting ss(problem), probe(problem);
  std::mt19937 gen(2);
  for (int trial = 0; trial < 5; ++trial) {
    const VectorXd z = random_controls(o.N, gen);
    VectorXd g(ss.n());
    ASSERT_TRUE(ss.gradient(z.data(), g.data()));
    const MatrixXd fd = fd_jacobian(
        [&](const VectorXd& y) {
          probe.evaluate(y.data());
          return VectorXd::Constant(1, probe.objective());
        },
        z);
    for (int j = 0; j < ss.n(); ++j)
      EXPECT_NEAR(g[j], fd(0, j), 1e-7 * std::max(1.0, std::abs(fd(0, j)))) << "variable " << j;
  }
}

TEST(peersSingleShooting, JacobianMatchesFiniteDifferencesAndIsBlockLowerTriangular) {
  const auto o = rich_min_time();
  const auto problem = toy::min_time_problem(o);
  SingleShooting ss(problem), probe(problem);
  std::mt19937 gen(3);
  for (int trial = 0; trial < 5; ++trial) {
    const VectorXd z = random_controls(o.N, gen);
    ASSERT_TRUE(ss.jacobian(z.data()));
    const MatrixXd& J = ss.jacobian_matrix();
    const MatrixXd fd = fd_jacobian(
        [&](const VectorXd& y) {
          probe.evaluate(y.data());
          return VectorXd(probe.constraints());
        },
        z);
    ASSERT_EQ(J.rows(), fd.rows());
    ASSERT_EQ(J.cols(), fd.cols());
    EXPECT_LT((J - fd).cwiseAbs().maxCoeff(), 1e-7);
    // Rows of stage k do not depend on u_j, j > k (finite differences say so independently).
    for (int k = 0; k + 1 < o.N; ++k)
      EXPECT_EQ(fd.block(4 * k, 3 * (k + 1), 4, 3 * (o.N - k - 1)).cwiseAbs().maxCoeff(), 0.0) << "stage " << k;
    // Triplets reproduce the dense matrix, and cover every non-zero.
    std::vector<int> rows(ss.jacobian_nnz()), cols(ss.jacobian_nnz());
    std::vector<double> vals(ss.jacobian_nnz());
    ss.jacobian_structure(rows.data(), cols.data());
    ss.jacobian_values(vals.data());
    MatrixXd T = MatrixXd::Zero(ss.m(), ss.n());
    for (int e = 0; e < ss.jacobian_nnz(); ++e) T(rows[e], cols[e]) += vals[e];
    EXPECT_EQ((T - J).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_LT((T - fd).cwiseAbs().maxCoeff(), 1e-7);
  }
}

TEST(peersMultipleShooting, LayoutAndDefectsAtTheRollout) {
  const auto o = rich_min_time();
  const auto problem = toy::min_time_problem(o);
  MultipleShooting ms(problem);
  EXPECT_EQ(ms.n(), o.N * (3 + 4));
  EXPECT_EQ(ms.m(), o.N * (4 + 4) + 4);
  EXPECT_EQ(ms.u_offset(0), 0);
  EXPECT_EQ(ms.x_offset(1), 3);
  EXPECT_EQ(ms.u_offset(1), 7);
  EXPECT_EQ(ms.x_offset(o.N), ms.n() - 4);
  for (int k = 0; k < o.N; ++k)
    for (int i = 0; i < 4; ++i) EXPECT_TRUE(ms.is_equality(ms.row_offset(k) + i));
  EXPECT_FALSE(ms.is_equality(ms.row_offset(0) + 4));

  // At the states of the rollout, the defects vanish and the rest equals single shooting.
  std::mt19937 gen(4);
  const VectorXd zu = random_controls(o.N, gen);
  SingleShooting ss(problem);
  ASSERT_TRUE(ss.evaluate(zu.data()));
  VectorXd z(ms.n());
  ms.pack(ss.us(), ss.xs(), z.data());
  ASSERT_TRUE(ms.evaluate(z.data()));
  EXPECT_NEAR(ms.objective(), ss.objective(), 1e-13);
  for (int k = 0; k < o.N; ++k) {
    EXPECT_LT(ms.constraints().segment(ms.row_offset(k), 4).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((ms.constraints().segment(ms.row_offset(k) + 4, 4) - ss.constraints().segment(ss.row_offset(k), 4))
                  .cwiseAbs()
                  .maxCoeff(),
              1e-14);
  }
  EXPECT_LT((ms.constraints().tail(4) - ss.constraints().tail(4)).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(peersMultipleShooting, GradientAndJacobianMatchFiniteDifferences) {
  const auto o = rich_min_time();
  const auto problem = toy::min_time_problem(o);
  MultipleShooting ms(problem), probe(problem);
  std::mt19937 gen(5);
  std::uniform_real_distribution<double> xr(-1, 1);
  for (int trial = 0; trial < 5; ++trial) {
    // Controls in range and states anywhere (not the rollout: the defects are non-zero).
    const VectorXd zu = random_controls(o.N, gen);
    VectorXd z(ms.n());
    for (int k = 0; k < o.N; ++k) {
      z.segment(ms.u_offset(k), 3) = zu.segment(3 * k, 3);
      for (int i = 0; i < 4; ++i) z[ms.x_offset(k + 1) + i] = xr(gen);
    }
    VectorXd g(ms.n());
    ASSERT_TRUE(ms.gradient(z.data(), g.data()));
    const MatrixXd fdg = fd_jacobian(
        [&](const VectorXd& y) {
          probe.evaluate(y.data());
          return VectorXd::Constant(1, probe.objective());
        },
        z);
    EXPECT_LT((g.transpose() - fdg).cwiseAbs().maxCoeff(), 1e-7);

    std::vector<int> rows(ms.jacobian_nnz()), cols(ms.jacobian_nnz());
    std::vector<double> vals(ms.jacobian_nnz());
    ms.jacobian_structure(rows.data(), cols.data());
    ASSERT_TRUE(ms.jacobian_values(z.data(), vals.data()));
    MatrixXd J = MatrixXd::Zero(ms.m(), ms.n());
    std::vector<std::pair<int, int>> seen;
    for (int e = 0; e < ms.jacobian_nnz(); ++e) {
      ASSERT_GE(rows[e], 0);
      ASSERT_LT(rows[e], ms.m());
      ASSERT_GE(cols[e], 0);
      ASSERT_LT(cols[e], ms.n());
      J(rows[e], cols[e]) += vals[e];
      seen.emplace_back(rows[e], cols[e]);
    }
    std::sort(seen.begin(), seen.end());
    EXPECT_EQ(std::adjacent_find(seen.begin(), seen.end()), seen.end()) << "duplicate triplet";
    const MatrixXd fd = fd_jacobian(
        [&](const VectorXd& y) {
          probe.evaluate(y.data());
          return VectorXd(probe.constraints());
        },
        z);
    EXPECT_LT((J - fd).cwiseAbs().maxCoeff(), 1e-7);
  }
}

TEST(peersShooting, EvaluationsAllocateNothing) {
  const auto o = rich_min_time();
  const auto problem = toy::min_time_problem(o);
  SingleShooting ss(problem);
  MultipleShooting ms(problem);
  std::mt19937 gen(6);
  const VectorXd zu = random_controls(o.N, gen);
  ASSERT_TRUE(ss.evaluate(zu.data()));
  VectorXd zm(ms.n()), gs(ss.n()), gm(ms.n()), vs(ss.jacobian_nnz()), vm(ms.jacobian_nnz());
  ms.pack(ss.us(), ss.xs(), zm.data());
  VectorXd zs = zu;
  long allocations = 0;
  bool ok = true;
  double sink = 0;
  mpm_test::g_mallocs = 0;
  mpm_test::g_counting = true;
  for (int i = 0; i < 5; ++i) {
    zs[0] += 1e-3;  // a new point each time
    zm[0] += 1e-3;
    ok = ok && ss.evaluate(zs.data()) && ss.gradient(zs.data(), gs.data()) && ss.jacobian(zs.data());
    ss.jacobian_values(vs.data());
    ok = ok && ms.evaluate(zm.data()) && ms.gradient(zm.data(), gm.data()) && ms.jacobian_values(zm.data(), vm.data());
    sink += ss.objective() + ms.objective() + vs[3] + vm[3];
  }
  mpm_test::g_counting = false;
  allocations = mpm_test::g_mallocs.load();
  EXPECT_TRUE(ok);
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(ss.value_evaluations(), 6);
  EXPECT_EQ(ss.derivative_evaluations(), 5);
}

// ------------------------------------------------------------------------------------------
// The peers

using Peer = mpm_test::SolverId;

// Test-name suffixes as they were before the solvers shared one id (CI filters match them).
std::string peer_name(Peer p) {
  switch (p) {
    case Peer::ipopt_dense: return "IpoptDense";
    case Peer::ipopt_sparse: return "IpoptSparse";
    case Peer::nlopt_auglag: return "NloptAuglag";
    case Peer::nlopt_slsqp: return "NloptSlsqp";
    default: return mpm_test::solver_id_name(p);
  }
}

SolverResults run_peer(Peer p, const mpm::optim::Problem& problem, const std::vector<VectorXd>& us0,
                       const SolverSettings& s) {
  return mpm_test::run_solver(p, problem, us0, s);
}

SolverSettings tight() {
  SolverSettings s;
  s.tol_feasibility = 1e-8;
  s.tol_stationarity = 1e-8;
  s.max_iterations = 5000;
  s.time_limit_s = 60;
  return s;
}

// Independent check of a min-time solution: bounds, hand-integrated terminal state and speeds.
double min_time_violation(const toy::MinTimeOptions& o, const std::vector<VectorXd>& us, double* T) {
  double p[2] = {0, 0}, v[2] = {0, 0}, viol = 0;
  *T = 0;
  for (const VectorXd& u : us) {
    const double h = u[0];
    *T += h;
    viol = std::max({viol, o.h_min - h, h - o.h_max, std::abs(u[1]) - o.a_max, std::abs(u[2]) - o.a_max});
    for (int i = 0; i < 2; ++i) {
      p[i] += h * v[i] + 0.5 * h * h * u[1 + i];
      v[i] += h * u[1 + i];
      if (std::isfinite(o.v_max)) viol = std::max(viol, std::abs(v[i]) - o.v_max);
    }
  }
  viol = std::max({viol, std::abs(p[0] - o.target[0]), std::abs(v[0] - o.target[1]), std::abs(p[1] - o.target[2]),
                   std::abs(v[1] - o.target[3])});
  return viol;
}

void expect_consistent(const SolverResults& r, const mpm::optim::Problem& problem) {
  ASSERT_EQ(static_cast<int>(r.us.size()), problem.horizon());
  ASSERT_EQ(static_cast<int>(r.xs.size()), problem.horizon() + 1);
  EXPECT_EQ(r.xs[0], problem.x0);
  EXPECT_GT(r.function_evaluations, 0);
  EXPECT_GT(r.solve_time_ms, 0);
  EXPECT_FALSE(r.message.empty());
}

class PeerTest : public ::testing::TestWithParam<Peer> {};

TEST_P(PeerTest, MinimumTimeBangBang) {
  toy::MinTimeOptions o;  // N = 10, target (1, 0, 0.5, 0): T* = 2 (axis 1, bang-bang)
  const double T_star = 2.0;
  ASSERT_DOUBLE_EQ(toy::min_time_analytic(o), T_star);
  const auto problem = toy::min_time_problem(o);
  const SolverResults r = run_peer(GetParam(), problem, toy::min_time_warm_start(o, 3.0), tight());
  expect_consistent(r, problem);
  EXPECT_EQ(r.status, Status::converged) << r.message;
  double T = 0;
  const double viol = min_time_violation(o, r.us, &T);
  EXPECT_LE(viol, 1e-6);
  EXPECT_LE(r.feasibility, 1e-6);
  EXPECT_NEAR(T, T_star, 1e-4 * T_star);
  EXPECT_NEAR(r.objective, T, 1e-12);
  std::printf("[ %s ] bang-bang: T = %.9f, %s, %d iterations/evaluations, %d rollouts, %.1f ms\n",
              peer_name(GetParam()).c_str(), T, mpm::optim::to_string(r.status), r.inner_iterations,
              r.function_evaluations, r.solve_time_ms);
}

TEST_P(PeerTest, MinimumTimeTrapezoidWithVelocityLimit) {
  toy::MinTimeOptions o;
  o.v_max = 0.5;  // axis 1: 1 / 0.5 + 0.5 / 1 = 2.5; axis 2: 0.5 / 0.5 + 0.5 = 1.5
  const double T_star = 2.5;
  ASSERT_DOUBLE_EQ(toy::min_time_analytic(o), T_star);
  const auto problem = toy::min_time_problem(o);
  const SolverResults r = run_peer(GetParam(), problem, toy::min_time_warm_start(o, 4.0), tight());
  expect_consistent(r, problem);
  EXPECT_EQ(r.status, Status::converged) << r.message;
  double T = 0;
  EXPECT_LE(min_time_violation(o, r.us, &T), 1e-6);
  EXPECT_LE(r.feasibility, 1e-6);
  EXPECT_NEAR(T, T_star, 1e-4 * T_star);
  std::printf("[ %s ] trapezoid: T = %.9f, %s, %d iterations/evaluations, %d rollouts, %.1f ms\n",
              peer_name(GetParam()).c_str(), T, mpm::optim::to_string(r.status), r.inner_iterations,
              r.function_evaluations, r.solve_time_ms);
}

TEST_P(PeerTest, BoxLqrKktPoint) {
  const toy::BoxLqrSolution sol = toy::box_lqr_solution();
  for (bool rows : {false, true}) {
    SCOPED_TRACE(rows ? "box as inequality rows" : "box as bounds");
    const auto problem = toy::box_lqr_problem(rows);
    const SolverResults r = run_peer(GetParam(), problem, toy::box_lqr_warm_start(0.0), tight());
    expect_consistent(r, problem);
    EXPECT_EQ(r.status, Status::converged) << r.message;
    EXPECT_LE(r.feasibility, 1e-6);
    EXPECT_NEAR(r.objective, sol.objective, 1e-4 * sol.objective);
    double x = 1;
    for (int k = 0; k < 4; ++k) {
      EXPECT_NEAR(r.us[k][0], sol.u[k], 1e-5) << "stage " << k;
      x += r.us[k][0];
    }
    EXPECT_NEAR(x, 0, 1e-6);
    // Multipliers: from IPOPT, or the least-squares estimate for NLopt; both should find the
    // unique KKT multipliers of this problem.
    ASSERT_EQ(r.multipliers.size(), 5u);
    ASSERT_EQ(r.multipliers[4].size(), 1);
    EXPECT_NEAR(r.multipliers[4][0], sol.terminal_multiplier, 1e-4);
    if (rows)
      for (int k = 0; k < 4; ++k) {
        ASSERT_EQ(r.multipliers[k].size(), 2);
        EXPECT_NEAR(r.multipliers[k][0], sol.row_multipliers[k].first, 1e-4) << "stage " << k;
        EXPECT_NEAR(r.multipliers[k][1], sol.row_multipliers[k].second, 1e-4) << "stage " << k;
      }
    EXPECT_LT(r.stationarity, 1e-4);
    EXPECT_LT(r.complementarity, 1e-4);
  }
}

TEST_P(PeerTest, UnreachableTargetIsNotConverged) {
  const toy::MinTimeOptions o = toy::unreachable_min_time();  // N h_max = 1 < T* = 2
  ASSERT_LT(o.N * o.h_max, toy::min_time_analytic(o));
  const auto problem = toy::min_time_problem(o);
  SolverSettings s = tight();
  s.max_iterations = 3000;
  const SolverResults r = run_peer(GetParam(), problem, toy::min_time_warm_start(o, 1.0), s);
  expect_consistent(r, problem);
  EXPECT_NE(r.status, Status::converged) << r.message;
  EXPECT_GT(r.feasibility, 1e-3);
  if (GetParam() == Peer::ipopt_dense || GetParam() == Peer::ipopt_sparse) {
    EXPECT_EQ(r.status, Status::infeasible) << r.message;
  }
  std::printf("[ %s ] unreachable: %s (%s), violation %.3g\n", peer_name(GetParam()).c_str(),
              mpm::optim::to_string(r.status), r.message.c_str(), r.feasibility);
}

TEST_P(PeerTest, IterationCapGivesMaxIterations) {
  toy::MinTimeOptions o;
  o.v_max = 0.5;
  const auto problem = toy::min_time_problem(o);
  SolverSettings s = tight();
  s.max_iterations = 3;
  const SolverResults r = run_peer(GetParam(), problem, toy::min_time_warm_start(o, 4.0), s);
  expect_consistent(r, problem);
  EXPECT_EQ(r.status, Status::max_iterations) << r.message;
  // IPOPT counts iterations, NLopt objective evaluations; AUGLAG evaluates once more after
  // each inner solve before it looks at the count, so it may pass the cap by a little.
  EXPECT_GE(r.inner_iterations, 3);
  EXPECT_LE(r.inner_iterations, GetParam() == Peer::nlopt_auglag ? 3 + 2 : 3);
}

TEST_P(PeerTest, TimeLimitGivesTimeLimit) {
  toy::MinTimeOptions o;
  o.v_max = 0.5;
  const auto problem = toy::min_time_problem(o);
  SolverSettings s = tight();
  s.time_limit_s = 1e-9;  // over before the first iteration ends
  const SolverResults r = run_peer(GetParam(), problem, toy::min_time_warm_start(o, 4.0), s);
  expect_consistent(r, problem);
  EXPECT_EQ(r.status, Status::time_limit) << r.message;
}

// A stage whose cost is NaN everywhere: no peer may call that converged.
class NanCostStage final : public mpm::optim::StageModel {
 public:
  NanCostStage() : StageModel(1, 1, 0, 0) {}
  void calc(mpm::optim::StageData& d, const mpm::optim::VecRef& x, const mpm::optim::VecRef& u) const override {
    d.x_next[0] = x[0] + u[0];
    d.cost = std::numeric_limits<double>::quiet_NaN();
  }
  void calc_diff(mpm::optim::StageData& d, const mpm::optim::VecRef&, const mpm::optim::VecRef&) const override {
    d.Fx(0, 0) = 1;
    d.Fu(0, 0) = 1;
  }
};

TEST_P(PeerTest, NonFiniteValuesGiveNumericalError) {
  mpm::optim::Problem problem;
  problem.x0 = VectorXd::Ones(1);
  for (int k = 0; k < 3; ++k) problem.stages.push_back(std::make_shared<NanCostStage>());
  problem.terminal = std::make_shared<toy::TargetTerminal>(VectorXd::Zero(1));
  const SolverResults r = run_peer(GetParam(), problem, std::vector<VectorXd>(3, VectorXd::Zero(1)), tight());
  EXPECT_EQ(r.status, Status::numerical_error) << r.message;
}

INSTANTIATE_TEST_SUITE_P(peers, PeerTest,
                         ::testing::Values(Peer::ipopt_dense, Peer::ipopt_sparse, Peer::nlopt_auglag,
                                           Peer::nlopt_slsqp),
                         [](const ::testing::TestParamInfo<Peer>& info) { return peer_name(info.param); });

TEST(peers, AreAvailable) {
  EXPECT_TRUE(mpm::optim::have_ipopt());
  EXPECT_TRUE(mpm::optim::have_nlopt());
}

TEST(peers, VerboseOutputGoesToTheLogNotToStdout) {
  const auto problem = toy::box_lqr_problem(true);
  for (Peer p : {Peer::ipopt_dense, Peer::ipopt_sparse, Peer::nlopt_slsqp}) {
    SCOPED_TRACE(peer_name(p));
    std::vector<std::string> lines;
    SolverSettings s = tight();
    s.verbose = true;
    s.log = [&](const std::string& line) { lines.push_back(line); };
    ::testing::internal::CaptureStdout();
    const SolverResults r = run_peer(p, problem, toy::box_lqr_warm_start(), s);
    const std::string out = ::testing::internal::GetCapturedStdout();
    EXPECT_EQ(r.status, Status::converged) << r.message;
    EXPECT_EQ(out, "");
    ASSERT_FALSE(lines.empty());
    EXPECT_EQ(lines.back().rfind(r.message, 0), 0u) << lines.back();  // the summary line comes last
    if (p != Peer::nlopt_slsqp) {                                     // IPOPT's own summary came through the log
      EXPECT_NE(std::find_if(
                    lines.begin(), lines.end(),
                    [](const std::string& l) { return l.find("EXIT: Optimal Solution Found") != std::string::npos; }),
                lines.end());
    }
  }
}

TEST(peers, RejectAWrongNumberOfInitialControls) {
  const auto problem = toy::box_lqr_problem();
  const std::vector<VectorXd> three(3, VectorXd::Zero(1));
  EXPECT_THROW(mpm::optim::solve_ipopt(problem, three, tight(), mpm::optim::IpoptForm::dense), std::invalid_argument);
  EXPECT_THROW(mpm::optim::solve_nlopt(problem, three, tight(), mpm::optim::NloptAlgorithm::slsqp),
               std::invalid_argument);
}

}  // namespace
