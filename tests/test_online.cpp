// The AL-ANFIS online planner (planning/online.hpp): the shape family, its discretisation (goal
// reached exactly), the safety pass (limits on a dense grid, minimal stretch), the shipped model's
// accuracy against offline optima on pairs it was not trained on, out-of-domain queries, the
// model file and the CLI.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <random>
#include <sstream>

#include "cli_runner.hpp"
#include "mpm/dynamics/dynamics.hpp"
#include "mpm/io/error.hpp"
#include "mpm/io/json.hpp"
#include "mpm/io/plan_json.hpp"
#include "mpm/planning/dataset.hpp"
#include "mpm/planning/online.hpp"
#include "mpm/planning/planner.hpp"
#include "mpm/planning/transcription.hpp"
#include "mpm/trajectory/cycloid.hpp"

namespace {

using namespace mpm;
using namespace mpm::planning;
using mpm_test::run_mpm;

const Model& robot() { return default_model(); }

const std::string kShippedModel = std::string(MPM_SOURCE_DIR) + "/examples/models/online_default.json";

// A model without an ANFIS: enough for realise_shape.
OnlineModel bare_model(int N = 20, int M = 8) {
  OnlineModel om;
  om.robot_digest = model_digest(robot());
  om.weights = thesis_case(ThesisCase::time_energy).weights;
  om.N = N;
  om.basis_functions = M;
  return om;
}

// Random pair within the limits (as the dataset draws them): wheels in [-2, 2], Delta joints
// 0.05 inside their limits; pairs the Delta cannot assemble or hold are redrawn.
std::pair<Vector5, Vector5> random_pair(std::mt19937_64& rng) {
  const Limits& L = robot().limits;
  DynamicsData dyn;
  for (;;) {
    Vector5 a, b;
    for (int i = 0; i < 5; ++i) {
      const double lo = i < 2 ? -2.0 : L.q_min[i] + 0.05, hi = i < 2 ? 2.0 : L.q_max[i] - 0.05;
      a[i] = lo + (hi - lo) * std::uniform_real_distribution<double>(0, 1)(rng);
      b[i] = lo + (hi - lo) * std::uniform_real_distribution<double>(0, 1)(rng);
    }
    bool ok = true;
    for (const Vector5& q : {a, b}) {
      try {
        const Vector5 tau = inverse_dynamics(robot(), dyn, q, Vector5::Zero(), Vector5::Zero());
        ok = ok && (tau.array() <= L.tau_max.array()).all() && (tau.array() >= L.tau_min.array()).all();
      } catch (const InputError&) {
        ok = false;
      }
    }
    if (ok) return {a, b};
  }
}

// Independent re-check of a result from its knots alone: the contract's interpolation
// (interval_state) at `per` points per interval, inverse dynamics recomputed.
double recheck_violation(const PlanResult& r, int per = 40) {
  const Limits& L = robot().limits;
  DynamicsData dyn;
  double worst = 0;
  for (size_t k = 0; k + 1 < r.knots.size(); ++k) {
    const Knot &a = r.knots[k], &b = r.knots[k + 1];
    worst = std::max({worst, L.h_min - a.h, a.h - L.h_max, std::abs(b.t - a.t - a.h)});
    for (int i = 0; i <= per; ++i) {
      const IntervalState s = interval_state(Discretisation::piecewise_linear, a, b, static_cast<double>(i) / per);
      const Vector5 tau = inverse_dynamics(robot(), dyn, s.q, s.qd, s.qdd);
      for (int j = 0; j < 5; ++j) {
        const double v[7] = {s.q[j] - L.q_max[j],
                             L.q_min[j] - s.q[j],
                             std::abs(s.qd[j]) - L.qd_max[j],
                             std::abs(s.qdd[j]) - L.qdd_max[j],
                             std::abs(s.qddd[j]) - L.qddd_max[j],
                             tau[j] - L.tau_max[j],
                             L.tau_min[j] - tau[j]};
        for (int c = 0; c < 7; ++c)
          if (v[c] > worst) {
            worst = v[c];
            static const char* const names[7] = {"q_max",    "q_min",   "qd_max", "qdd_max",
                                                 "qddd_max", "tau_max", "tau_min"};
            if (worst > 1e-9) std::printf("recheck: %s joint %d exceeded by %.3g at knot %zu\n", names[c], j, worst, k);
          }
      }
    }
  }
  return worst;
}

// --------------------------------------------------------------------------- shape functions

TEST(OnlineShape, DerivativesMatchFiniteDifferencesAndVanishAtTheEnds) {
  const int M = 8;
  Eigen::Matrix<double, 4, Eigen::Dynamic> f(4, M + 1), fp(4, M + 1), fm(4, M + 1);
  const double h = 1e-5;
  for (double s : {0.13, 0.37, 0.5, 0.81}) {
    shape_functions(s, M, f);
    shape_functions(s + h, M, fp);
    shape_functions(s - h, M, fm);
    for (int d = 0; d < 3; ++d)
      for (int c = 0; c <= M; ++c)
        EXPECT_NEAR((fp(d, c) - fm(d, c)) / (2 * h), f(d + 1, c), 1e-5 * (1 + std::abs(f(d + 1, c))))
            << "derivative " << d + 1 << " of function " << c << " at s = " << s;
  }
  for (double s : {0.0, 1.0}) {
    shape_functions(s, M, f);
    EXPECT_NEAR(f(0, 0), s, 1e-15);  // the cycloid goes from 0 to 1
    EXPECT_NEAR(f(1, 0), 0, 1e-15);
    EXPECT_NEAR(f(2, 0), 0, 1e-12);
    for (int m = 0; m < M; ++m)
      for (int d = 0; d < 3; ++d) EXPECT_NEAR(f(d, 1 + m), 0, 1e-14) << "b_" << m << " derivative " << d;
  }
  // The b_m are linearly independent (a least-squares fit is well posed): Gram matrix on a grid.
  Eigen::MatrixXd B(200, M);
  for (int i = 0; i < 200; ++i) {
    shape_functions((i + 0.5) / 200, M, f);
    B.row(i) = f.row(0).tail(M);
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(B);
  EXPECT_GT(svd.singularValues().minCoeff() / svd.singularValues().maxCoeff(), 1e-3);
}

// --------------------------------------------------------------------------- realise_shape

// The cycloid path from a to b (no residual, M = 8) lasting `factor` times its minimum time.
OnlineShape cycloid_shape(const Vector5& a, const Vector5& b, double factor) {
  OnlineShape sh;
  sh.q_start = a;
  sh.q_goal = b;
  sh.duration = factor * cycloid_min_time(robot(), a, b).duration;
  sh.coefficients.setZero(5, 8);
  return sh;
}

// A shape from a to b lasting the cycloid's minimum time times exp(U(log_lo, log_hi)), with
// random basis coefficients in [-amplitude, amplitude].
OnlineShape random_shape(std::mt19937_64& rng, const Vector5& a, const Vector5& b, double log_lo, double log_hi,
                         double amplitude) {
  OnlineShape sh;
  sh.q_start = a;
  sh.q_goal = b;
  sh.duration =
      cycloid_min_time(robot(), a, b).duration * std::exp(std::uniform_real_distribution<double>(log_lo, log_hi)(rng));
  // From the test's own engine (Eigen's Random draws from std::rand, whose state the tests run
  // before would change: the same test gave other shapes in another order).
  std::uniform_real_distribution<double> u(-1, 1);
  sh.coefficients.resize(5, 8);
  for (int j = 0; j < 5; ++j)
    for (int m = 0; m < 8; ++m) sh.coefficients(j, m) = amplitude * u(rng);
  return sh;
}

TEST(OnlineRealise, ReachesTheGoalExactlyAndHoldsEveryLimitDensely) {
  std::mt19937_64 rng(11);
  OnlineModel om = bare_model();
  OnlineWorkspace ws(om);
  int scaled = 0, damped = 0;
  for (int trial = 0; trial < 60; ++trial) {
    auto [a, b] = random_pair(rng);
    // Anything from far too fast to leisurely, with a random residual up to ~0.3 rad: some leave
    // the limits.
    const OnlineShape sh = random_shape(rng, a, b, -1, 1, 4.0);
    const OnlineResult r = realise_shape(robot(), om, ws, sh);
    ASSERT_EQ(r.plan.status, "converged") << r.plan.message;
    ASSERT_GE(r.plan.knots.size(), 21u);
    const Knot& end = r.plan.knots.back();
    EXPECT_EQ(end.q, b);
    // The last interval, integrated from its start knot, lands on the goal at rest.
    const Knot& pre = r.plan.knots[r.plan.knots.size() - 2];
    const IntervalState s1 = interval_state(Discretisation::piecewise_linear, pre, end, 1.0);
    EXPECT_LE((s1.q - b).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LE(s1.qd.cwiseAbs().maxCoeff(), 1e-9);
    // Knots are consistent with each other (position continuity under the contract's interpolation).
    for (size_t k = 0; k + 1 < r.plan.knots.size(); ++k) {
      const IntervalState s =
          interval_state(Discretisation::piecewise_linear, r.plan.knots[k], r.plan.knots[k + 1], 1.0);
      EXPECT_LE((s.q - r.plan.knots[k + 1].q).cwiseAbs().maxCoeff(), 1e-9) << "knot " << k;
      EXPECT_LE((s.qd - r.plan.knots[k + 1].qd).cwiseAbs().maxCoeff(), 1e-9) << "knot " << k;
    }
    EXPECT_EQ(r.plan.knots.front().q, a);
    // The reported torques are the inverse dynamics of the reported knots.
    DynamicsData dyn;
    for (const Knot& kn : r.plan.knots)
      EXPECT_LE((kn.tau - inverse_dynamics(robot(), dyn, kn.q, kn.qd, kn.qdd)).cwiseAbs().maxCoeff(), 1e-10)
          << "trial " << trial << " t " << kn.t;
    EXPECT_LE(recheck_violation(r.plan), 1e-9) << "trial " << trial;
    EXPECT_NEAR(r.plan.duration, r.time_scale * sh.duration, 1e-12 * r.plan.duration);
    scaled += r.scaled;
    damped += r.residual_scale < 1;
  }
  // The sample covers both halves of the safety pass.
  EXPECT_GT(scaled, 10);
  EXPECT_GT(damped, 0);
}

TEST(OnlineRealise, ResidualScaleIsPerJoint) {
  // th1's residual alone would carry it 0.55 rad past q_max; th2 and the wheels have residuals
  // well inside their limits. Only th1's residual is scaled down: the others keep their shapes
  // (with one scale for all, th2's 0.3 rad bump would shrink with th1's).
  OnlineModel om = bare_model();
  OnlineWorkspace ws(om);
  OnlineShape sh;
  sh.q_start << 0, 0, 1.0, 1.1, 1.2;
  sh.q_goal << 1, 0.5, 1.2, 1.0, 1.1;
  sh.duration = 3 * cycloid_min_time(robot(), sh.q_start, sh.q_goal).duration;  // slow: no stretch
  sh.coefficients.setZero(5, om.basis_functions);
  // b_0 = s^3 (1 - s)^3 peaks at 1/64 at s = 1/2.
  sh.coefficients(0, 0) = 64 * 0.2;
  sh.coefficients(2, 0) = 64 * 1.1;  // th1: 1.1 + 1.1 at mid-motion, q_max 1.65
  sh.coefficients(3, 0) = 64 * 0.3;  // th2: 1.05 + 0.3, inside
  const OnlineResult r = realise_shape(robot(), om, ws, sh);
  ASSERT_EQ(r.plan.status, "converged") << r.plan.message;
  EXPECT_LE(recheck_violation(r.plan), 1e-9);
  EXPECT_GT(r.residual_scale, 0.3);
  EXPECT_LT(r.residual_scale, 0.7);
  EXPECT_FALSE(r.scaled) << r.scaled_by;
  // Positions at normalised times, interpolated from the knots, against the shape itself.
  double th1_peak = 0, err_th2 = 0, err_thL = 0;
  for (int i = 0; i <= 40; ++i) {
    const double s = i / 40.0, t = s * r.plan.duration;
    size_t k = 0;
    while (k + 2 < r.plan.knots.size() && r.plan.knots[k + 1].t <= t) ++k;
    const Knot &a = r.plan.knots[k], &b = r.plan.knots[k + 1];
    const IntervalState st = interval_state(Discretisation::piecewise_linear, a, b, (t - a.t) / (b.t - a.t));
    const Vector5 want = shape_position(sh, s);
    th1_peak = std::max(th1_peak, st.q[2]);
    err_th2 = std::max(err_th2, std::abs(st.q[3] - want[3]));
    err_thL = std::max(err_thL, std::abs(st.q[0] - want[0]));
  }
  EXPECT_LE(th1_peak, robot().limits.q_max[2] + 1e-9);
  EXPECT_GT(th1_peak, robot().limits.q_max[2] - 0.05);  // scaled to the limit, not flattened
  EXPECT_LT(err_th2, 0.01) << "th2 lost its bump";
  EXPECT_LT(err_thL, 0.01);
}

TEST(OnlineRealise, StretchIsMinimal) {
  // A shape that is too fast: the result's stretch lambda is within 1 % of the smallest that holds.
  std::mt19937_64 rng(5);
  OnlineModel om = bare_model();
  OnlineWorkspace ws(om);
  for (int trial = 0; trial < 10; ++trial) {
    auto [a, b] = random_pair(rng);
    const OnlineShape sh = cycloid_shape(a, b, 0.5);
    const OnlineResult r = realise_shape(robot(), om, ws, sh);
    ASSERT_TRUE(r.scaled);
    EXPECT_FALSE(r.scaled_by.empty());
    EXPECT_LE(recheck_violation(r.plan), 1e-9);
    // The same knots 1 % faster (rates / 0.99, accelerations / 0.99^2): some limit breaks.
    PlanResult f = r.plan;
    for (Knot& k : f.knots) {
      k.t *= 0.99;
      k.h *= 0.99;
      k.qd /= 0.99;
      k.qdd /= 0.99 * 0.99;
    }
    EXPECT_GT(recheck_violation(f), 0) << "lambda " << r.time_scale << " set by " << r.scaled_by;
  }
}

// projection_rows and projection_rows_transpose of p against its dense matrix C, on random vectors.
void expect_rows_match_matrix(const OnlineWorkspace::Projection& p) {
  const int N = static_cast<int>(p.C.cols());
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd x = Eigen::VectorXd::Random(N), w = Eigen::VectorXd::Random(5 * N);
    Eigen::VectorXd z(5 * N), g(N);
    projection_rows(p, N, x, z);
    projection_rows_transpose(p, N, w, g);
    const Eigen::VectorXd z_ref = p.C * x, g_ref = p.C.transpose() * w;
    EXPECT_LE((z - z_ref).cwiseAbs().maxCoeff(), 1e-12 * (1 + z_ref.cwiseAbs().maxCoeff()));
    EXPECT_LE((g - g_ref).cwiseAbs().maxCoeff(), 1e-12 * (1 + g_ref.cwiseAbs().maxCoeff()));
  }
}

// The O(N) products of the projection against its dense matrix, for several N.
TEST(OnlineRealise, ProjectionRowsEqualTheDenseMatrixProducts) {
  OnlineModel om = bare_model();
  OnlineWorkspace ws(om);
  for (int N : {2, 3, 20, 57}) {
    ws.resize(N, 8, 4);
    ASSERT_EQ(ws.projection.C.rows(), 5 * N);
    SCOPED_TRACE("N = " + std::to_string(N));
    expect_rows_match_matrix(ws.projection);
  }
}

// The retry at a pre-stretched duration (OnlineOptions::retry_stretched): never a costlier answer
// than the single pass, always a valid one, and on some shapes a cheaper one.
const OnlineModel& shipped();  // below, with the shipped model's tests

// A random pair and a shape too fast for it, realised with two sets of options (the retry and
// re-timing tests compare them).
struct Realised {
  Vector5 goal;
  OnlineShape shape;
  OnlineResult first, second;
};
Realised realise_twice(std::mt19937_64& rng, const OnlineModel& om, OnlineWorkspace& ws, const OnlineOptions& first,
                       const OnlineOptions& second) {
  auto [a, b] = random_pair(rng);
  Realised out{b, random_shape(rng, a, b, -0.7, 0.3, 2.0), {}, {}};
  out.first = realise_shape(robot(), om, ws, out.shape, {}, first);
  out.second = realise_shape(robot(), om, ws, out.shape, {}, second);
  return out;
}

TEST(OnlineRealise, RetryAtAPreStretchedDurationNeverCostsMoreAndStaysValid) {
  std::mt19937_64 rng(17);
  OnlineModel om = bare_model();
  OnlineWorkspace ws(om);
  // The retry on its own: both without the re-timing (tested below), which recovers part of
  // what the retry does.
  OnlineOptions single, retry;
  single.retry_stretched = false;
  single.retime = retry.retime = false;
  EXPECT_TRUE(OnlineOptions{}.retry_stretched);
  int cheaper = 0, trials = 0;
  double ratio_sum = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const Realised both = realise_twice(rng, om, ws, single, retry);
    const OnlineShape& sh = both.shape;
    const OnlineResult &one = both.first, &r = both.second;
    ASSERT_EQ(one.plan.status, "converged") << one.plan.message;
    ASSERT_EQ(r.plan.status, "converged") << r.plan.message;
    EXPECT_EQ(r.plan.knots.back().q, both.goal);
    EXPECT_LE(recheck_violation(r.plan), 1e-9) << "trial " << trial;
    EXPECT_EQ(r.predicted_duration, sh.duration);
    EXPECT_NEAR(r.plan.duration, r.time_scale * sh.duration, 1e-12 * r.plan.duration);
    EXPECT_EQ(r.scaled, r.time_scale > 1 + 1e-12);
    const double c1 = trajectory_cost(om.weights, one.plan.knots), c = trajectory_cost(om.weights, r.plan.knots);
    EXPECT_LE(c, c1) << "trial " << trial;
    if (one.time_scale <= 1.05) {
      EXPECT_EQ(c, c1) << "no retry below a 5 % stretch";
    }
    cheaper += c < c1;
    ratio_sum += c / c1;
    ++trials;
  }
  std::printf("  retry on random shapes: %d of %d answers cheaper, mean cost ratio to the single pass %.4f\n", cheaper,
              trials, ratio_sum / trials);
  // Learned answers of three pairs of the dataset's box that one pass of the shipped model
  // stretches by more than 25 % (found by a seeded search, stop 22): the retry makes them 9-14 %
  // cheaper.
  const OnlineModel& learned = shipped();
  OnlineWorkspace lws(learned);
  const std::vector<std::pair<Vector5, Vector5>> pairs = {
      {(Vector5() << 0.0971, -1.4451, 0.9036, 1.0743, 1.0985).finished(),
       (Vector5() << 0.1174, -1.1944, 0.7611, 1.0304, 1.2979).finished()},
      {(Vector5() << -1.5608, -1.3761, 1.4278, 1.0087, 0.8721).finished(),
       (Vector5() << 0.4114, 1.9979, 1.1472, 0.9354, 0.7573).finished()},
      {(Vector5() << -0.9880, -0.1280, 1.2464, 1.0137, 0.7705).finished(),
       (Vector5() << -0.4943, 0.0953, 1.5598, 1.1502, 1.5742).finished()}};
  int learned_cheaper = 0;
  for (const auto& [a, b] : pairs) {
    const OnlineResult one = online_plan(robot(), learned, lws, a, b, {}, single);
    const OnlineResult r = online_plan(robot(), learned, lws, a, b, {}, retry);
    ASSERT_EQ(r.plan.status, "converged") << r.plan.message;
    EXPECT_GT(one.time_scale, 1.25);
    EXPECT_LE(recheck_violation(r.plan), 1e-9);
    EXPECT_NEAR(r.plan.duration, r.time_scale * r.predicted_duration, 1e-12 * r.plan.duration);
    const double c1 = trajectory_cost(learned.weights, one.plan.knots),
                 c = trajectory_cost(learned.weights, r.plan.knots);
    EXPECT_LE(c, c1);
    learned_cheaper += c < 0.95 * c1;
  }
  EXPECT_GE(learned_cheaper, 2);
}

// The re-timing (OnlineOptions::retime): from the same equal-interval answer, unequal intervals
// that hold every limit (re-checked independently from the knots), reach the goal exactly, are
// never faster than predicted, and cost less; the projection's O(N) products on unequal widths.
TEST(OnlineRealise, RetimedAnswersHoldEveryLimitAndCostLess) {
  std::mt19937_64 rng(23);
  OnlineModel om = bare_model();
  OnlineWorkspace ws(om);
  OnlineOptions equal, retimed;
  equal.retry_stretched = retimed.retry_stretched = false;
  equal.retime = false;
  EXPECT_TRUE(OnlineOptions{}.retime);
  int count = 0, same_path = 0;
  double ratio_sum = 0, worst_ratio = 0;
  DynamicsData dyn;
  for (int trial = 0; trial < 40; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const Realised both = realise_twice(rng, om, ws, equal, retimed);
    const OnlineShape& sh = both.shape;
    const OnlineResult &e = both.first, &r = both.second;
    ASSERT_EQ(e.plan.status, "converged") << e.plan.message;
    ASSERT_EQ(r.plan.status, "converged") << r.plan.message;
    EXPECT_FALSE(e.retimed);
    // Re-timed from that answer, unless a torque-bound path was blended towards the cycloid path,
    // where the cheapest blend (re-timed) may differ from the shortest one (equal intervals).
    if (r.residual_scale == e.residual_scale) {
      ++same_path;
      EXPECT_NEAR(r.uniform_time_scale, e.time_scale, 1e-12 * e.time_scale);
    }
    EXPECT_NEAR(r.plan.duration, r.time_scale * sh.duration, 1e-12 * r.plan.duration);
    EXPECT_EQ(r.plan.knots.back().q, both.goal);
    EXPECT_LE(recheck_violation(r.plan), 1e-9);
    if (!r.retimed) {
      EXPECT_EQ(r.plan.duration, e.plan.duration);
      continue;
    }
    ++count;
    double h_min = 1e300, h_max = 0;
    for (size_t k = 0; k + 1 < r.plan.knots.size(); ++k) {
      const Knot &p0 = r.plan.knots[k], &p1 = r.plan.knots[k + 1];
      h_min = std::min(h_min, p0.h);
      h_max = std::max(h_max, p0.h);
      EXPECT_NEAR(p1.t - p0.t, p0.h, 1e-12 * r.plan.duration);
      const IntervalState st = interval_state(Discretisation::piecewise_linear, p0, p1, 1.0);
      EXPECT_LE((st.q - p1.q).cwiseAbs().maxCoeff(), 1e-9) << "knot " << k;
      EXPECT_LE((st.qd - p1.qd).cwiseAbs().maxCoeff(), 1e-9) << "knot " << k;
      EXPECT_LE((p0.tau - inverse_dynamics(robot(), dyn, p0.q, p0.qd, p0.qdd)).cwiseAbs().maxCoeff(), 1e-10);
    }
    EXPECT_GT(h_max, 1.01 * h_min) << "re-timed but equal intervals";
    EXPECT_GE(r.plan.duration, sh.duration * (1 - 1e-12)) << "faster than predicted";
    EXPECT_LT(r.plan.duration, e.plan.duration);
    // What the robot spends (the time integral at 2 kHz, not the grid sum the choice is made on).
    const double ratio =
        trajectory_cost_integral(robot(), om.weights, r.plan) / trajectory_cost_integral(robot(), om.weights, e.plan);
    ratio_sum += ratio;
    worst_ratio = std::max(worst_ratio, ratio);
  }
  std::printf("  re-timing on random shapes: %d of 40 re-timed, cost ratio to equal intervals mean %.4f, worst %.4f\n",
              count, ratio_sum / std::max(count, 1), worst_ratio);
  EXPECT_GE(count, 10);
  EXPECT_GE(same_path, 30);
  EXPECT_LT(ratio_sum / std::max(count, 1), 0.97);
  EXPECT_LT(worst_ratio, 1.0);
  // The last re-timing's projection has unequal widths: its O(N) products against its matrix.
  const OnlineWorkspace::Projection& p = ws.retime_projection;
  const int N = static_cast<int>(p.width.size());
  ASSERT_GT(p.width.maxCoeff(), 1.01 * p.width.minCoeff());
  EXPECT_NEAR(p.width.sum(), 1.0, 1e-12);
  EXPECT_EQ(p.C.rows(), 5 * N);
  expect_rows_match_matrix(p);
}

// A prediction far too fast for the kinematic limits, with max_time_scale below the stretch it
// needs: `infeasible`, naming the limit, and the knots it reports still carry their own inverse
// dynamics (the pass stopped before its torque terms, so the final check computes them itself).
TEST(OnlineRealise, StretchBeyondMaxTimeScaleIsInfeasibleWithConsistentTorques) {
  std::mt19937_64 rng(5);
  OnlineModel om = bare_model();
  OnlineWorkspace ws(om);
  auto [a, b] = random_pair(rng);
  const OnlineShape sh = cycloid_shape(a, b, 0.2);
  OnlineOptions o;
  o.max_time_scale = 2;
  const OnlineResult r = realise_shape(robot(), om, ws, sh, {}, o);
  ASSERT_EQ(r.plan.status, "infeasible");
  EXPECT_NE(r.plan.message.find("beyond max_time_scale"), std::string::npos) << r.plan.message;
  DynamicsData dyn;
  ASSERT_FALSE(r.plan.knots.empty());
  for (const Knot& kn : r.plan.knots)
    EXPECT_LE((kn.tau - inverse_dynamics(robot(), dyn, kn.q, kn.qd, kn.qdd)).cwiseAbs().maxCoeff(), 1e-10);
  // The same shape with room to stretch is answered, stretched by more than 2.
  const OnlineResult ok = realise_shape(robot(), om, ws, sh);
  EXPECT_EQ(ok.plan.status, "converged") << ok.plan.message;
  EXPECT_GT(ok.time_scale, 2);
}

// An answer that would need more than 1000 intervals of at most h_max is refused (its
// projection grows with N^2: seconds, not microseconds), and says why.
TEST(OnlineRealise, AnswerNeedingTooManyIntervalsIsInfeasibleNotSlow) {
  std::mt19937_64 rng(3);
  OnlineModel om = bare_model();
  OnlineWorkspace ws(om);
  auto [a, b] = random_pair(rng);
  Model fine = robot();
  const OnlineShape sh = cycloid_shape(a, b, 1.0);
  fine.limits.h_min = 1e-5;
  fine.limits.h_max = sh.duration / 1500;  // 1500 intervals at the least
  const OnlineResult r = realise_shape(fine, om, ws, sh);
  EXPECT_EQ(r.plan.status, "infeasible");
  EXPECT_NE(r.plan.message.find("more than 1000 intervals"), std::string::npos) << r.plan.message;
  // With room for 500 intervals the same shape is answered.
  fine.limits.h_max = sh.duration / 500;
  const OnlineResult ok = realise_shape(fine, om, ws, sh);
  EXPECT_EQ(ok.plan.status, "converged") << ok.plan.message;
  EXPECT_GE(ok.plan.knots.size(), 501u);
}

TEST(OnlineRealise, FittedOfflinePlansAreReproducedByTheBasis) {
  // fit_shape + realise_shape of offline optima: the floor of the basis and of the projection
  // onto the limits (which moves a shape that rides them), without any learning.
  std::mt19937_64 rng(21);
  OnlineModel om = bare_model();
  OnlineWorkspace ws(om);
  double worst = 0;
  for (int trial = 0; trial < 5; ++trial) {
    auto [a, b] = random_pair(rng);
    Task t = thesis_case(ThesisCase::time_energy, 20);
    t.start_q = a;
    t.goal.q = b;
    const PlanResult off = plan(robot(), t);
    if (off.status != "converged") continue;
    const OnlineShape sh = fit_shape(off, 8);
    EXPECT_NEAR(sh.duration, off.duration, 1e-12);
    const OnlineResult on = realise_shape(robot(), om, ws, sh);
    worst = std::max(worst, normalised_joint_rmse(on.plan, off));
  }
  EXPECT_LT(worst, 1e-2);  // basis and projection together stay below the 0.01 rad target
}

TEST(OnlineRealise, JointRmseAndCostHelpers) {
  std::mt19937_64 rng(3);
  OnlineModel om = bare_model();
  OnlineWorkspace ws(om);
  auto [a, b] = random_pair(rng);
  const OnlineShape sh = cycloid_shape(a, b, 2);
  const OnlineResult r = realise_shape(robot(), om, ws, sh);
  EXPECT_EQ(normalised_joint_rmse(r.plan, r.plan), 0.0);
  // A copy moved by 0.01 rad in one joint: RMSE = 0.01 / sqrt(5).
  PlanResult moved = r.plan;
  for (Knot& k : moved.knots) k.q[3] += 0.01;
  EXPECT_NEAR(normalised_joint_rmse(r.plan, moved), 0.01 / std::sqrt(5.0), 1e-12);
  EXPECT_NEAR(trajectory_cost(om.weights, r.plan.knots), r.plan.objective.total, 1e-12 * r.plan.objective.total);
  // The integral of the same cost: for a constant integrand (no torque weight) it is w_t T.
  Weights time_only = om.weights;
  time_only.U.setZero();
  EXPECT_NEAR(trajectory_cost_integral(robot(), time_only, r.plan), time_only.w_t * r.plan.duration, 1e-9);
  // With torques it agrees with the knot sum to the order of the rectangle rule's error.
  const double ci = trajectory_cost_integral(robot(), om.weights, r.plan),
               ck = trajectory_cost(om.weights, r.plan.knots);
  EXPECT_NEAR(ci, ck, 0.05 * ck);
}

// --------------------------------------------------------------------------- the shipped model

const OnlineModel& shipped() {
  static const OnlineModel om = load_online_model(kShippedModel);
  return om;
}

TEST(OnlineModelFile, ShippedModelIsForTheDefaultRobot) {
  EXPECT_EQ(shipped().robot_digest, model_digest(robot()));
  EXPECT_EQ(shipped().features, OnlineFeatures::pair_timing);
  EXPECT_EQ(shipped().anfis.inputs(), online_feature_count(OnlineFeatures::pair_timing));
  EXPECT_EQ(shipped().anfis.input_names, online_feature_names(OnlineFeatures::pair_timing));
  EXPECT_EQ(shipped().anfis.outputs(), 1 + 5 * shipped().basis_functions);
  EXPECT_GT(shipped().anfis.rules(), 1);
}

TEST(OnlineFeatures, TimingFeaturesFollowFromTheCycloidProfile) {
  // Against the definitions, computed here from cycloid_min_time: each joint's share of the
  // pair's minimum time (1 exactly at the joint that sets it, in [0, 1] for the others), the
  // absolute displacements, and T_cyc; the first eight are the `pair` features in both sets.
  std::mt19937_64 rng(4242);
  for (int trial = 0; trial < 20; ++trial) {
    auto [a, b] = random_pair(rng);
    const CycloidProfile cyc = cycloid_min_time(robot(), a, b);
    Eigen::VectorXd pair(online_feature_count(OnlineFeatures::pair)),
        timing(online_feature_count(OnlineFeatures::pair_timing));
    online_features(cyc, OnlineFeatures::pair, pair);
    online_features(cyc, OnlineFeatures::pair_timing, timing);
    ASSERT_EQ(pair.size(), 8);
    ASSERT_EQ(timing.size(), 19);
    EXPECT_EQ(timing.head(8), pair);
    EXPECT_DOUBLE_EQ(pair[0], b[0] - a[0]);
    EXPECT_DOUBLE_EQ(pair[1], b[1] - a[1]);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(pair[2 + i], a[2 + i]);
      EXPECT_EQ(pair[5 + i], b[2 + i]);
    }
    double largest = 0;
    for (int j = 0; j < 5; ++j) {
      const double share = cycloid_min_time(robot(), a, b).per_joint[j] / cyc.duration;
      EXPECT_DOUBLE_EQ(timing[8 + j], share);
      EXPECT_GE(timing[8 + j], 0);
      EXPECT_LE(timing[8 + j], 1);
      largest = std::max(largest, timing[8 + j]);
      EXPECT_EQ(timing[13 + j], std::abs(b[j] - a[j]));
    }
    EXPECT_EQ(largest, 1.0);
    EXPECT_EQ(timing[8 + cyc.binding_joint], 1.0);
    EXPECT_EQ(timing[18], cyc.duration);
  }
  // A pair that does not move shares no time: zeros, not NaN.
  Vector5 q;
  q << 0.5, -0.5, 1.0, 1.1, 1.2;
  const CycloidProfile still = cycloid_min_time(robot(), q, q);
  Eigen::VectorXd f(19);
  online_features(still, OnlineFeatures::pair_timing, f);
  EXPECT_TRUE(f.allFinite());
  EXPECT_EQ(f.tail(11).cwiseAbs().maxCoeff(), 0);
  EXPECT_EQ(to_string(online_features_from_string("pair", "x")), std::string("pair"));
  EXPECT_EQ(to_string(online_features_from_string("pair_timing", "x")), std::string("pair_timing"));
  EXPECT_THROW(online_features_from_string("timing", "--features"), InputError);
  EXPECT_EQ(online_feature_names(OnlineFeatures::pair).size(), 8u);
  EXPECT_EQ(online_feature_names(OnlineFeatures::pair_timing).size(), 19u);
}

