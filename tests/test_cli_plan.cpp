// `mpm plan` and `mpm pareto` (SPEC.md §7), run as real processes. The result is re-checked
// independently of the planner's code:
//  - the time grid (t the running sum of h, h = 0 on the last knot, h within [h_min, h_max]);
//  - the knots re-integrate: with piecewise-linear accelerations (constant jerk per interval)
//      qd_{k+1} = qd_k + h (qdd_k + qdd_{k+1}) / 2,
//      q_{k+1}  = q_k + h qd_k + h^2 (2 qdd_k + qdd_{k+1}) / 6,
//    and the base pose follows the differential-drive equations of docs/kinematics.md
//    (v = r/2 (qd_L + qd_R), omega = r/d (qd_R - qd_L)), integrated here by RK4;
//  - every knot inside the limits printed by `mpm model --json`;
//  - the torques equal `mpm dynamics` at the same (q, qd, qdd), the poses `mpm fk`;
//  - start and goal are the thesis's (SPEC §5: q = [0, 0, 1.3, 0.8, 1.4] -> [1, 0.8, 1.1, 1.2, 1.1]).
// The default plan takes seconds, so one test runs it once and checks everything on that run.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "test_budget.hpp"
#include "mpm/io/plan_json.hpp"
#include "mpm/io/task_yaml.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace mpm_test;
using Vec5 = Eigen::Matrix<double, 5, 1>;

const Vec5 kThesisStart = (Vec5() << 0, 0, 1.3, 0.8, 1.4).finished();
const Vec5 kThesisGoal = (Vec5() << 1, 0.8, 1.1, 1.2, 1.1).finished();

Vec5 vec5(const json& a) {
  const auto v = vec(a);
  EXPECT_EQ(v.size(), 5u) << a.dump();
  Vec5 out = Vec5::Constant(NAN);
  for (size_t i = 0; i < 5 && i < v.size(); ++i) out[i] = v[i];
  return out;
}

std::vector<std::string> five(const std::string& flag, const Vec5& v) {
  return {flag, num(v[0]), num(v[1]), num(v[2]), num(v[3]), num(v[4])};
}

std::vector<std::string> concat(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// CSV rows as numbers (the header is returned separately).
struct Csv {
  std::string header;
  std::vector<std::vector<double>> rows;
};
Csv read_csv(const fs::path& p) {
  Csv c;
  std::ifstream in(p);
  std::string line;
  if (!std::getline(in, c.header)) return c;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) row.push_back(std::strtod(cell.c_str(), nullptr));
    c.rows.push_back(row);
  }
  return c;
}

std::string expected_header() {
  std::string h = "t,h";
  for (const char* g : {"q", "qd", "qdd", "tau"})
    for (const char* j : {"thL", "thR", "th1", "th2", "th3"}) h += std::string(",") + g + "_" + j;
  return h + ",x_m,y_m,phi_m,x,y,z,phi";
}

bool near(double a, double b, double rel, double abs) { return std::abs(a - b) <= abs + rel * std::abs(b); }

// ---- the individual checks on one plan ----------------------------------------------------------

void check_contract_fields(const json& j, int N) {
  for (const char* k : {"status", "duration", "objective", "max_violation", "iterations", "solve_time_ms", "knots"})
    ASSERT_TRUE(j.contains(k)) << "missing " << k;
  EXPECT_TRUE(j["status"].is_string());
  EXPECT_TRUE(j["duration"].is_number());
  EXPECT_TRUE(j["max_violation"].is_number());
  EXPECT_TRUE(j["solve_time_ms"].is_number());
  EXPECT_GT(j["solve_time_ms"].get<double>(), 0);
  for (const char* k : {"total", "time", "energy", "kinetic", "singularity"})
    ASSERT_TRUE(j["objective"].contains(k) && j["objective"][k].is_number()) << "objective." << k;
  const json& o = j["objective"];
  EXPECT_TRUE(near(
      o["total"].get<double>(),
      o["time"].get<double>() + o["energy"].get<double>() + o["kinetic"].get<double>() + o["singularity"].get<double>(),
      1e-6, 1e-9))
      << o.dump();
  for (const char* k : {"outer", "inner"}) {
    ASSERT_TRUE(j["iterations"].contains(k) && j["iterations"][k].is_number_integer()) << "iterations." << k;
    EXPECT_GE(j["iterations"][k].get<int>(), 1) << k;
  }
  ASSERT_TRUE(j["knots"].is_array());
  ASSERT_EQ(static_cast<int>(j["knots"].size()), N + 1);
  for (const json& kn : j["knots"]) {
    for (const char* k : {"t", "h"}) ASSERT_TRUE(kn.contains(k) && kn[k].is_number()) << k << ": " << kn.dump();
    for (auto [k, n] : {std::pair{"q", 5}, {"qd", 5}, {"qdd", 5}, {"tau", 5}, {"base", 3}, {"pose", 4}}) {
      ASSERT_TRUE(kn.contains(k)) << k;
      EXPECT_EQ(static_cast<int>(vec(kn[k]).size()), n) << k << ": " << kn[k].dump();
    }
  }
  // max_violation includes the knots and the points between them.
  ASSERT_TRUE(j.contains("max_violation_knots"));
  EXPECT_GE(j["max_violation"].get<double>(), 0);
  EXPECT_GE(j["max_violation"].get<double>(), j["max_violation_knots"].get<double>());
}

