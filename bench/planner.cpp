// mpm-bench-planner: wall-clock race of the planner's solvers on the thesis's three cases
// (SPEC §8: peers in the same run, reported as ratios).
//
//   mpm-bench-planner [--json] [--quick] [--runs R] [--solvers a,b,...] [--cases 1,2,3]
//                     [--N 25,50,...] [--time-limit S] [--reference NAME]
//
// For every case, N and solver: one untimed warm-up plan(), then R timed runs (steady_clock
// around plan()). A solver whose warm-up takes longer than 10 s gets a single timed run
// (`runs_done` says how many were made). Each solve is capped by task.solver.time_limit. The
// planner's dense refinement is off for every solver, so that all solve the same transcription.
// The table gives each median as a ratio to the reference solver's (the planner's default,
// `newton`: "default" and "newton" both select the augmented Lagrangian with the Newton inner
// solver) on the same case and N.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <set>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "mpm/io/error.hpp"
#include "mpm/io/json.hpp"
#include "mpm/model/model.hpp"
#include "mpm/planning/planner.hpp"
#include "mpm/planning/task.hpp"

namespace {

using nlohmann::json;
namespace planning = mpm::planning;

constexpr double kSlowWarmupS = 10;

struct Row {
  int case_id = 0;
  int N = 0;
  std::string solver;
  double median_ms = 0, min_ms = 0;
  double objective = 0, max_violation = 0;
  std::string status;
  int iterations = 0;
  int runs_done = 0;
  double warmup_ms = 0;
};

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

std::vector<int> int_list(const std::string& s, const std::string& name, int lo, int hi) {
  std::vector<int> out;
  for (const std::string& item : split(s)) {
    size_t used = 0;
    int v = 0;
    try {
      v = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || v < lo || v > hi)
      throw mpm::InputError(
          name, "expected integers in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + item + "'");
    out.push_back(v);
  }
  if (out.empty()) throw mpm::InputError(name, "empty list");
  return out;
}

json machine() {
  json m;
  m["nproc"] = std::thread::hardware_concurrency();
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  std::string model = "unknown";
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) model = line.substr(line.find_first_not_of(" \t", colon + 1));
      break;
    }
  m["cpu"] = model;
#ifdef NDEBUG
  m["build"] = "release";
#else
  m["build"] = "debug";
#endif
  return m;
}