TEST(OnlineModelFile, ModelWithoutFeaturesKeyIsReadAsThePairFeatures) {
  // Model files of stops 13-21 have no `features` key and an 8-input ANFIS. One of that shape
  // (an ANFIS fitted here to random outputs: the file format is under test, not the accuracy)
  // loads, answers safely, and its JSON gains the key on saving.
  OnlineModel om = bare_model();
  om.features = OnlineFeatures::pair;
  std::mt19937_64 rng(11);
  Eigen::MatrixXd X(60, 8), Y(60, 1 + 5 * om.basis_functions);
  for (int r = 0; r < X.rows(); ++r) {
    auto [a, b] = random_pair(rng);
    Eigen::VectorXd f(8);
    online_features(cycloid_min_time(robot(), a, b), OnlineFeatures::pair, f);
    X.row(r) = f.transpose();
  }
  std::uniform_real_distribution<double> small(-0.01, 0.01);
  for (int r = 0; r < Y.rows(); ++r)
    for (int c = 0; c < Y.cols(); ++c) Y(r, c) = small(rng);
  learning::TrainOptions to;
  to.max_epochs = 2;
  to.clustering.radius = 1.5;
  om.anfis = learning::train_anfis(X, Y, to);
  nlohmann::json j = online_model_to_json(om);
  EXPECT_EQ(j.at("features"), "pair");
  j.erase("features");
  const OnlineModel back = online_model_from_json(j, "old.json");
  EXPECT_EQ(back.features, OnlineFeatures::pair);
  OnlineWorkspace ws(back);
  Vector5 a, b;
  a << 0, 0, 1.0, 1.1, 1.2;
  b << 1, 0.5, 1.2, 1.0, 1.1;
  const OnlineResult r = online_plan(robot(), back, ws, a, b);
  EXPECT_EQ(r.plan.status, "converged") << r.plan.message;
  EXPECT_EQ(r.plan.knots.back().q, b);
  EXPECT_LE(recheck_violation(r.plan), 1e-9);
  // The same 8-input ANFIS declared as pair_timing, and an unknown feature set: refused, naming
  // the key.
  for (const nlohmann::json& value : {nlohmann::json("pair_timing"), nlohmann::json("pairs"), nlohmann::json(3)}) {
    nlohmann::json bad = j;
    bad["features"] = value;
    try {
      online_model_from_json(bad, "m.json");
      ADD_FAILURE() << "accepted features " << value.dump();
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_TRUE(what.find("features") != std::string::npos || what.find("anfis") != std::string::npos) << what;
    }
  }
}

