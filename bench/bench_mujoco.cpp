// MuJoCo plants against the builtin plant, in the same run: one exchange step of a plant
// (1 ms, ten RK4 sub-steps of 0.1 ms) and Example 4.1 in-process (4 arms, 1 ms exchange,
// RK4 at the preset's sub-step, the adaptive law) with either engine. Counters: `rtf` = simulated seconds
// per wall second; after the benchmarks a summary prints each MuJoCo figure with the
// builtin one measured in this run and their ratio.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <string>

#include "armada/plants.hpp"
#include "armada/scenario.hpp"
#include "armada/simulator.hpp"
#include "bench_support.hpp"

namespace armada {
namespace {

/// Wall seconds per iteration of each benchmark's last run (for the summary).
std::map<std::string, double>& results() {
  static std::map<std::string, double> r;
  return r;
}

const sim_duration kStep = sim_duration::from_ns(1'000'000), kSub = sim_duration::from_ns(100'000);

scenario example41(plant_engine_kind engine) {
  scenario sc = load_scenario(std::string(ARMADA_SOURCE_DIR) + "/deploy/scenarios/paper-example-4.1.yaml", std::nullopt, armada::plant_engines());
  for (follower_setup& f : sc.sim.followers) f.plant.engine = engine;
  sc.sim.make_plant = make_plant;
  return sc;
}

void BM_PlantStep(benchmark::State& st, plant_engine_kind engine) {
  const scenario sc = example41(engine);
  const follower_setup& f = sc.sim.followers[0];
  const planar_arm model(link_lengths(f.arm), sc.sim.gravity);
  auto p = make_plant(f, model);
  const Eigen::Vector3d tau(8.0, -3.0, 1.5);
  const Eigen::VectorXd q0 = p->q(), qd0 = p->qd();
  std::int64_t n = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : st) {
    if (!p->step(tau, kStep, kSub)) {
      st.SkipWithError("the plant diverged");
      return;
    }
    if (++n % 1000 == 0) p->reset(q0, qd0);  // keep the arm in the same region of motion
  }
  results()[std::string("plant step ") + to_string(engine)] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / static_cast<double>(n);
}
BENCHMARK_CAPTURE(BM_PlantStep, builtin, plant_engine_kind::builtin)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PlantStep, mujoco, plant_engine_kind::mujoco)->Unit(benchmark::kMicrosecond);

/// Example 4.1 as shipped (seed 3), the first 5 s per run, with the plants of `engine`.
void BM_Example41(benchmark::State& st, plant_engine_kind engine) {
  scenario sc = example41(engine);
  sc.sim.duration = sim_duration::from_seconds(5.0);
  const double w = bench::timed_runs(st, sc.sim);  // wall s per simulated s
  if (w <= 0) return;
  const double sim_s = static_cast<double>(st.iterations()) * sc.sim.duration.seconds();
  results()[std::string("Example 4.1 ") + to_string(engine)] = w;
  st.counters["us_per_sim_ms"] = benchmark::Counter(1e-3 * sim_s, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK_CAPTURE(BM_Example41, builtin, plant_engine_kind::builtin)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Example41, mujoco, plant_engine_kind::mujoco)->Unit(benchmark::kMillisecond)->UseRealTime();

void print_summary() {
  const auto& r = results();
  auto get = [&](const std::string& k) { return r.count(k) ? r.at(k) : 0.0; };
  const double pb = get("plant step builtin"), pm = get("plant step mujoco");
  const double eb = get("Example 4.1 builtin"), em = get("Example 4.1 mujoco");
  std::printf("\nsummary (this run)\n");
  if (pb > 0 && pm > 0)
    std::printf("  plant step (1 ms = 10 x RK4 0.1 ms):  builtin %8.2f us   mujoco %8.2f us   mujoco / builtin %6.1fx\n", pb * 1e6,
                pm * 1e6, pm / pb);
  if (eb > 0 && em > 0)
    std::printf("  Example 4.1 in-process (RK4, the preset's sub-step):  builtin %6.1fx real time   mujoco %6.2fx real time   (target >= 10x: %s)\n",
                1.0 / eb, 1.0 / em, 1.0 / em >= 10.0 ? "met" : "NOT met");
}

}  // namespace
}  // namespace armada

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  armada::print_summary();
  return 0;
}
