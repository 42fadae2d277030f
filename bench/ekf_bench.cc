// Cost of the estimator in the simulator loop: one EKF Predict (IMU step), one GPS and one baro
// update, one sensor-suite sample, and one simulated second of sensors + EKF at the default
// rates (100 IMU steps, 10 GPS, 25 baro updates). Run: build/bench/ekf_bench (results in
// docs/estimation.md).
#include <benchmark/benchmark.h>

#include "sim/estimation/ekf.h"
#include "sim/sensors/sensors.h"

namespace viab::sim {
namespace {

// Straight and level at 186 m/s, 9980 m: the nominal state stays put however long it runs.
TruthSample Level(double t) {
  TruthSample s;
  s.time = t;
  s.velocity_o = Eigen::Vector3d(186.0, 0.0, 0.0);
  s.position_o = Eigen::Vector3d(186.0 * t, 0.0, -9980.0);
  s.specific_force_b = Eigen::Vector3d(0.0, 0.0, -9.80665);
  s.airspeed_b = s.velocity_o;
  s.altitude = 9980.0;
  return s;
}

Ekf MakeEkf() {
  EkfInitialState x0;
  x0.position_o = Level(0).position_o;
  x0.velocity_o = Level(0).velocity_o;
  absl::StatusOr<Ekf> ekf = Ekf::Create(EkfConfig{}, x0, EkfInitialSigmas{});
  if (!ekf.ok()) std::abort();
  return *ekf;
}

void BM_Predict(benchmark::State& state) {
  Ekf ekf = MakeEkf();
  ImuMeasurement imu;
  imu.accel = Eigen::Vector3d(0.0, 0.0, -9.80665);
  imu.gyro = Eigen::Vector3d(1e-4, -2e-4, 3e-4);
  for (auto _ : state) {
    imu.time += 0.01;
    if (!ekf.Predict(imu).ok()) std::abort();
    benchmark::DoNotOptimize(ekf);
  }
}
BENCHMARK(BM_Predict);

void BM_UpdateGps(benchmark::State& state) {
  Ekf ekf = MakeEkf();
  GpsMeasurement gps;
  gps.position_o = Level(0).position_o + Eigen::Vector3d(1.0, -1.0, 2.0);
  gps.velocity_o = Level(0).velocity_o;
  for (auto _ : state) {
    absl::StatusOr<EkfUpdateResult> u = ekf.UpdateGps(gps);
    benchmark::DoNotOptimize(u);
  }
}
BENCHMARK(BM_UpdateGps);

void BM_UpdateBaro(benchmark::State& state) {
  Ekf ekf = MakeEkf();
  BaroMeasurement baro;
  baro.altitude = 9981.0;
  for (auto _ : state) {
    absl::StatusOr<EkfUpdateResult> u = ekf.UpdateBaro(baro);
    benchmark::DoNotOptimize(u);
  }
}
BENCHMARK(BM_UpdateBaro);

void BM_Estimate(benchmark::State& state) {
  const Ekf ekf = MakeEkf();
  for (auto _ : state) {
    NavigationEstimate e = ekf.Estimate();
    benchmark::DoNotOptimize(e);
  }
}
BENCHMARK(BM_Estimate);

void BM_SensorSample(benchmark::State& state) {
  absl::StatusOr<SensorSuite> sensors = SensorSuite::Create(SensorConfig{});
  if (!sensors.ok()) std::abort();
  double t = 0.0;
  for (auto _ : state) {
    const SensorOutput& out = sensors->Sample(Level(t));
    benchmark::DoNotOptimize(out);
    t += 0.01;
  }
}
BENCHMARK(BM_SensorSample);

// One simulated second of sensors + EKF; the simulator's 100 s cost 100 of these.
void BM_SimulatedSecond(benchmark::State& state) {
  absl::StatusOr<SensorSuite> sensors = SensorSuite::Create(SensorConfig{});
  if (!sensors.ok()) std::abort();
  Ekf ekf = MakeEkf();
  int k = 0;
  for (auto _ : state) {
    for (int i = 0; i < 100; ++i, ++k) {
      const SensorOutput& out = sensors->Sample(Level(k * 0.01));
      if (out.imu_new && !ekf.Predict(out.imu).ok()) std::abort();
      if (out.gps_new && !ekf.UpdateGps(out.gps).ok()) std::abort();
      if (out.baro_new && !ekf.UpdateBaro(out.baro).ok()) std::abort();
      NavigationEstimate e = ekf.Estimate();
      benchmark::DoNotOptimize(e);
    }
  }
}
BENCHMARK(BM_SimulatedSecond)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace viab::sim

BENCHMARK_MAIN();