// The shipped model on 300 pairs of the dataset's box it has not seen (this test's own
// generator): every `converged` answer holds every limit at 40 points per interval, re-checked
// from its knots with inverse dynamics recomputed, most of them re-timed; the rest say why not.
TEST(OnlineShippedModel, UnseenPairsHoldEveryLimitBetweenTheKnots) {
  std::mt19937_64 rng(31);
  OnlineWorkspace ws(shipped());
  int converged = 0, retimed = 0;
  for (int trial = 0; trial < 300; ++trial) {
    auto [a, b] = random_pair(rng);
    const OnlineResult r = online_plan(robot(), shipped(), ws, a, b);
    if (r.plan.status != "converged") {
      EXPECT_EQ(r.plan.status, "infeasible");
      EXPECT_FALSE(r.plan.message.empty());
      continue;
    }
    ++converged;
    retimed += r.retimed;
    EXPECT_EQ(r.plan.knots.back().q, b);
    EXPECT_LE(recheck_violation(r.plan), 1e-9) << "trial " << trial;
  }
  std::printf("  unseen pairs: %d of 300 converged, %d re-timed\n", converged, retimed);
  EXPECT_GE(converged, 294);
  EXPECT_GE(retimed, 100);
}

// Two pairs (from a sweep of 3000 random pairs) whose answers once broke tau_min th2 between their
// grid points, by 1.8e-3 N m re-timed and 1.3e-4 N m on equal intervals, while every grid point
// held: the torques' interpolated peaks inside each interval are now checked too.
TEST(OnlineShippedModel, TorquePeaksBetweenTheGridPointsHold) {
  const std::vector<std::pair<Vector5, Vector5>> pairs = {
      {(Vector5() << 1.7965028557542455, 1.0017608507421416, 1.5131599363155881, 1.5304075741096592, 1.1026781710137246)
           .finished(),
       (Vector5() << -1.7204020291705282, 0.74114489149409568, 0.96994227133719957, 0.81320559764502987,
        1.4706076046360068)
           .finished()},
      {(Vector5() << 0.30589323501690435, 1.3079144598097492, 1.4623765635227537, 1.3906034503440008,
        1.2214610552442953)
           .finished(),
       (Vector5() << -0.10514395991851777, -1.2325709893965033, 1.3337022682960473, 1.5560855202163468,
        1.4197799445393882)
           .finished()}};
  OnlineWorkspace ws(shipped());
  OnlineOptions equal;
  equal.retime = false;
  for (const auto& [a, b] : pairs)
    for (const OnlineOptions& opt : {OnlineOptions{}, equal}) {
      const OnlineResult r = online_plan(robot(), shipped(), ws, a, b, {}, opt);
      ASSERT_EQ(r.plan.status, "converged") << r.plan.message;
      EXPECT_LE(recheck_violation(r.plan), 1e-9) << "retime " << opt.retime;
    }
}