void check_time_grid(const json& j, const json& limits) {
  const json& K = j["knots"];
  const int N = static_cast<int>(K.size()) - 1;
  EXPECT_EQ(K[0]["t"].get<double>(), 0.0);
  EXPECT_EQ(K[N]["h"].get<double>(), 0.0) << "h of the last knot";
  const double hmin = limits["h_min"].get<double>(), hmax = limits["h_max"].get<double>();
  double t = 0;
  for (int k = 0; k < N; ++k) {
    const double h = K[k]["h"].get<double>();
    EXPECT_GE(h, hmin * (1 - 1e-6)) << "knot " << k;
    EXPECT_LE(h, hmax * (1 + 1e-6)) << "knot " << k;
    t += h;
    EXPECT_NEAR(K[k + 1]["t"].get<double>(), t, 1e-12 * (1 + t)) << "t of knot " << k + 1;
  }
  EXPECT_NEAR(j["duration"].get<double>(), K[N]["t"].get<double>(), 1e-12);
}

// Exact integration of constant jerk per interval (the default discretisation).
void check_reintegration(const json& j) {
  ASSERT_EQ(j.value("discretisation", ""), "piecewise_linear");
  const json& K = j["knots"];
  const int N = static_cast<int>(K.size()) - 1;
  for (int k = 0; k < N; ++k) {
    const double h = K[k]["h"].get<double>();
    const Vec5 q0 = vec5(K[k]["q"]), qd0 = vec5(K[k]["qd"]), a0 = vec5(K[k]["qdd"]);
    const Vec5 q1 = vec5(K[k + 1]["q"]), qd1 = vec5(K[k + 1]["qd"]), a1 = vec5(K[k + 1]["qdd"]);
    const Vec5 qd_pred = qd0 + h * (a0 + a1) / 2;
    const Vec5 q_pred = q0 + h * qd0 + h * h * (2 * a0 + a1) / 6;
    for (int i = 0; i < 5; ++i) {
      EXPECT_NEAR(qd1[i], qd_pred[i], 1e-9) << "qd joint " << i << " knot " << k + 1;
      EXPECT_NEAR(q1[i], q_pred[i], 1e-9) << "q joint " << i << " knot " << k + 1;
    }
  }
}

