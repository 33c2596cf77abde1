// Issue #28's figures in one run, each a ratio against a baseline measured in the same run:
//  - Example 4.1 in-process at the preset's sub-step vs at the 0.1 ms the presets used
//    before (target >= 4x), and the deviation between the two over the whole 60 s
//    (target <= 1e-6 m);
//  - the same with MuJoCo plants (target >= 10x real time at the preset's sub-step, deviation
//    from MuJoCo at 0.1 ms <= 1e-6 m);
//  - 64 and 256 random followers stepped on 2 threads vs 1 (target >= 1.7x on 2 cores).
// The load average is printed before and after: a figure taken on a busy machine is an
// upper bound on the time. Run: build/bin/armada_bench_speed
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <thread>

#include "armada/plants.hpp"
#include "armada/scenario.hpp"
#include "armada/simulator.hpp"
#include "armada/substep_check.hpp"
#include "bench_support.hpp"

namespace armada {
namespace {

const sim_duration kOld = sim_duration::from_ns(100'000);  // the presets' sub-step before #28

/// Wall seconds per simulated second of each benchmark's last run (for the summary).
std::map<std::string, double>& results() {
  static std::map<std::string, double> r;
  return r;
}

std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

scenario example41(plant_engine_kind engine) {
  scenario sc = load_scenario(std::string(ARMADA_SOURCE_DIR) + "/deploy/scenarios/paper-example-4.1.yaml", std::nullopt, plant_engines());
  for (follower_setup& f : sc.sim.followers) f.plant.engine = engine;
  sc.sim.make_plant = make_plant;
  return sc;
}

/// bench::timed_runs, its figure recorded under `key` (for the summary; none if it diverged).
void timed_runs(benchmark::State& st, const simulation_config& cfg, int threads, const std::string& key) {
  if (const double w = bench::timed_runs(st, cfg, threads); w > 0) results()[key] = w;
}

/// Example 4.1, the first 5 s, at the preset's sub-step (`preset`) or at 0.1 ms.
void BM_Example41(benchmark::State& st, plant_engine_kind engine, bool preset) {
  scenario sc = example41(engine);
  sc.sim.duration = sim_duration::from_seconds(5.0);
  if (!preset) sc.sim.substep = kOld;
  st.counters["substep_us"] = sc.sim.substep.seconds() * 1e6;
  timed_runs(st, sc.sim, 1, std::string(to_string(engine)) + (preset ? " preset" : " 0.1 ms"));
}
BENCHMARK_CAPTURE(BM_Example41, builtin_0_1ms, plant_engine_kind::builtin, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Example41, builtin_preset, plant_engine_kind::builtin, true)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Example41, mujoco_0_1ms, plant_engine_kind::mujoco, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Example41, mujoco_preset, plant_engine_kind::mujoco, true)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RandomNetwork(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0)), threads = static_cast<int>(st.range(1));
  timed_runs(st, bench::random_network(n), threads, std::to_string(n) + " followers, " + std::to_string(threads) + " threads");
}
BENCHMARK(BM_RandomNetwork)->ArgsProduct({{64, 256}, {1, 2}})->ArgNames({"followers", "threads"})->Unit(benchmark::kMillisecond)->UseRealTime();

void print_summary(const std::string& load_before) {
  const auto& r = results();
  auto get = [&](const std::string& k) { return r.count(k) ? r.at(k) : 0.0; };
  auto verdict = [](bool met) { return met ? "met" : "NOT met"; };
  std::printf("\nsummary (this run; load average before %s, after %s, %u cores)\n", load_before.c_str(), load_average().c_str(),
              std::thread::hardware_concurrency());
  for (const plant_engine_kind engine : {plant_engine_kind::builtin, plant_engine_kind::mujoco}) {
    const std::string e = to_string(engine);
    const double old_w = get(e + " 0.1 ms"), new_w = get(e + " preset");
    if (old_w <= 0 || new_w <= 0) continue;
    const scenario sc = example41(engine);
    const auto t0 = std::chrono::steady_clock::now();
    const substep_check dev = compare_substeps(sc.sim, kOld);  // the whole 60 s, every step
    const double dev_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("  Example 4.1 %-7s sub-step %.3g ms: %7.1fx real time (stepping; building the plants excluded), %5.2fx the 0.1 ms run (%.1fx real time)", e.c_str(),
                sc.sim.substep.seconds() * 1e3, 1.0 / new_w, old_w / new_w, 1.0 / old_w);
    if (engine == plant_engine_kind::builtin) std::printf(" [target >= 4x: %s]\n", verdict(old_w / new_w >= 4.0));
    else std::printf(" [target >= 10x real time: %s]\n", verdict(1.0 / new_w >= 10.0));
    std::printf("    max |x - x(0.1 ms)| over %g s, every step: %.2e m [target <= 1e-6 m: %s] (compared in %.1f s)\n",
                dev.horizon.seconds(), dev.max_dx(), verdict(dev.max_dx() <= 1e-6), dev_s);
  }
  for (const int n : {64, 256}) {
    const double one = get(std::to_string(n) + " followers, 1 threads"), two = get(std::to_string(n) + " followers, 2 threads");
    if (one <= 0 || two <= 0) continue;
    std::printf("  %3d random followers: 1 thread %6.2fx real time, 2 threads %6.2fx: %.2fx faster [target >= 1.7x: %s]\n", n,
                1.0 / one, 1.0 / two, one / two, verdict(one / two >= 1.7));
  }
}

}  // namespace
}  // namespace armada

int main(int argc, char** argv) {
  const std::string before = armada::load_average();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  armada::print_summary(before);
  return 0;
}
