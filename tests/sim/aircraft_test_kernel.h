// A real reduced-aircraft kernel for the simulator's tests: a short horizon on a coarse grid
// of the demo box, small enough to solve in about a second.
#ifndef VIAB_TESTS_SIM_AIRCRAFT_TEST_KERNEL_H_
#define VIAB_TESTS_SIM_AIRCRAFT_TEST_KERNEL_H_

#include <memory>

#include "gtest/gtest.h"
#include "sim/reduced/reduced_model.h"
#include "sim/viability/kernel_oracle.h"
#include "solver/models/examples.h"
#include "solver/problem.h"
#include "solver/solver.h"

namespace viab::sim {

inline constexpr char kSpec[] = R"({
  "name": "controller test", "model": "reduced_aircraft",
  "axes": [
    {"name": "h", "unit": "m", "lower": 9955, "upper": 10045, "nodes": 5},
    {"name": "V_K", "unit": "m/s", "lower": 170, "upper": 230, "nodes": 5},
    {"name": "gamma_K", "unit": "deg", "lower": -2, "upper": 2, "nodes": 5},
    {"name": "chi_K", "unit": "deg", "lower": -1.5, "upper": 1.5, "nodes": 5},
    {"name": "alpha_K", "unit": "deg", "lower": 0, "upper": 6, "nodes": 7},
    {"name": "mu_K", "unit": "deg", "lower": -6, "upper": 6, "nodes": 5},
    {"name": "delta_T", "unit": "%", "lower": 70, "upper": 110, "nodes": 5}],
  "controls": [
    {"name": "alpha_K_c", "unit": "deg", "lower": -3, "upper": 11.5, "count": 3},
    {"name": "beta_K_c", "unit": "deg", "values": [0]},
    {"name": "mu_K_c", "unit": "deg", "lower": -10, "upper": 10, "count": 3},
    {"name": "delta_T_c", "unit": "%", "lower": 80, "upper": 100, "count": 3}],
  "disturbances": [
    {"name": "u_W", "unit": "m/s", "lower": -3, "upper": 3, "count": 2},
    {"name": "v_W", "unit": "m/s", "lower": -3, "upper": 3, "count": 2},
    {"name": "w_W", "unit": "m/s", "lower": -3, "upper": 3, "count": 2}],
  "solver": {"horizon_s": 1.0}
})";

inline ModelRegistry& Registry() {
  static ModelRegistry* registry = [] {
    auto* r = new ModelRegistry;
    RegisterExampleModels(*r);
    RegisterAircraftModels(*r);
    return r;
  }();
  return *registry;
}

inline std::shared_ptr<KernelOracle> SolveKernel(const char* json) {
  absl::StatusOr<v1::ProblemSpec> spec = ParseSpecJson(json);
  EXPECT_TRUE(spec.ok()) << spec.status();
  absl::StatusOr<Problem> problem = BuildProblem(*spec, Registry());
  EXPECT_TRUE(problem.ok()) << problem.status();
  absl::StatusOr<Kernel> kernel = Solve(*problem);
  EXPECT_TRUE(kernel.ok()) << kernel.status();
  absl::StatusOr<std::unique_ptr<LocalKernelOracle>> oracle =
      LocalKernelOracle::FromKernel(*std::move(kernel), Registry());
  EXPECT_TRUE(oracle.ok()) << oracle.status();
  return std::shared_ptr<KernelOracle>(*std::move(oracle));
}

inline std::shared_ptr<KernelOracle> AircraftKernel() {
  static std::shared_ptr<KernelOracle> kernel = SolveKernel(kSpec);
  return kernel;
}

}  // namespace viab::sim

#endif  // VIAB_TESTS_SIM_AIRCRAFT_TEST_KERNEL_H_