// A pair (from the same sweep) one of whose blends towards the cycloid path still needed more
// intervals after the fifth pass: the result was then built for more intervals than the workspace
// held (out-of-range reads and writes; Eigen's bounds assertion under the sanitizers, heap
// corruption in Release). That blend is now `infeasible` on its own intervals, and the answer is
// another blend.
TEST(OnlineShippedModel, BlendNeedingMorePassesStaysWithinItsIntervals) {
  const Vector5 a = (Vector5() << -1.7007293946960389, -0.40310205553926282, 0.71727772653369271, 1.1132413872249898,
                     1.3534175619023685)
                        .finished();
  const Vector5 b = (Vector5() << 0.99820861222763169, 0.92555382625308447, 0.77844614652389243, 1.1404147066161656,
                     1.521637445287418)
                        .finished();
  OnlineWorkspace ws(shipped());
  const OnlineResult r = online_plan(robot(), shipped(), ws, a, b);
  ASSERT_EQ(r.plan.status, "converged") << r.plan.message;
  EXPECT_LT(r.residual_scale, 1);  // a blend
  EXPECT_EQ(r.plan.knots.back().q, b);
  double sum = 0;
  for (size_t k = 0; k + 1 < r.plan.knots.size(); ++k) sum += r.plan.knots[k].h;
  EXPECT_NEAR(sum, r.plan.duration, 1e-12 * r.plan.duration);
  EXPECT_LE(recheck_violation(r.plan), 1e-9);
}

