// Determinism (issue 9 item 5): the same task gives bit-identical results on repeated runs, in
// one process and across processes, and whatever runs beside it on other threads — every solver
// of the planner, the online planner, and the CLI's output files. (The dataset generator's
// thread-count independence is tested in test_dataset.cpp.)
#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "cli_runner.hpp"
#include "mpm/model/model.hpp"
#include "mpm/planning/online.hpp"
#include "mpm/planning/planner.hpp"
#include "mpm/planning/task.hpp"

namespace {

using mpm::default_model;
using mpm::planning::PlanResult;
using mpm::planning::Task;
using mpm::planning::ThesisCase;
using mpm_test::fresh_path;
using mpm_test::json;
using mpm_test::run_mpm;
using mpm_test::slurp;

// Every number a plan hands back, compared with ==, not with a tolerance.
void expect_bit_identical(const PlanResult& a, const PlanResult& b, const std::string& what) {
  EXPECT_EQ(a.status, b.status) << what;
  EXPECT_EQ(a.objective.total, b.objective.total) << what;
  EXPECT_EQ(a.max_violation, b.max_violation) << what;
  EXPECT_EQ(a.inner_iterations, b.inner_iterations) << what;
  EXPECT_EQ(a.outer_iterations, b.outer_iterations) << what;
  ASSERT_EQ(a.knots.size(), b.knots.size()) << what;
  for (size_t k = 0; k < a.knots.size(); ++k) {
    const auto &p = a.knots[k], &q = b.knots[k];
    EXPECT_EQ(p.t, q.t) << what << " knot " << k;
    for (int i = 0; i < 5; ++i) {
      EXPECT_EQ(p.q[i], q.q[i]) << what << " knot " << k;
      EXPECT_EQ(p.qd[i], q.qd[i]) << what << " knot " << k;
      EXPECT_EQ(p.qdd[i], q.qdd[i]) << what << " knot " << k;
      EXPECT_EQ(p.tau[i], q.tau[i]) << what << " knot " << k;
    }
  }
}

// Runs f on two threads at once, and once more alone; all three results must agree.
template <class F>
void expect_same_alone_and_in_threads(F f, const std::string& what) {
  const auto alone = f();
  std::decay_t<decltype(alone)> r1, r2;
  std::thread t1([&] { r1 = f(); });
  std::thread t2([&] { r2 = f(); });
  t1.join();
  t2.join();
  expect_bit_identical(alone, r1, what + " (thread 1)");
  expect_bit_identical(alone, r2, what + " (thread 2)");
  expect_bit_identical(alone, f(), what + " (again)");
}

class PlannerDeterminism : public ::testing::TestWithParam<std::string> {};

TEST_P(PlannerDeterminism, SameTaskSameBitsAloneAndBesideAnotherThread) {
  Task t = mpm::planning::thesis_case(ThesisCase::time_energy, 12);
  t.solver.solver = GetParam();
  // A solve ended by the clock is not repeatable by nature: the peers, slow on this problem,
  // are ended by an iteration cap instead, which any loaded machine reaches at the same point.
  if (GetParam() != "newton" && GetParam() != "lbfgs") t.solver.max_iterations = 25;
  t.solver.time_limit = 1e6;
  expect_same_alone_and_in_threads([&] { return mpm::planning::plan(default_model(), t); }, GetParam());
  const PlanResult r = mpm::planning::plan(default_model(), t);
  EXPECT_FALSE(r.knots.empty()) << r.status << ": " << r.message;
}

INSTANTIATE_TEST_SUITE_P(solvers, PlannerDeterminism,
                         ::testing::Values("newton", "lbfgs", "ipopt-sparse", "ipopt-dense", "nlopt-slsqp",
                                           "nlopt-auglag"),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           std::string n = info.param;
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

TEST(OnlineDeterminism, SameQuerySameBitsAloneAndBesideAnotherThread) {
  const auto om =
      mpm::planning::load_online_model(std::string(MPM_SOURCE_DIR) + "/examples/models/online_default.json");
  mpm::Vector5 q0, qT;
  q0 << 0, 0, 1.3, 0.8, 1.4;
  qT << 1, 0.8, 1.1, 1.2, 1.1;
  expect_same_alone_and_in_threads(
      [&] {
        mpm::planning::OnlineWorkspace ws(om);  // one workspace per thread, as documented
        return mpm::planning::online_plan(default_model(), om, ws, q0, qT).plan;
      },
      "online");
}

// The CLI's files of two separate processes: the CSVs byte for byte, the JSON equal once the
// measured times (which no run repeats) are removed.
json without_timings(json j) {
  std::function<void(json&)> strip = [&](json& v) {
    if (v.is_object()) {
      for (auto it = v.begin(); it != v.end();) {
        const std::string& key = it.key();
        if (key.find("time_ms") != std::string::npos || key.find("_us") != std::string::npos || key == "latency")
          it = v.erase(it);
        else
          strip(*it++);
      }
    } else if (v.is_array()) {
      for (auto& e : v) strip(e);
    }
  };
  strip(j);
  return j;
}

TEST(CliDeterminism, PlanFilesOfTwoRunsAreIdentical) {
  const std::string task = std::string(MPM_SOURCE_DIR) + "/examples/tasks/thesis_time_energy.yaml";
  const auto a = fresh_path("det-a"), b = fresh_path("det-b");
  for (const auto& dir : {a, b}) {
    const auto run = run_mpm({"plan", task, "--N", "12", "--out", dir.string(), "--json"});
    ASSERT_EQ(run.exit_code, 0) << run.err;
  }
  EXPECT_EQ(slurp(a / "knots.csv"), slurp(b / "knots.csv"));
  EXPECT_EQ(slurp(a / "samples.csv"), slurp(b / "samples.csv"));
  const json ja = without_timings(json::parse(slurp(a / "trajectory.json")));
  const json jb = without_timings(json::parse(slurp(b / "trajectory.json")));
  EXPECT_EQ(ja, jb);
  EXPECT_FALSE(ja.contains("solve_time_ms")) << "the measured time is left out of the comparison";
}

}  // namespace