// Differential-drive base, RK4 with the interval's quadratic wheel rates.
void check_base(const json& j, const json& geometry) {
  const double r = geometry["r"].get<double>(), d = geometry["d"].get<double>();
  const json& K = j["knots"];
  const int N = static_cast<int>(K.size()) - 1;
  Eigen::Vector3d pose(vec(K[0]["base"]).data());
  EXPECT_NEAR(pose.norm(), 0.0, 1e-12) << "thesis base at the origin";
  for (int k = 0; k < N; ++k) {
    const double h = K[k]["h"].get<double>();
    const Vec5 qd0 = vec5(K[k]["qd"]), a0 = vec5(K[k]["qdd"]), a1 = vec5(K[k + 1]["qdd"]);
    const Vec5 jerk = (a1 - a0) / h;
    auto f = [&](double tau, const Eigen::Vector3d& s) {
      const double wl = qd0[0] + a0[0] * tau + jerk[0] * tau * tau / 2;
      const double wr = qd0[1] + a0[1] * tau + jerk[1] * tau * tau / 2;
      const double v = r / 2 * (wl + wr), w = r / d * (wr - wl);
      return Eigen::Vector3d(v * std::cos(s[2]), v * std::sin(s[2]), w);
    };
    const int steps = 50;
    const double dt = h / steps;
    for (int i = 0; i < steps; ++i) {
      const double t0 = i * dt;
      const Eigen::Vector3d k1 = f(t0, pose), k2 = f(t0 + dt / 2, pose + dt / 2 * k1),
                            k3 = f(t0 + dt / 2, pose + dt / 2 * k2), k4 = f(t0 + dt, pose + dt * k3);
      pose += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    const auto b = vec(K[k + 1]["base"]);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(b[i], pose[i], 1e-7) << "base[" << i << "] knot " << k + 1;
    pose = Eigen::Vector3d(b.data());  // compare interval by interval
  }
}

void check_limits(const json& j, const json& L) {
  const json& K = j["knots"];
  const int N = static_cast<int>(K.size()) - 1;
  const Vec5 qmin = vec5(L["q_min"]), qmax = vec5(L["q_max"]), qdmax = vec5(L["qd_max"]), qddmax = vec5(L["qdd_max"]),
             qdddmax = vec5(L["qddd_max"]), tmin = vec5(L["tau_min"]), tmax = vec5(L["tau_max"]);
  auto slack = [](double bound) { return 1e-6 + 1e-5 * std::abs(bound); };
  for (int k = 0; k <= N; ++k) {
    const Vec5 q = vec5(K[k]["q"]), qd = vec5(K[k]["qd"]), qdd = vec5(K[k]["qdd"]), tau = vec5(K[k]["tau"]);
    for (int i = 0; i < 5; ++i) {
      EXPECT_GE(q[i], qmin[i] - slack(qmin[i])) << "q joint " << i << " knot " << k;
      EXPECT_LE(q[i], qmax[i] + slack(qmax[i])) << "q joint " << i << " knot " << k;
      EXPECT_LE(std::abs(qd[i]), qdmax[i] + slack(qdmax[i])) << "qd joint " << i << " knot " << k;
      EXPECT_LE(std::abs(qdd[i]), qddmax[i] + slack(qddmax[i])) << "qdd joint " << i << " knot " << k;
      EXPECT_GE(tau[i], tmin[i] - slack(tmin[i])) << "tau joint " << i << " knot " << k;
      EXPECT_LE(tau[i], tmax[i] + slack(tmax[i])) << "tau joint " << i << " knot " << k;
      if (k < N) {
        const double jerk = (vec5(K[k + 1]["qdd"])[i] - qdd[i]) / K[k]["h"].get<double>();
        EXPECT_LE(std::abs(jerk), qdddmax[i] + slack(qdddmax[i])) << "jerk joint " << i << " interval " << k;
      }
    }
  }
}

void check_endpoints(const json& j, const Vec5& start, const Vec5& goal) {
  const json& K = j["knots"];
  const Vec5 q0 = vec5(K.front()["q"]), qN = vec5(K.back()["q"]);
  const Vec5 qd0 = vec5(K.front()["qd"]), qdN = vec5(K.back()["qd"]);
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(q0[i], start[i], 1e-12) << "start joint " << i;
    EXPECT_NEAR(qN[i], goal[i], 1e-5) << "goal joint " << i;
    EXPECT_NEAR(qd0[i], 0, 1e-12) << "start rate " << i;
    EXPECT_NEAR(qdN[i], 0, 1e-5) << "goal rate " << i;
  }
}

// Torques against `mpm dynamics`, world poses against `mpm fk`, at a few knots.
void check_torques_and_poses(const json& j) {
  const json& K = j["knots"];
  const int N = static_cast<int>(K.size()) - 1;
  for (int k : {0, N / 4, N / 2, (3 * N) / 4, N}) {
    SCOPED_TRACE("knot " + std::to_string(k));
    const Vec5 q = vec5(K[k]["q"]), qd = vec5(K[k]["qd"]), qdd = vec5(K[k]["qdd"]);
    std::vector<std::string> args = concat({"dynamics"}, five("--joints", q));
    args = concat(concat(args, five("--qd", qd)), five("--qdd", qdd));
    args.push_back("--json");
    const json dy = run_json(args);
    const Vec5 tau = vec5(K[k]["tau"]), ref = vec5(dy["tau"]);
    for (int i = 0; i < 5; ++i) EXPECT_NEAR(tau[i], ref[i], 1e-9 * (1 + std::abs(ref[i]))) << "tau joint " << i;

    const auto base = vec(K[k]["base"]);
    ASSERT_EQ(base.size(), 3u);
    args = concat({"fk"}, five("--joints", q));
    args = concat(args, {"--base", num(base[0]), num(base[1]), num(base[2]), "--json"});
    const json fk = run_json(args);
    const auto pose = vec(K[k]["pose"]), pref = vec(fk["pose"]);
    ASSERT_EQ(pose.size(), 4u);
    ASSERT_EQ(pref.size(), 4u);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(pose[i], pref[i], 1e-9) << "pose[" << i << "]";
  }
}

