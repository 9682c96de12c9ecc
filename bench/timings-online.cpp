// Online planner latency (docs/online.md): the prediction alone (ANFIS -> duration and shape),
// the whole answer (discretisation, safety pass, knots with torques and poses), and the offline
// solve of the same pairs, on the shipped model examples/models/online_default.json.
//   build/bench/bench_online [--model FILE] [--benchmark_...]
// Each online benchmark also reports the median and p99 of single-query latencies (counters
// median_us, p99_us), measured with steady_clock around each call.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "mpm/dynamics/dynamics.hpp"
#include "mpm/io/error.hpp"
#include "mpm/planning/online.hpp"
#include "mpm/planning/planner.hpp"

namespace {

using namespace mpm;
using namespace mpm::planning;

std::string g_model_path = std::string(MPM_SOURCE_DIR) + "/examples/models/online_default.json";

const OnlineModel& online_model() {
  static const OnlineModel om = load_online_model(g_model_path);
  return om;
}

// 64 random feasible pairs (the dataset's box: wheels in [-2, 2], Delta joints 0.05 inside).
const std::vector<std::pair<Vector5, Vector5>>& pairs() {
  static const std::vector<std::pair<Vector5, Vector5>> p = [] {
    const Model& m = default_model();
    std::mt19937_64 rng(424242);
    std::uniform_real_distribution<double> u(0, 1);
    DynamicsData dyn;
    std::vector<std::pair<Vector5, Vector5>> out;
    while (out.size() < 64) {
      Vector5 a, b;
      for (int i = 0; i < 5; ++i) {
        const double lo = i < 2 ? -2.0 : m.limits.q_min[i] + 0.05, hi = i < 2 ? 2.0 : m.limits.q_max[i] - 0.05;
        a[i] = lo + (hi - lo) * u(rng);
        b[i] = lo + (hi - lo) * u(rng);
      }
      bool ok = true;
      for (const Vector5& q : {a, b}) {
        try {
          const Vector5 tau = inverse_dynamics(m, dyn, q, Vector5::Zero(), Vector5::Zero());
          ok = ok && (tau.array() <= m.limits.tau_max.array()).all() && (tau.array() >= m.limits.tau_min.array()).all();
        } catch (const InputError&) {
          ok = false;
        }
      }
      if (ok) out.emplace_back(a, b);
    }
    return out;
  }();
  return p;
}

void latency_counters(benchmark::State& state, std::vector<double>& us) {
  if (us.empty()) return;
  std::sort(us.begin(), us.end());
  state.counters["median_us"] = us[us.size() / 2];
  state.counters["p99_us"] = us[std::min(us.size() - 1, static_cast<size_t>(0.99 * us.size()))];
}

void BM_OnlinePredict(benchmark::State& state) {
  const Model& m = default_model();
  const OnlineModel& om = online_model();
  OnlineWorkspace ws(om);
  const auto& p = pairs();
  std::vector<double> us;
  size_t i = 0;
  for (auto _ : state) {
    const auto& [a, b] = p[i++ % p.size()];
    const auto t0 = std::chrono::steady_clock::now();
    OnlineShape sh = predict_shape(m, om, ws, a, b);
    benchmark::DoNotOptimize(sh.duration);
    us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
  }
  latency_counters(state, us);
}
BENCHMARK(BM_OnlinePredict);

void BM_OnlinePlan(benchmark::State& state) {
  const Model& m = default_model();
  const OnlineModel& om = online_model();
  OnlineWorkspace ws(om);
  OnlineOptions opt;
  opt.dense_samples = static_cast<int>(state.range(0));
  opt.retry_stretched = state.range(1) != 0;
  opt.retime = state.range(2) != 0;
  const auto& p = pairs();
  std::vector<double> us;
  size_t i = 0, scaled = 0, retimed = 0;
  for (auto _ : state) {
    const auto& [a, b] = p[i++ % p.size()];
    const auto t0 = std::chrono::steady_clock::now();
    OnlineResult r = online_plan(m, om, ws, a, b, {}, opt);
    benchmark::DoNotOptimize(r.plan.duration);
    us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    scaled += r.scaled;
    retimed += r.retimed;
  }
  latency_counters(state, us);
  state.counters["scaled_fraction"] = static_cast<double>(scaled) / std::max<size_t>(1, i);
  state.counters["retimed_fraction"] = static_cast<double>(retimed) / std::max<size_t>(1, i);
}
// Arguments: dense samples per interval, retry_stretched (0 / 1), retime (0 / 1).
BENCHMARK(BM_OnlinePlan)
    ->Args({0, 1, 1})
    ->Args({4, 1, 1})
    ->Args({10, 1, 1})
    ->Args({4, 0, 1})
    ->Args({4, 1, 0})
    ->Args({4, 0, 0});

void BM_OfflinePlan(benchmark::State& state) {
  // The same pairs solved by the offline planner (its default solver, the model's N and weights).
  const Model& m = default_model();
  const OnlineModel& om = online_model();
  const auto& p = pairs();
  size_t i = 0;
  for (auto _ : state) {
    const auto& [a, b] = p[i++ % p.size()];
    Task t = thesis_case(ThesisCase::time_energy, om.N);
    t.weights = om.weights;
    t.start_q = a;
    t.goal.q = b;
    PlanResult r = plan(m, t);
    benchmark::DoNotOptimize(r.duration);
  }
}
BENCHMARK(BM_OfflinePlan)->Unit(benchmark::kMillisecond)->Iterations(32);

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], "--model") == 0) g_model_path = argv[i + 1];
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--model") == 0) {
      ++i;
      continue;
    }
    rest.push_back(argv[i]);
  }
  int n = static_cast<int>(rest.size());
  benchmark::Initialize(&n, rest.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
