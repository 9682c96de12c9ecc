// Dataset throughput (docs/dataset.md): trajectories per second of generate_dataset on 1 and 2
// threads, 8 records of thesis case 3 at N = 20 per iteration (the defaults of `mpm dataset`).
// Each iteration solves a fresh block of indices (the seed advances), so that the figure is an
// average over pairs rather than the time of 8 fixed ones.
#include <benchmark/benchmark.h>
#include <time.h>

#include "mpm/model/model.hpp"
#include "mpm/planning/dataset.hpp"

namespace {

// CPU seconds of the whole process (every thread): the work per trajectory, which unlike the
// wall-clock rate does not depend on how many cores other programs leave free.
double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void BM_DatasetThroughput(benchmark::State& state) {
  const mpm::Model& model = mpm::default_model();
  mpm::planning::DatasetOptions o = mpm::planning::default_dataset_options();
  o.count = 8;
  o.threads = static_cast<int>(state.range(0));
  o.seed = 1;
  int records = 0, converged = 0;
  const double cpu0 = process_cpu_s();
  for (auto _ : state) {
    const mpm::planning::Dataset d = mpm::planning::generate_dataset(model, o);
    benchmark::DoNotOptimize(d.records.data());
    records += static_cast<int>(d.records.size());
    for (const auto& r : d.records) converged += r.status == "converged";
    ++o.seed;
  }
  const double cpu = process_cpu_s() - cpu0;
  state.counters["cpu_s_per_trajectory"] = records > 0 ? cpu / records : 0.0;
  state.counters["trajectories_per_s"] = benchmark::Counter(records, benchmark::Counter::kIsRate);
  state.counters["converged_fraction"] = records > 0 ? static_cast<double>(converged) / records : 0.0;
  state.counters["threads"] = static_cast<double>(o.threads);
}
// Real time: the work runs on the pool's threads, not the benchmark's.
BENCHMARK(BM_DatasetThroughput)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
