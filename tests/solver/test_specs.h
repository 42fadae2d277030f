// Problem specs the solver tests share, built as JSON the way users write them.
#ifndef VIAB_TESTS_SOLVER_TEST_SPECS_H_
#define VIAB_TESTS_SOLVER_TEST_SPECS_H_

#include <string>

#include "absl/strings/str_format.h"
#include "gtest/gtest.h"
#include "solver/models/examples.h"
#include "solver/problem.h"

namespace viab::testing {

// The double integrator on |x| <= 1, |y| <= 1 with |u| <= a, |v| <= b.
inline std::string DoubleIntegratorJson(int nodes, double a = 1.0, double b = 0.5,
                                        const std::string& scheme = "FAST",
                                        const std::string& extra_solver = "") {
  return absl::StrFormat(R"({
    "name": "double integrator",
    "model": "double_integrator",
    "axes": [
      {"name": "x", "unit": "m", "lower": -1, "upper": 1, "nodes": %d},
      {"name": "y", "unit": "m/s", "lower": -1, "upper": 1, "nodes": %d}
    ],
    "controls": [{"name": "u", "lower": %g, "upper": %g, "count": 2}],
    "disturbances": [{"name": "v", "lower": %g, "upper": %g, "count": 2}],
    "solver": {"scheme": "%s" %s}
  })",
                         nodes, nodes, -a, a, -b, b, scheme, extra_solver);
}

// The same game for the kernel algorithms: u with `controls` candidates against the wind's
// two vertices, solver.algorithm as given (UPWIND, OUTER, INNER).
inline std::string DoubleIntegratorAlgorithmJson(int nodes, const std::string& algorithm,
                                                 int controls = 21) {
  return absl::StrFormat(R"({
    "name": "double integrator",
    "model": "double_integrator",
    "axes": [
      {"name": "x", "unit": "m", "lower": -1, "upper": 1, "nodes": %d},
      {"name": "y", "unit": "m/s", "lower": -1, "upper": 1, "nodes": %d}
    ],
    "controls": [{"name": "u", "lower": -1, "upper": 1, "count": %d}],
    "disturbances": [{"name": "v", "lower": -0.5, "upper": 0.5, "count": 2}],
    "solver": {"algorithm": "%s"}
  })",
                         nodes, nodes, controls, algorithm);
}

// The example games, registered once for the tests of this binary.
inline const ModelRegistry& ExampleModels() {
  static const ModelRegistry* models = [] {
    auto* m = new ModelRegistry;
    const absl::Status s = RegisterExampleModels(*m);
    EXPECT_TRUE(s.ok()) << s;
    return m;
  }();
  return *models;
}

inline Problem MustBuild(const std::string& json) {
  absl::StatusOr<viab::v1::ProblemSpec> spec = ParseSpecJson(json);
  EXPECT_TRUE(spec.ok()) << spec.status();
  absl::StatusOr<Problem> p = BuildProblem(*spec, ExampleModels());
  EXPECT_TRUE(p.ok()) << p.status();
  return *std::move(p);
}

}  // namespace viab::testing

#endif  // VIAB_TESTS_SOLVER_TEST_SPECS_H_