// DIR/trajectory.json is the printed object; knots.csv the knots; samples.csv the plan at `rate`.
void check_out_files(const fs::path& dir, const json& printed, const json& limits, double rate) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"knots.csv", "samples.csv", "trajectory.json"}))
      << "no temporary files left";

  json traj;
  ASSERT_NO_THROW(traj = json::parse(slurp(dir / "trajectory.json")));
  EXPECT_EQ(traj, printed) << "trajectory.json differs from --json";

  const json& K = printed["knots"];
  const Csv knots = read_csv(dir / "knots.csv");
  EXPECT_EQ(knots.header, expected_header());
  ASSERT_EQ(knots.rows.size(), K.size());
  for (size_t k = 0; k < K.size(); ++k) {
    ASSERT_EQ(knots.rows[k].size(), 29u) << "row " << k;
    std::vector<double> ref{K[k]["t"].get<double>(), K[k]["h"].get<double>()};
    for (const char* g : {"q", "qd", "qdd", "tau", "base", "pose"})
      for (double v : vec(K[k][g])) ref.push_back(v);
    for (size_t c = 0; c < ref.size(); ++c)
      EXPECT_NEAR(knots.rows[k][c], ref[c], 1e-15 * (1 + std::abs(ref[c]))) << "row " << k << " column " << c;
  }

  const Csv samples = read_csv(dir / "samples.csv");
  EXPECT_EQ(samples.header, expected_header());
  const double T = printed["duration"].get<double>();
  const double expected_rows = std::floor(T * rate) + 1;
  EXPECT_NEAR(static_cast<double>(samples.rows.size()), expected_rows, 1.0) << "duration " << T;
  ASSERT_GE(samples.rows.size(), 2u);
  const Vec5 qmin = vec5(limits["q_min"]), qmax = vec5(limits["q_max"]);
  const Vec5 tmin = vec5(limits["tau_min"]), tmax = vec5(limits["tau_max"]);
  size_t knot = 0;
  for (size_t i = 0; i < samples.rows.size(); ++i) {
    const auto& row = samples.rows[i];
    ASSERT_EQ(row.size(), 29u) << "sample " << i;
    EXPECT_NEAR(row[0], i / rate, 1e-9) << "sample times at the rate";
    EXPECT_LE(row[0], T + 1e-12);
    for (int j = 0; j < 5; ++j) {
      EXPECT_GE(row[2 + j], qmin[j] - 1e-6) << "sample " << i;
      EXPECT_LE(row[2 + j], qmax[j] + 1e-6) << "sample " << i;
      // Between knots the torque limits hold only as densely as the planner checks them (its
      // max_violation, on a coarser grid than 1 kHz): allow 1e-4 of the bound on top.
      const double tol = printed["max_violation"].get<double>();
      EXPECT_GE(row[17 + j], tmin[j] - tol - 1e-4 * std::abs(tmin[j])) << "sample " << i;
      EXPECT_LE(row[17 + j], tmax[j] + tol + 1e-4 * std::abs(tmax[j])) << "sample " << i;
    }
    // A sample that falls on a knot time reproduces the knot.
    while (knot + 1 < K.size() && K[knot]["t"].get<double>() < row[0] - 1e-12) ++knot;
    if (std::abs(K[knot]["t"].get<double>() - row[0]) < 1e-12) {
      const Vec5 qk = vec5(K[knot]["q"]);
      for (int j = 0; j < 5; ++j) EXPECT_NEAR(row[2 + j], qk[j], 1e-9) << "sample " << i << " at knot " << knot;
    }
  }
  // The first sample is the start knot.
  for (int c = 2; c < 29; ++c) EXPECT_NEAR(samples.rows[0][c], knots.rows[0][c], 1e-12) << "column " << c;
}

fs::path fresh_dir(const std::string& stem) { return fresh_path(stem); }

const json& model_json() {
  static const json j = run_json({"model", "--json"});
  return j;
}

}  // namespace

// ---- the default plan: thesis case 3 -------------------------------------------------------------

