// Learning timings (Google Benchmark). Run: build/bin/bench_learning
// NeFIK (learned Delta IK, pure ANFIS and with its Newton refinement) against the closed-form
// delta_ik on the same 256 reachable positions; and one ANFIS evaluate() at the online
// planner's size (19 inputs, 41 outputs, about 30 rules), built by training on random data.
// Models are trained at start-up (a few seconds), not loaded, so that the benchmark needs no file.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "mpm/kinematics/delta.hpp"
#include "mpm/learning/anfis.hpp"
#include "mpm/learning/nefik.hpp"

namespace {

using namespace mpm;
using namespace mpm::learning;

const std::vector<Vector3>& positions() {
  static const std::vector<Vector3> p = [] {
    Eigen::MatrixXd P, T;
    sample_nefik_positions(default_model(), 256, 42, P, T);
    std::vector<Vector3> out;
    out.reserve(P.rows());
    for (int k = 0; k < P.rows(); ++k) out.push_back(P.row(k).transpose());
    return out;
  }();
  return p;
}

const NefikModel& nefik() {
  static const NefikModel m = train_nefik(default_model(), default_nefik_train_options());
  return m;
}

void BM_DeltaIkClosedForm(benchmark::State& state) {
  const Model& model = default_model();
  const auto& p = positions();
  size_t k = 0;
  for (auto _ : state) {
    DeltaIkResult r = delta_ik(model, p[k]);
    benchmark::DoNotOptimize(r);
    k = (k + 1) % p.size();
  }
}
BENCHMARK(BM_DeltaIkClosedForm);

// Arg: Newton steps after the ANFIS guess (0: pure ANFIS; 2: the default model's).
void BM_NefikIk(benchmark::State& state) {
  const Model& model = default_model();
  const NefikModel& m = nefik();
  NefikWorkspace ws(m);
  const auto& p = positions();
  const int steps = static_cast<int>(state.range(0));
  size_t k = 0;
  for (auto _ : state) {
    Vector3 th = nefik_ik(model, m, ws, p[k], steps);
    benchmark::DoNotOptimize(th);
    k = (k + 1) % p.size();
  }
  state.counters["rules"] = m.anfis.rules();
}
BENCHMARK(BM_NefikIk)->Arg(0)->Arg(2);

// An ANFIS of the online planner's size (19 inputs, the pair_timing features, and 41 outputs;
// see planning/online.hpp), trained briefly on a smooth random map; clustering capped at 30 rules.
const Anfis& planner_sized_anfis() {
  static const Anfis a = [] {
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-1, 1);
    const int n = 1500, inputs = 19, outputs = 41;
    Eigen::MatrixXd W(inputs, outputs);
    for (int i = 0; i < inputs; ++i)
      for (int o = 0; o < outputs; ++o) W(i, o) = u(rng);
    Eigen::MatrixXd X(n, inputs), Y(n, outputs);
    for (int k = 0; k < n; ++k)
      for (int i = 0; i < inputs; ++i) X(k, i) = u(rng);
    Y = (X * W).array().sin();
    TrainOptions o;
    o.cluster_outputs = false;
    o.clustering.radius = 0.5;
    o.clustering.max_clusters = 30;
    o.max_epochs = 2;
    return train_anfis(X, Y, o);
  }();
  return a;
}

void BM_AnfisEvaluatePlannerSize(benchmark::State& state) {
  const Anfis& a = planner_sized_anfis();
  AnfisWorkspace ws(a);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Eigen::VectorXd> xs(64, Eigen::VectorXd(a.inputs()));
  for (auto& x : xs)
    for (int i = 0; i < a.inputs(); ++i) x[i] = u(rng);
  size_t k = 0;
  for (auto _ : state) {
    const Eigen::VectorXd& y = evaluate(a, ws, xs[k]);
    benchmark::DoNotOptimize(y.data());
    k = (k + 1) % xs.size();
  }
  state.counters["rules"] = a.rules();
  state.counters["inputs"] = a.inputs();
  state.counters["outputs"] = a.outputs();
}
BENCHMARK(BM_AnfisEvaluatePlannerSize);

}  // namespace

BENCHMARK_MAIN();
