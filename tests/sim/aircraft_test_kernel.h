// A real reduced-aircraft kernel for the simulator's tests: a short horizon on a coarse grid
// of the demo box, small enough to solve in about a second.
#ifndef VIAB_TESTS_SIM_AIRCRAFT_TEST_KERNEL_H_
#define VIAB_TESTS_SIM_AIRCRAFT_TEST_KERNEL_H_

#include <fstream>
#include <iterator>
#include <memory>
#include <string>

#include "gtest/gtest.h"
#include "sim/reduced/reduced_model.h"
#include "sim/viability/kernel_oracle.h"
#include "solver/models/examples.h"
#include "solver/problem.h"
#include "solver/solver.h"

namespace viab::sim {

inline ModelRegistry& Registry() {
  static ModelRegistry* registry = [] {
    auto* r = new ModelRegistry;
    EXPECT_TRUE(RegisterExampleModels(*r).ok());
    EXPECT_TRUE(RegisterAircraftModels(*r).ok());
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

// examples/reduced_aircraft_small.json (the demo's box, coarse grid, 2 s horizon).
inline std::string SmallAircraftSpec() {
  std::ifstream in(std::string(VIAB_EXAMPLES_DIR) + "/reduced_aircraft_small.json");
  EXPECT_TRUE(in.good()) << "cannot read examples/reduced_aircraft_small.json";
  return std::string(std::istreambuf_iterator<char>(in), {});
}

inline std::shared_ptr<KernelOracle> AircraftKernel() {
  static std::shared_ptr<KernelOracle> kernel = SolveKernel(SmallAircraftSpec().c_str());
  return kernel;
}

}  // namespace viab::sim

#endif  // VIAB_TESTS_SIM_AIRCRAFT_TEST_KERNEL_H_