TEST(CliPlan, DefaultThesisCaseIsAValidOptimalTrajectory) {
  const fs::path dir = fresh_dir("plan-out") / "nested";  // created by mpm (parents too)
  const std::vector<std::string> args = mpm_test::scaled_time_limit({"plan", "--json", "--out", dir.string()});
  const CliRun r = run_mpm(args);
  ASSERT_EQ(r.exit_code, 0) << describe(args, r);
  json j;
  ASSERT_NO_THROW(j = json::parse(r.out)) << describe(args, r);
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j["status"], "converged") << j.value("message", "");
  const json& limits = model_json()["limits"];
  {
    SCOPED_TRACE("SPEC §7 fields");
    check_contract_fields(j, 50);  // the thesis case's default N
  }
  if (HasFatalFailure()) return;
  {
    SCOPED_TRACE("time grid");
    check_time_grid(j, limits);
  }
  {
    SCOPED_TRACE("start and goal");
    check_endpoints(j, kThesisStart, kThesisGoal);
  }
  {
    SCOPED_TRACE("re-integration");
    check_reintegration(j);
  }
  {
    SCOPED_TRACE("base");
    check_base(j, model_json()["geometry"]);
  }
  {
    SCOPED_TRACE("limits");
    check_limits(j, limits);
  }
  {
    SCOPED_TRACE("torques and poses");
    check_torques_and_poses(j);
  }
  {
    SCOPED_TRACE("--out files");
    check_out_files(dir, j, limits, 1000);
  }
  {
    SCOPED_TRACE("read back");
    const mpm::planning::PlanResult back = mpm::plan_result_from_json(j, "trajectory.json");
    EXPECT_EQ(mpm::plan_result_to_json(back), j) << "plan_result_from_json is the inverse";
  }
}

// ---- smaller plans: human output, --verbose, --rate, exit code ---------------------------------

TEST(CliPlan, HumanSummaryAndVerboseLog) {
  const std::vector<std::string> a{"plan", "--N", "10"};
  const CliRun r = run_mpm(a);
  ASSERT_EQ(r.exit_code, 0) << describe(a, r);
  EXPECT_EQ(r.out.find('{'), std::string::npos) << "no JSON without --json: " << r.out;
  for (const char* word : {"converged", "duration", "objective", "max violation", "solve time", "binding"})
    EXPECT_NE(r.out.find(word), std::string::npos) << word << "\n" << r.out;

  const std::vector<std::string> v{"plan", "--N", "10", "--json", "--verbose"};
  const CliRun rv = run_mpm(v);
  ASSERT_EQ(rv.exit_code, 0) << describe(v, rv);
  json j;
  ASSERT_NO_THROW(j = json::parse(rv.out)) << "the log must not go to stdout: " << describe(v, rv);
  EXPECT_EQ(static_cast<int>(j["knots"].size()), 11);
  EXPECT_FALSE(rv.err.empty()) << "per-iteration log on stderr";
  const CliRun quiet = run_mpm({"plan", "--N", "10", "--json"});
  EXPECT_LT(quiet.err.size(), rv.err.size()) << "--verbose adds the log";
}

TEST(CliPlan, RateSetsTheSampleCount) {
  const fs::path dir = fresh_dir("plan-rate");
  const std::vector<std::string> a{"plan", "--N", "10", "--rate", "250", "--json", "--out", dir.string()};
  const CliRun r = run_mpm(a);
  ASSERT_EQ(r.exit_code, 0) << describe(a, r);
  const json j = json::parse(r.out);
  const Csv samples = read_csv(dir / "samples.csv");
  const double T = j["duration"].get<double>();
  EXPECT_NEAR(static_cast<double>(samples.rows.size()), std::floor(T * 250) + 1, 1.0);
  ASSERT_GE(samples.rows.size(), 2u);
  EXPECT_NEAR(samples.rows[1][0], 1.0 / 250, 1e-12);
  EXPECT_EQ(read_csv(dir / "knots.csv").rows.size(), 11u);
}

// Selection only: whether that solver converges here is the planner tests' business (exit 0 or 1).
TEST(CliPlan, SolverOptionSelectsTheSolver) {
  const std::vector<std::string> a{"plan", "--N", "10", "--solver", "lbfgs", "--json"};
  const CliRun r = run_mpm(a);
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << describe(a, r);
  json j;
  ASSERT_NO_THROW(j = json::parse(r.out)) << describe(a, r);
  EXPECT_EQ(r.exit_code == 0, j["status"] == "converged") << "exit code follows the status";
  EXPECT_NE(j.value("solver", "").find("lbfgs"), std::string::npos) << j.value("solver", "");
  EXPECT_EQ(static_cast<int>(j["knots"].size()), 11);
}

// ---- task files: exit code 1 on a failed solve, robot resolution, --N override ------------------

