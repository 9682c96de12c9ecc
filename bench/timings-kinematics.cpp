// Kinematics timings (Google Benchmark). Run: build/bin/bench_kinematics
// Configurations cycle through a fixed set of random reachable samples so the branch predictor
// and caches see realistic variety; the results stay in Data (no allocation).
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "mpm/kinematics/kinematics.hpp"

namespace {

struct Samples {
  std::vector<mpm::Vector5> q;
  std::vector<mpm::Vector3> p;
  std::vector<mpm::BasePose> base;
};

const Samples& samples() {
  static const Samples s = [] {
    Samples out;
    const mpm::Model& model = mpm::default_model();
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> th(0.65, 1.65), ph(-3.1, 3.1);
    while (out.q.size() < 256) {
      mpm::Vector5 q;
      q << th(rng) - 1, th(rng) - 1, th(rng), th(rng), th(rng);
      const mpm::DeltaFkResult fk = mpm::delta_fk(model, q.tail<3>());
      if (!fk.ok) continue;
      out.q.push_back(q);
      out.p.push_back(fk.platform);
      out.base.push_back({ph(rng), ph(rng), ph(rng)});
    }
    return out;
  }();
  return s;
}

void BM_DeltaFK(benchmark::State& state) {
  const mpm::Model& model = mpm::default_model();
  const Samples& s = samples();
  size_t i = 0;
  for (auto _ : state) {
    auto r = mpm::delta_fk(model, s.q[i++ & 255].tail<3>());
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_DeltaFK);

void BM_DeltaIK(benchmark::State& state) {
  const mpm::Model& model = mpm::default_model();
  const Samples& s = samples();
  size_t i = 0;
  for (auto _ : state) {
    auto r = mpm::delta_ik(model, s.p[i++ & 255]);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_DeltaIK);

void BM_DeltaFK_Jp(benchmark::State& state) {
  const mpm::Model& model = mpm::default_model();
  const Samples& s = samples();
  mpm::Data data(model);
  size_t i = 0;
  for (auto _ : state) {
    const mpm::Vector5& q = s.q[i++ & 255];
    mpm::delta_forward_kinematics(model, data, q.tail<3>());
    mpm::delta_jacobians(model, data);
    benchmark::DoNotOptimize(data.Jp);
  }
}
BENCHMARK(BM_DeltaFK_Jp);

void BM_FK_J_Condition(benchmark::State& state) {
  const mpm::Model& model = mpm::default_model();
  const Samples& s = samples();
  mpm::Data data(model);
  size_t i = 0;
  for (auto _ : state) {
    const size_t k = i++ & 255;
    mpm::kinematic_analysis(model, data, s.base[k], s.q[k]);
    benchmark::DoNotOptimize(data.condition_number);
  }
}
BENCHMARK(BM_FK_J_Condition);

void BM_JacobianDerivatives(benchmark::State& state) {
  const mpm::Model& model = mpm::default_model();
  const Samples& s = samples();
  mpm::Data data(model);
  size_t i = 0;
  for (auto _ : state) {
    const size_t k = i++ & 255;
    mpm::forward_kinematics(model, data, s.base[k], s.q[k]);
    mpm::jacobian(model, data, s.base[k], s.q[k]);
    mpm::jacobian_derivatives(model, data, s.base[k], s.q[k]);
    benchmark::DoNotOptimize(data.dJ);
  }
}
BENCHMARK(BM_JacobianDerivatives);

void BM_IntegrateBaseConstantRates(benchmark::State& state) {
  const mpm::Model& model = mpm::default_model();
  mpm::BasePose pose{0.1, -0.2, 0.3};
  double w = 0.5;
  for (auto _ : state) {
    auto r = mpm::integrate_base(model, pose, w, 1.3, 0.01);
    benchmark::DoNotOptimize(r);
    w += 1e-9;
  }
}
BENCHMARK(BM_IntegrateBaseConstantRates);

void BM_IntegrateBaseLinearRates(benchmark::State& state) {
  const mpm::Model& model = mpm::default_model();
  mpm::BasePose pose{0.1, -0.2, 0.3};
  double w = 0.5;
  for (auto _ : state) {
    auto r = mpm::integrate_base(model, pose, w, 1.3, 2.0, -1.0, 0.05);
    benchmark::DoNotOptimize(r);
    w += 1e-9;
  }
}
BENCHMARK(BM_IntegrateBaseLinearRates);

}  // namespace

BENCHMARK_MAIN();