TEST(OnlineAccuracyHeldOut, LearnedAnswersBeatTheUntrainedBaselineAgainstTheOfflineOptimum) {
  // Pairs drawn here, with a generator the dataset does not use: not seen in training. Each is
  // solved offline, answered online, and answered by the untrained baseline (the cycloid path at
  // the cycloid's minimum time, through the same safety pass). The targets (RMSE <= 0.01
  // rad, cost within 5 %) are not met (docs/online.md says by how much); what is asserted is
  // that learning helps, that every answer is valid, and that none beats the optimum.
  const OnlineModel& om = shipped();
  OnlineWorkspace ws(om);
  std::mt19937_64 rng(987654321);
  std::vector<double> rmse, ratio, base_rmse, base_ratio;
  int compared = 0;
  while (compared < 12) {
    auto [a, b] = random_pair(rng);
    Task t = thesis_case(ThesisCase::time_energy, om.N);
    t.start_q = a;
    t.goal.q = b;
    const PlanResult off = plan(robot(), t);
    if (off.status != "converged") continue;
    const OnlineResult on = online_plan(robot(), om, ws, a, b);
    ASSERT_EQ(on.plan.status, "converged") << on.plan.message;
    EXPECT_EQ(on.plan.knots.back().q, b);
    EXPECT_LE(recheck_violation(on.plan), 1e-9);
    const double c_off = trajectory_cost_integral(robot(), om.weights, off);
    rmse.push_back(normalised_joint_rmse(on.plan, off));
    ratio.push_back(trajectory_cost_integral(robot(), om.weights, on.plan) / c_off);
    OnlineShape cyc;
    cyc.q_start = a;
    cyc.q_goal = b;
    cyc.duration = cycloid_min_time(robot(), a, b).duration;
    cyc.coefficients.setZero(5, om.basis_functions);
    const OnlineResult base = realise_shape(robot(), om, ws, cyc);
    ASSERT_EQ(base.plan.status, "converged") << base.plan.message;
    base_rmse.push_back(normalised_joint_rmse(base.plan, off));
    base_ratio.push_back(trajectory_cost_integral(robot(), om.weights, base.plan) / c_off);
    ++compared;
  }
  auto mean = [](const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / v.size(); };
  std::printf("held-out pairs: joint RMSE mean %.4g rad (baseline %.4g); cost ratio mean %.4f (baseline %.4f)\n",
              mean(rmse), mean(base_rmse), mean(ratio), mean(base_ratio));
  EXPECT_LT(mean(rmse), 0.6 * mean(base_rmse));
  EXPECT_LT(mean(ratio), mean(base_ratio));
  // A valid answer of the same problem cannot beat the optimum by much (the integral is not
  // exactly the objective the planner minimised: a few per cent of slack).
  EXPECT_GE(*std::min_element(ratio.begin(), ratio.end()), 0.97);
}