fs::path write_task(const std::string& stem, const std::string& extra) {
  const fs::path p = fresh_path(stem).string() + ".yaml";
  std::ofstream(p) << "name: " << stem << "\n"
                   << "start:\n  q: [0, 0, 1.3, 0.8, 1.4]\n"
                   << "goal:\n  q: [1, 0.8, 1.1, 1.2, 1.1]\n"
                   << "weights:\n  U: 0.1\n  w_t: 1\n"
                   << "N: 10\n"
                   << extra;
  return p;
}

TEST(CliPlanTask, UnconvergedSolveExitsOneAndStillReports) {
  const fs::path task = write_task("capped", "solver:\n  max_iterations: 2\n");
  const fs::path dir = fresh_dir("capped-out");
  const std::vector<std::string> a{"plan", task.string(), "--json", "--out", dir.string()};
  const CliRun r = run_mpm(a);
  EXPECT_EQ(r.exit_code, 1) << describe(a, r);
  json j;
  ASSERT_NO_THROW(j = json::parse(r.out)) << describe(a, r);
  EXPECT_NE(j["status"], "converged");
  EXPECT_FALSE(j.value("message", "").empty()) << "says why";
  EXPECT_EQ(static_cast<int>(j["knots"].size()), 11);
  json file;
  ASSERT_NO_THROW(file = json::parse(slurp(dir / "trajectory.json")));
  EXPECT_EQ(file, j);
  EXPECT_TRUE(fs::exists(dir / "knots.csv") && fs::exists(dir / "samples.csv"));
}

TEST(CliPlanTask, TimeLimitOptionOverridesTheTasks) {
  // Runs `mpm plan TASK EXTRA... --json`, expects `exit_code` and returns the result's status.
  auto status_of = [](const fs::path& task, std::vector<std::string> extra, int exit_code) {
    std::vector<std::string> a{"plan", task.string()};
    a.insert(a.end(), extra.begin(), extra.end());
    a.push_back("--json");
    const CliRun r = run_mpm(a);
    EXPECT_EQ(r.exit_code, exit_code) << describe(a, r);
    json j;
    EXPECT_NO_THROW(j = json::parse(r.out)) << describe(a, r);
    return j.is_object() ? j.value("status", "") : "";
  };
  // A generous task limit cut to a microsecond: the solve stops at time_limit, exit 1.
  const fs::path long_limit = write_task("long-limit", "solver:\n  time_limit: 600\n");
  EXPECT_EQ(status_of(long_limit, {"--time-limit", "1e-6"}, 1), "time_limit");
  // A task limit too short to converge, lifted from the command line.
  const fs::path short_limit = write_task("short-limit", "solver:\n  time_limit: 1e-6\n");
  EXPECT_EQ(status_of(short_limit, {}, 1), "time_limit");
  EXPECT_EQ(status_of(short_limit, {"--time-limit", "600"}, 0), "converged");
}

TEST(CliPlanTask, RobotOptionOverridesTheTasksRobotAndNOverridesN) {
  const fs::path missing_robot = scratch_dir() / "no-such-robot.yaml";
  const fs::path task = write_task("robot-named", "robot: " + missing_robot.string() + "\n");
  // The task's robot is used ...
  expect_failure({"plan", task.string(), "--json"}, {missing_robot.string()});
  // ... unless --robot overrides it; --N overrides the task's N.
  const std::string shipped = std::string(MPM_SOURCE_DIR) + "/examples/robots/thesis.yaml";
  const std::vector<std::string> a{"plan", task.string(), "--robot", shipped, "--N", "12", "--json"};
  const CliRun r = run_mpm(a);
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << describe(a, r);
  const json j = json::parse(r.out);
  EXPECT_EQ(static_cast<int>(j["knots"].size()), 13);
  // A task file with an unknown key is bad input naming the file and the key.
  const fs::path bad = write_task("bad-key", "colour: blue\n");
  expect_failure({"plan", bad.string(), "--json"}, {bad.string(), "colour"});
}

// ---- bad input: exit 2, the input named, nothing on stdout, no files ------------------------------

namespace {
// Exit 2, stderr names every item of `names`, stdout empty.
void expect_bad(const std::vector<std::string>& args, const std::vector<std::string>& names) {
  const CliRun r = run_mpm(args);
  const std::string d = describe(args, r);
  EXPECT_EQ(r.exit_code, 2) << d;
  EXPECT_EQ(r.out.find_first_not_of(" \t\r\n"), std::string::npos) << "stdout not empty: " << d;
  for (const auto& n : names) EXPECT_NE(r.err.find(n), std::string::npos) << "stderr lacks '" << n << "': " << d;
}
}  // namespace

