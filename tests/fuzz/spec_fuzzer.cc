// libFuzzer target: the spec JSON reader and the problem builder, i.e. everything SubmitSolve
// and viabsolve do with a spec from outside before any grid-sized work. Properties checked
// beyond "no crash, no leak, no sanitizer report": a spec that parses survives a round trip
// through SpecToJson, and BuildProblem returns (a status) without allocating the grid.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "solver/models/examples.h"
#include "solver/problem.h"

namespace {
viab::ModelRegistry& Models() {
  static viab::ModelRegistry* models = new viab::ModelRegistry;
  return *models;
}
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  return viab::RegisterExampleModels(Models()).ok() ? 0 : 1;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string json(reinterpret_cast<const char*>(data), size);
  absl::StatusOr<viab::v1::ProblemSpec> spec = viab::ParseSpecJson(json);
  if (!spec.ok()) return 0;
  absl::StatusOr<viab::v1::ProblemSpec> again = viab::ParseSpecJson(viab::SpecToJson(*spec));
  if (!again.ok()) {
    std::fprintf(stderr, "round trip failed: %s\n", std::string(again.status().message()).c_str());
    std::abort();
  }
  absl::StatusOr<viab::Problem> problem = viab::BuildProblem(*spec, Models());
  (void)problem;
  return 0;
}
