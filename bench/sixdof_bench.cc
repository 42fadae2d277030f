// Speed of the 6-DOF plant: one explicit Euler step (loads, rigid body, quaternion, engine,
// three actuators) at the paper's dt = 1e-4 s from the trim at 9980 m / 186 m/s with a
// steady wind and small surface commands. Target: 100 simulated s (1e6 steps) in < 5 s on
// one core, i.e. < 5 us per step. Run: build/bench/sixdof_bench (results in docs/simulator.md).
#include <benchmark/benchmark.h>

#include "sim/sixdof/plant.h"

namespace viab::sim {
namespace {

void BM_PlantStep(benchmark::State& state) {
  absl::StatusOr<AircraftPlant> plant =
      AircraftPlant::CreateTrimmed(aircraft::Aircraft{}, 9980.0, 186.0);
  if (!plant.ok()) {
    state.SkipWithError("no trim");
    return;
  }
  SurfaceCommands cmd = plant->initial_command();
  cmd.aileron = 0.01;
  const Vec3 wind(1.0, 0.5, -0.3);
  for (auto _ : state) {
    plant->Step(cmd, wind);
    benchmark::DoNotOptimize(plant->velocity_b());
  }
  state.counters["sim_s_per_wall_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * plant->dt(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PlantStep);

}  // namespace
}  // namespace viab::sim

BENCHMARK_MAIN();