TEST(CliPlanBadInput, NamesTheInput) {
  expect_bad({"plan", "--solver", "simplex", "--json"}, {"--solver", "simplex"});
  const std::string missing = (scratch_dir() / "no-such-task.yaml").string();
  expect_bad({"plan", missing, "--json"}, {missing});
  expect_bad({"plan", "--N", "nan", "--json"}, {"--N", "nan"});
  expect_bad({"plan", "--N", "2.5", "--json"}, {"--N"});
  expect_bad({"plan", "--N", "1", "--json"}, {"--N"});
  expect_bad({"plan", "--rate", "0", "--json"}, {"--rate"});
  expect_bad({"plan", "--rate", "nan", "--json"}, {"--rate"});
  expect_bad({"plan", "--rate", "-5", "--json"}, {"--rate"});
  expect_bad({"plan", "--robot", missing, "--json"}, {missing});
  expect_bad({"pareto", "--points", "1", "--json"}, {"--points"});
}

TEST(CliPlanBadInput, FailingRunsLeaveNoFileBehind) {
  // A regular file where a parent folder of --out should be.
  const fs::path blocker = fresh_dir("blocker");
  { std::ofstream(blocker) << "not a folder\n"; }
  const fs::path under_file = blocker / "out";
  expect_bad({"plan", "--N", "10", "--json", "--out", under_file.string()}, {"--out"});
  EXPECT_EQ(slurp(blocker), "not a folder\n");
  // --out naming an existing file.
  expect_bad({"plan", "--N", "10", "--json", "--out", blocker.string()}, {"--out"});
  EXPECT_EQ(slurp(blocker), "not a folder\n");

  // Bad task or options with a fresh --out: the folder is never created.
  const fs::path out = fresh_dir("never-created");
  const std::string missing = (scratch_dir() / "no-such-task.yaml").string();
  expect_bad({"plan", missing, "--out", out.string()}, {missing});
  expect_bad({"plan", "--solver", "nope", "--out", out.string()}, {"--solver"});
  expect_bad({"plan", "--rate", "0", "--out", out.string()}, {"--rate"});
  expect_bad({"pareto", "--points", "3", "--solver", "nope", "--out", out.string()}, {"--solver"});
  EXPECT_FALSE(fs::exists(out));

  // A read-only folder (meaningless as root, who may write anyway).
  if (::geteuid() != 0) {
    const fs::path ro = fresh_dir("read-only");
    fs::create_directories(ro);
    fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
    expect_bad({"plan", "--N", "10", "--json", "--out", (ro / "out").string()}, {"--out"});
    std::vector<fs::path> left;
    for (const auto& e : fs::directory_iterator(ro)) left.push_back(e.path());
    EXPECT_TRUE(left.empty());
    fs::permissions(ro, fs::perms::owner_all);
  }
}

// ---- plan_result_from_json names the field -------------------------------------------------------