TEST(OnlineDomain, QueryOutsideTheTrainingBoxIsFlaggedAndStillSafe) {
  const OnlineModel& om = shipped();
  OnlineWorkspace ws(om);
  Vector5 a, b;
  a << 0, 0, 1.0, 1.1, 1.2;
  b << 6, -6, 1.2, 1.0, 1.1;  // wheel displacements far beyond the dataset's +-4 rad
  const OnlineResult r = online_plan(robot(), om, ws, a, b);
  EXPECT_FALSE(r.in_domain);
  EXPECT_NE(r.domain_message.find("dthL"), std::string::npos) << r.domain_message;
  EXPECT_EQ(r.plan.status, "converged") << r.plan.message;
  EXPECT_EQ(r.plan.knots.back().q, b);
  EXPECT_LE(recheck_violation(r.plan), 1e-9);
  // A pair well inside the domain is not flagged.
  a << 0, 0, 1.0, 1.1, 1.2;
  b << 1, 0.5, 1.2, 1.0, 1.1;
  EXPECT_TRUE(online_plan(robot(), om, ws, a, b).in_domain);
  // A query that does not move, right after one outside the box, is judged on its own features
  // (it once read the previous query's, left in the workspace).
  online_plan(robot(), om, ws, Vector5(0, 0, 1.0, 1.1, 1.2), Vector5(6, -6, 1.2, 1.0, 1.1));
  const OnlineResult still = online_plan(robot(), om, ws, a, a);
  EXPECT_TRUE(still.in_domain) << still.domain_message;
  EXPECT_EQ(still.plan.status, "converged");
}