double elapsed_ms(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

Row bench_one(const mpm::Model& model, planning::Task task, int case_id, const std::string& solver, int runs,
              double time_limit) {
  Row row;
  row.case_id = case_id;
  row.N = task.N;
  row.solver = solver;
  task.solver.solver = solver;
  task.solver.time_limit = time_limit;
  task.solver.verbose = false;
  // The race is one solve of the same transcription by every solver: the planner's dense
  // refinement (re-solves with rows added between the knots, docs/planning.md) is off.
  task.solver.dense_refinements = 0;
  planning::PlanResult r;
  try {
    auto t0 = std::chrono::steady_clock::now();
    r = planning::plan(model, task);
    row.warmup_ms = elapsed_ms(t0, std::chrono::steady_clock::now());
    const int n = row.warmup_ms > kSlowWarmupS * 1000 ? 1 : runs;
    std::vector<double> times;
    for (int i = 0; i < n; ++i) {
      t0 = std::chrono::steady_clock::now();
      r = planning::plan(model, task);
      times.push_back(elapsed_ms(t0, std::chrono::steady_clock::now()));
    }
    std::sort(times.begin(), times.end());
    const size_t m = times.size();
    row.median_ms = m % 2 ? times[m / 2] : (times[m / 2 - 1] + times[m / 2]) / 2;
    row.min_ms = times.front();
    row.runs_done = static_cast<int>(m);
    row.objective = r.objective.total;
    row.max_violation = r.max_violation;
    row.status = r.status;
    row.iterations = r.inner_iterations;
  } catch (const std::exception& e) {
    row.status = std::string("error: ") + e.what();
    row.median_ms = row.min_ms = std::numeric_limits<double>::quiet_NaN();
    row.objective = row.max_violation = std::numeric_limits<double>::quiet_NaN();
  }
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mpm-bench-planner — wall-clock race of the planner's solvers on the thesis cases"};
  bool as_json = false, quick = false;
  int runs = 5;
  double time_limit = 60;
  std::string solvers_s = "newton,lbfgs,ipopt-dense,ipopt-sparse,nlopt-auglag,nlopt-slsqp";
  std::string cases_s = "1,2,3", n_s;
  std::string reference = "newton";
  app.add_flag("--json", as_json, "print one JSON object {machine, runs} on stdout");
  app.add_flag("--quick", quick, "N = 50 only");
  app.add_option("--runs", runs, "timed runs per solver, case and N (default 5)");
  app.add_option("--solvers", solvers_s, "comma-separated solver names (default: all six)");
  app.add_option("--cases", cases_s, "comma-separated thesis cases 1, 2, 3 (default: all)");
  app.add_option("--N", n_s, "comma-separated numbers of intervals (default 25,50,100,200; --quick: 50)");
  app.add_option("--time-limit", time_limit, "per-solve wall-clock cap in seconds (default 60)");
  app.add_option("--reference", reference, "solver the table's ratios refer to (default newton)");
  CLI11_PARSE(app, argc, argv);

  std::vector<Row> rows;
  try {
    if (runs < 1 || runs > 1000) throw mpm::InputError("--runs", "must lie in [1, 1000]");
    if (!(time_limit > 0) || !std::isfinite(time_limit)) throw mpm::InputError("--time-limit", "must be positive");
    const std::vector<std::string> solvers = split(solvers_s);
    if (solvers.empty()) throw mpm::InputError("--solvers", "empty list");
    for (const auto& s : solvers)
      if (!planning::is_solver_name(s)) throw mpm::InputError("--solvers", "unknown solver '" + s + "'");
    const std::vector<int> cases = int_list(cases_s, "--cases", 1, 3);
    const std::vector<int> Ns = n_s.empty() ? (quick ? std::vector<int>{50} : std::vector<int>{25, 50, 100, 200})
                                            : int_list(n_s, "--N", 2, 5000);

    const mpm::Model& base = mpm::default_model();
    for (int c : cases)
      for (int N : Ns) {
        const planning::Task task = planning::thesis_case(static_cast<planning::ThesisCase>(c), N);
        const mpm::Model model = planning::apply_limit_overrides(base, task);
        planning::validate_task(model, task);
        for (const auto& s : solvers) {
          std::fprintf(stderr, "case %d  N %4d  %-13s ...", c, N, s.c_str());
          std::fflush(stderr);
          rows.push_back(bench_one(model, task, c, s, runs, time_limit));
          const Row& r = rows.back();
          std::fprintf(stderr, " %10.2f ms  %s\n", r.median_ms, r.status.c_str());
        }
      }
  } catch (const mpm::InputError& e) {
    std::cerr << "mpm-bench-planner: error: " << e.what() << "\n";
    return 2;
  }

  if (as_json) {
    json j;
    j["machine"] = machine();
    j["time_limit_s"] = time_limit;
    j["runs_requested"] = runs;
    json arr = json::array();
    for (const Row& r : rows)
      arr.push_back({{"case", r.case_id},
                     {"N", r.N},
                     {"solver", r.solver},
                     {"median_ms", mpm::json_number(r.median_ms)},
                     {"min_ms", mpm::json_number(r.min_ms)},
                     {"warmup_ms", mpm::json_number(r.warmup_ms)},
                     {"objective", mpm::json_number(r.objective)},
                     {"max_violation", mpm::json_number(r.max_violation)},
                     {"status", r.status},
                     {"iterations", r.iterations},
                     {"runs_done", r.runs_done}});
    j["runs"] = std::move(arr);
    std::cout << j.dump(2) << "\n";
    return 0;
  }

  std::map<std::pair<int, int>, double> ref;
  std::set<std::pair<int, int>> ref_converged;
  for (const Row& r : rows)
    if (r.solver == reference) {
      ref[{r.case_id, r.N}] = r.median_ms;
      if (r.status == "converged") ref_converged.insert({r.case_id, r.N});
    }
  const json m = machine();
  std::printf("%s, %d threads; median of %d timed runs (after one warm-up); ratio = median / %s's (both converged)\n",
              m["cpu"].get<std::string>().c_str(), m["nproc"].get<int>(), runs, reference.c_str());
  std::printf("%-4s %5s  %-13s %12s %12s %7s  %-15s %12s %10s %6s %4s\n", "case", "N", "solver", "median ms", "min ms",
              "ratio", "status", "objective", "max viol", "iters", "runs");
  for (const Row& r : rows) {
    const auto it = ref.find({r.case_id, r.N});
    const double ratio =
        it != ref.end() && it->second > 0 ? r.median_ms / it->second : std::numeric_limits<double>::quiet_NaN();
    // A ratio compares like with like only when both solves converged.
    char ratio_s[16] = "      -";
    if (r.status == "converged" && ref_converged.count({r.case_id, r.N}) && std::isfinite(ratio))
      std::snprintf(ratio_s, sizeof ratio_s, "%7.2f", ratio);
    std::printf("%-4d %5d  %-13s %12.2f %12.2f %s  %-15s %12.6g %10.2e %6d %4d\n", r.case_id, r.N, r.solver.c_str(),
                r.median_ms, r.min_ms, ratio_s, r.status.substr(0, 15).c_str(), r.objective, r.max_violation,
                r.iterations, r.runs_done);
  }
  return 0;
}