TEST(PlanJson, ReaderNamesTheBadField) {
  const json good = run_json({"plan", "--N", "10", "--json"});
  ASSERT_TRUE(good.contains("knots"));
  auto expect_error = [&](const json& bad, const std::string& field) {
    try {
      mpm::plan_result_from_json(bad, "result.json");
      ADD_FAILURE() << "accepted a result with a bad " << field;
    } catch (const mpm::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("result.json"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  json b = good;
  b["knots"][3]["q"] = json::array({1, 2, 3});
  expect_error(b, "knots[3].q");
  b = good;
  b["knots"][2].erase("tau");
  expect_error(b, "knots[2].tau");
  b = good;
  b["objective"]["energy"] = "a lot";
  expect_error(b, "objective.energy");
  b = good;
  b.erase("status");
  expect_error(b, "status");
  b = good;
  b["iterations"]["inner"] = 2.5;
  expect_error(b, "iterations.inner");
  b = good;
  b["knots"][1]["h"] = -0.1;
  expect_error(b, "knots[1].h");
  EXPECT_NO_THROW(mpm::plan_result_from_json(good, "result.json"));
}

// ---- the time–energy front -------------------------------------------------------------------------

TEST(CliPareto, FrontIsMonotoneAndConverged) {
  const fs::path dir = fresh_dir("pareto-out");
  // N = 20 keeps the six solves (two anchors, four points) short.
  const std::vector<std::string> a =
      mpm_test::scaled_time_limit({"pareto", "--points", "4", "--N", "20", "--json", "--out", dir.string()});
  const CliRun r = run_mpm(a);
  ASSERT_EQ(r.exit_code, 0) << describe(a, r);
  json j;
  ASSERT_NO_THROW(j = json::parse(r.out)) << describe(a, r);
  ASSERT_TRUE(j.contains("points") && j["points"].is_array());
  ASSERT_EQ(j["points"].size(), 4u);
  ASSERT_TRUE(j["min_time"].is_number() && j["min_energy"].is_number()) << j.dump();
  const double t_star = j["min_time"].get<double>(), e_star = j["min_energy"].get<double>();
  EXPECT_GT(t_star, 0);
  EXPECT_GT(e_star, 0);
  const json& P = j["points"];
  for (size_t i = 0; i < P.size(); ++i) {
    for (const char* k : {"weight_time", "weight_energy", "duration", "energy"})
      ASSERT_TRUE(P[i].contains(k) && P[i][k].is_number()) << k;
    EXPECT_EQ(P[i]["status"], "converged") << "point " << i;
    const double alpha = 1.0 - static_cast<double>(i) / 3;
    EXPECT_NEAR(P[i]["weight_time"].get<double>(), alpha, 1e-12);
    EXPECT_NEAR(P[i]["weight_energy"].get<double>(), 1 - alpha, 1e-12);
    // The anchors are the single-objective optima: no point beats them on their own objective
    // by more than the solver tolerance (1e-6 on the scaled rows).
    EXPECT_GE(P[i]["duration"].get<double>(), t_star * (1 - 1e-4)) << "point " << i;
    EXPECT_GE(P[i]["energy"].get<double>(), e_star * (1 - 1e-4)) << "point " << i;
    if (i > 0) {
      EXPECT_GE(P[i]["duration"].get<double>(), P[i - 1]["duration"].get<double>() - 1e-6) << "point " << i;
      EXPECT_LE(P[i]["energy"].get<double>(), P[i - 1]["energy"].get<double>() + 1e-6) << "point " << i;
    }
  }
  // The alpha = 1 point is the minimum-time problem itself.
  EXPECT_NEAR(P[0]["duration"].get<double>(), t_star, 1e-3 * t_star);
  // The trade-off is real: the ends differ.
  EXPECT_GT(P[3]["duration"].get<double>(), P[0]["duration"].get<double>() * 1.01);
  EXPECT_LT(P[3]["energy"].get<double>(), P[0]["energy"].get<double>() * 0.99);

  json file;
  ASSERT_NO_THROW(file = json::parse(slurp(dir / "pareto.json")));
  EXPECT_EQ(file, j);
  const Csv csv = read_csv(dir / "pareto.csv");
  EXPECT_EQ(csv.header, "weight_time,weight_energy,duration,energy,status,max_violation");
  ASSERT_EQ(csv.rows.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(csv.rows[i][2], P[i]["duration"].get<double>(), 1e-12);
    EXPECT_NEAR(csv.rows[i][3], P[i]["energy"].get<double>(), 1e-9);
  }
}

// ---- a world-frame goal pose ---------------------------------------------------------------------

TEST(CliPlan, PoseGoalTaskReachesThePose) {
  const fs::path task = fs::path(MPM_SOURCE_DIR) / "examples/tasks/cartesian_via_point.yaml";
  ASSERT_TRUE(fs::exists(task)) << task << " is shipped";
  const std::vector<std::string> a = mpm_test::scaled_time_limit({"plan", task.string(), "--json"});
  const CliRun r = run_mpm(a);
  ASSERT_EQ(r.exit_code, 0) << describe(a, r);
  const json j = json::parse(r.out);
  EXPECT_EQ(j["status"], "converged");
  const json& last = j["knots"].back();
  // The goal pose as the task file states it (read by the task reader, not by the planner).
  const mpm::planning::Task t = mpm::load_task(task.string());
  ASSERT_EQ(t.goal.kind, mpm::planning::Goal::Kind::pose) << "the example's goal is not a pose";
  const Eigen::Vector4d goal = t.goal.pose;
  // Re-check with mpm fk from the last knot's joints and base, not the printed pose.
  const Vec5 q = vec5(last["q"]);
  const auto base = vec(last["base"]);
  std::vector<std::string> args = concat({"fk"}, five("--joints", q));
  args = concat(args, {"--base", num(base[0]), num(base[1]), num(base[2]), "--json"});
  const auto pose = vec(run_json(args)["pose"]);
  ASSERT_EQ(pose.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(pose[i], goal[i], 1e-5) << "pose[" << i << "]";
  for (double v : vec5(last["qd"])) EXPECT_NEAR(v, 0, 1e-5);
}