TEST(OnlineModelFile, RoundTripAndDeterminism) {
  const OnlineModel& om = shipped();
  const std::string path = mpm_test::fresh_path("model").string() + ".json";
  save_online_model(om, path);
  const OnlineModel back = load_online_model(path);
  OnlineWorkspace w1(om), w2(back);
  Vector5 a, b;
  a << 0.3, -0.2, 1.0, 1.3, 0.9;
  b << -1.0, 1.2, 1.4, 0.9, 1.2;
  const OnlineResult r1 = online_plan(robot(), om, w1, a, b), r2 = online_plan(robot(), back, w2, a, b),
                     r3 = online_plan(robot(), om, w1, a, b);
  ASSERT_EQ(r1.plan.knots.size(), r2.plan.knots.size());
  for (size_t k = 0; k < r1.plan.knots.size(); ++k) {
    EXPECT_EQ(r1.plan.knots[k].q, r2.plan.knots[k].q);
    EXPECT_EQ(r1.plan.knots[k].tau, r3.plan.knots[k].tau);
  }
}

TEST(OnlineModelFile, BadFilesAndOtherRobotsAreRefused) {
  const OnlineModel& om = shipped();
  nlohmann::json j = online_model_to_json(om);
  auto expect_error = [](const nlohmann::json& bad, const std::string& key) {
    try {
      online_model_from_json(bad, "m.json");
      ADD_FAILURE() << "accepted a model with a bad " << key;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  nlohmann::json bad = j;
  bad.erase("N");
  expect_error(bad, "N");
  bad = j;
  bad["format"] = "mpmplan-anfis";
  expect_error(bad, "format");
  bad = j;
  bad["basis_functions"] = 3;
  expect_error(bad, "anfis");
  bad = j;
  bad["weights"]["U"] = {1, 2};
  expect_error(bad, "weights: U");
  bad = j;
  bad["extra"] = 1;
  expect_error(bad, "extra");
  // Truncated file.
  const std::string path = mpm_test::fresh_path("trunc").string() + ".json";
  const std::string text = j.dump();
  { std::ofstream(path) << text.substr(0, text.size() / 2); }
  EXPECT_THROW(load_online_model(path), InputError);
  // A robot with another link length, another platform mass, another torque limit: refused,
  // also by a workspace that has just answered for the right robot (it remembers which robot it
  // checked, not that it checked one).
  OnlineWorkspace ws(om);
  Vector5 a, b;
  a << 0, 0, 1.0, 1.1, 1.2;
  b << 1, 0.5, 1.2, 1.0, 1.1;
  std::vector<Model> others(3, robot());
  others[0].geometry.a *= 1.01;
  others[1].inertia.m_p *= 1.01;
  others[2].limits.tau_max[3] *= 1.01;
  for (const Model& other : others) {
    EXPECT_NE(model_fingerprint(other), model_fingerprint(robot()));
    EXPECT_EQ(online_plan(robot(), om, ws, a, b).plan.status, "converged");
    EXPECT_THROW(online_plan(other, om, ws, a, b), InputError);
  }
  EXPECT_EQ(model_fingerprint(Model(robot())), model_fingerprint(robot()));
  // The same workspace and robot with an online model made for another robot.
  OnlineModel foreign = om;
  foreign.robot_digest = "0123456789abcdef";
  EXPECT_THROW(online_plan(robot(), foreign, ws, a, b), InputError);
  EXPECT_EQ(online_plan(robot(), om, ws, a, b).plan.status, "converged");
}

// --------------------------------------------------------------------------- CLI

TEST(OnlineCli, AnswersInThePlanResultContract) {
  const std::vector<std::string> args = {"online", "--model", kShippedModel, "--from", "0",   "0",   "1.0", "1.1",
                                         "1.2",    "--to",    "1.5",         "-0.5",   "1.3", "0.9", "1.0", "--json"};
  const nlohmann::json j = mpm_test::run_json(args);
  ASSERT_TRUE(j.contains("knots"));
  EXPECT_EQ(j["status"], "converged");
  EXPECT_EQ(j["solver"], "al-anfis");
  for (const char* k : {"duration", "objective", "max_violation", "knots"}) EXPECT_TRUE(j.contains(k)) << k;
  for (const char* k : {"in_domain", "predicted_duration", "time_scale", "scaled", "residual_scale", "predict_us"})
    EXPECT_TRUE(j["online"].contains(k)) << k;
  const PlanResult r = plan_result_from_json(j, "stdout");
  EXPECT_NEAR(r.knots.back().q[0], 1.5, 1e-15);
  EXPECT_NEAR(r.knots.back().q[4], 1.0, 1e-15);
  EXPECT_LE(recheck_violation(r), 1e-9);
}

// mpm evaluate on a small dataset of seeds the shipped model was not trained on (1 and 2): each
// CSV row is that pair's answer measured against its record's optimum, the summary is the rows'.
TEST(OnlineCli, EvaluateMeasuresEachPairAgainstItsRecordsOptimum) {
  const std::string dir = mpm_test::fresh_path("evaluate").string();
  std::filesystem::create_directories(dir);
  const std::string ds = dir + "/ds.jsonl", csv = dir + "/pairs.csv";
  ASSERT_EQ(run_mpm({"dataset", "--count", "4", "--seed", "7", "--threads", "2", "--out", ds}).exit_code, 0);
  const Dataset data = read_dataset(ds);
  int converged = 0;
  for (const DatasetRecord& rec : data.records) converged += rec.status == "converged";
  ASSERT_GE(converged, 2);
  const nlohmann::json j =
      mpm_test::run_json({"evaluate", "--model", kShippedModel, "--data", ds, "--pairs", csv, "--json"});
  EXPECT_EQ(j["pairs"], converged);
  EXPECT_EQ(j["records"], data.records.size());
  EXPECT_EQ(j["records_not_converged_offline"], static_cast<int>(data.records.size()) - converged);
  // The rows, recomputed from the records with the library.
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "file,index,status,in_domain,scaled,retimed,time_scale,joint_rmse,cost_ratio,total_us");
  const OnlineModel om = load_online_model(kShippedModel);
  OnlineWorkspace ws(om);
  std::vector<double> ratio;
  int rows = 0, not_converged = 0, within = 0;
  double ratio_converged = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) f.push_back(c);
    ASSERT_EQ(f.size(), 10u) << line;
    EXPECT_EQ(f[0], "0");
    const auto rec = std::find_if(data.records.begin(), data.records.end(),
                                  [&](const DatasetRecord& r) { return r.index == std::stoi(f[1]); });
    ASSERT_NE(rec, data.records.end()) << line;
    EXPECT_EQ(rec->status, "converged");
    const OnlineResult on = online_plan(robot(), om, ws, rec->start, rec->goal);
    EXPECT_EQ(f[2], on.plan.status);
    EXPECT_EQ(f[5], on.retimed ? "1" : "0");
    EXPECT_NEAR(std::stod(f[7]), normalised_joint_rmse(on.plan, rec->result), 1e-12);
    const double r = trajectory_cost_integral(robot(), om.weights, on.plan) /
                     trajectory_cost_integral(robot(), om.weights, rec->result);
    EXPECT_NEAR(std::stod(f[8]), r, 1e-12 * r);
    EXPECT_GT(std::stod(f[9]), 0);
    // An answer at rest at the goal that holds every limit cannot beat the optimum by much (the
    // optimum minimises the knot sum; the ratio is of the time integrals).
    EXPECT_GT(r, 0.9);
    ratio.push_back(r);
    ++rows;
    if (on.plan.status == "converged") {
      ratio_converged += r;
      within += r <= 1.05;
    } else {
      ++not_converged;
    }
  }
  EXPECT_EQ(rows, converged);
  EXPECT_NEAR(j["cost_ratio_mean"].get<double>(), std::accumulate(ratio.begin(), ratio.end(), 0.0) / rows, 1e-12);
  EXPECT_NEAR(j["cost_ratio_max"].get<double>(), *std::max_element(ratio.begin(), ratio.end()), 1e-12);
  EXPECT_EQ(j["not_converged"], not_converged);
  EXPECT_EQ(j["within_5_percent"], within);
  if (rows > not_converged) {
    EXPECT_NEAR(j["cost_ratio_mean_converged"].get<double>(), ratio_converged / (rows - not_converged), 1e-12);
  }
  EXPECT_GT(j["latency_us_median"].get<double>(), 0);
  EXPECT_GE(j["latency_us_p99"].get<double>(), j["latency_us_median"].get<double>());

  // A dataset of other objective weights would compare different objectives: refused, naming it.
  std::ifstream src(ds);
  std::string header, rest, l;
  std::getline(src, header);
  while (std::getline(src, l)) rest += l + "\n";
  nlohmann::json h = nlohmann::json::parse(header);
  h["options"]["weights"]["w_t"] = 2.0;
  const std::string other = dir + "/other_weights.jsonl";
  std::ofstream(other) << h.dump() << "\n" << rest;
  const std::string csv2 = dir + "/pairs2.csv";
  mpm_test::expect_failure({"evaluate", "--model", kShippedModel, "--data", ds, other, "--pairs", csv2},
                           {"other_weights.jsonl", "objective weights"});
  EXPECT_FALSE(std::filesystem::exists(csv2));
  mpm_test::expect_failure({"evaluate", "--model", kShippedModel, "--data", ds, "--pairs", dir + "/no/such/p.csv"},
                           {"--pairs", "folder does not exist"});
  mpm_test::expect_failure({"evaluate", "--model", dir + "/missing.json", "--data", ds}, {"missing.json"});
  mpm_test::expect_failure({"evaluate", "--model", kShippedModel, "--data", ds, "--dense", "-1"}, {"--dense"});
}

TEST(OnlineCli, BadInputIsRefused) {
  const std::vector<std::string> to = {"--to", "1.5", "-0.5", "1.3", "0.9", "1.0"};
  auto with = [&](std::vector<std::string> a) {
    a.insert(a.end(), to.begin(), to.end());
    return a;
  };
  mpm_test::expect_failure(with({"online", "--model", "/nonexistent/m.json", "--from", "0", "0", "1", "1", "1"}),
                           {"/nonexistent/m.json"});
  mpm_test::expect_failure(with({"online", "--model", kShippedModel, "--from", "0", "0", "1", "nan", "1"}), {"--from"});
  mpm_test::expect_failure(with({"online", "--model", kShippedModel, "--from", "0", "0", "1", "3", "1"}), {"--from"});
  const mpm_test::CliRun r = run_mpm(
      with({"online", "--model", kShippedModel, "--from", "0", "0", "1", "1", "1", "--out", "/proc/forbidden"}));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  mpm_test::expect_failure({"train", "--data", "/nonexistent.jsonl", "--out", mpm_test::fresh_path("m").string()},
                           {"/nonexistent.jsonl"});
}

}  // namespace
