// Dynamics timings (Google Benchmark). Run: build/bin/bench_dynamics
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "mpm/control/task_space.hpp"
#include "mpm/dynamics/dynamics.hpp"

namespace {

struct State {
  mpm::Vector5 q, qd, qdd;
};

const std::vector<State>& states() {
  static const std::vector<State> s = [] {
    std::vector<State> out;
    const mpm::Model& model = mpm::default_model();
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> th(0.75, 1.55), u(-1, 1);
    while (out.size() < 64) {
      State st;
      st.q << u(rng), u(rng), th(rng), th(rng), th(rng);
      if (!mpm::delta_fk(model, st.q.tail<3>()).ok) continue;
      for (int i = 0; i < 5; ++i) {
        st.qd[i] = u(rng);
        st.qdd[i] = 3 * u(rng);
      }
      out.push_back(st);
    }
    return out;
  }();
  return s;
}

void BM_InverseDynamics(benchmark::State& state) {
  const mpm::Model& model = mpm::default_model();
  mpm::DynamicsData data(model);
  size_t i = 0;
  for (auto _ : state) {
    const State& s = states()[i++ & 63];
    benchmark::DoNotOptimize(mpm::inverse_dynamics(model, data, s.q, s.qd, s.qdd));
  }
}
BENCHMARK(BM_InverseDynamics);

void BM_DynamicsTerms(benchmark::State& state) {
  const mpm::Model& model = mpm::default_model();
  mpm::DynamicsData data(model);
  size_t i = 0;
  for (auto _ : state) {
    const State& s = states()[i++ & 63];
    mpm::dynamics_terms(model, data, s.q, s.qd);
    benchmark::DoNotOptimize(data.M);
  }
}
BENCHMARK(BM_DynamicsTerms);

void BM_ForwardDynamics(benchmark::State& state) {
  const mpm::Model& model = mpm::default_model();
  mpm::DynamicsData data(model);
  size_t i = 0;
  for (auto _ : state) {
    const State& s = states()[i++ & 63];
    benchmark::DoNotOptimize(mpm::forward_dynamics(model, data, s.q, s.qd, s.qdd));
  }
}
BENCHMARK(BM_ForwardDynamics);

void BM_InverseDynamicsDerivatives(benchmark::State& state) {
  const mpm::Model& model = mpm::default_model();
  mpm::DynamicsData data(model);
  size_t i = 0;
  for (auto _ : state) {
    const State& s = states()[i++ & 63];
    mpm::inverse_dynamics_derivatives(model, data, s.q, s.qd, s.qdd);
    benchmark::DoNotOptimize(data.dtau_ds);
  }
}
BENCHMARK(BM_InverseDynamicsDerivatives);

// One controller step: kinematics + derivatives + dynamics terms + task-space law.
void BM_ControllerStep(benchmark::State& state) {
  const mpm::Model& model = mpm::default_model();
  mpm::Data kin(model);
  mpm::DynamicsData dyn(model);
  mpm::TaskSpaceDynamics ts;
  mpm::TaskReference ref;
  const mpm::ControllerGains gains;
  size_t i = 0;
  for (auto _ : state) {
    const State& s = states()[i++ & 63];
    const mpm::BasePose base{0.1, 0.2, 0.3};
    mpm::task_space_dynamics(model, kin, dyn, base, s.q, s.qd, ts);
    ref.x.head<4>() = kin.pose;
    benchmark::DoNotOptimize(mpm::task_space_control(ts, kin.pose, 0.0, ref, gains));
  }
}
BENCHMARK(BM_ControllerStep);

}  // namespace

BENCHMARK_MAIN();
