// The spec reader refuses bad input before any work, naming the field at fault.
#include <string>

#include "absl/strings/str_replace.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "solver/problem.h"
#include "tests/solver/test_specs.h"

namespace viab {
namespace {

using ::testing::HasSubstr;

absl::Status BuildStatus(const std::string& json) {
  absl::StatusOr<viab::v1::ProblemSpec> spec = ParseSpecJson(json);
  if (!spec.ok()) return spec.status();
  return BuildProblem(*spec, testing::ExampleModels()).status();
}

std::string Replace(std::string json, const std::string& from, const std::string& to) {
  const size_t pos = json.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return json.replace(pos, from.size(), to);
}

TEST(SpecTest, ValidSpecBuilds) {
  Problem p = testing::MustBuild(testing::DoubleIntegratorJson(11));
  EXPECT_EQ(p.grid.size(), 121);
  EXPECT_EQ(p.controls.size(), 2);
  EXPECT_DOUBLE_EQ(p.settings.tolerance, 1e-6);
  EXPECT_DOUBLE_EQ(p.settings.tolerance_rate(), 1e-4);
  EXPECT_EQ(p.settings.time_step, TimeStepKind::kLocalCfl);
}

struct BadCase {
  std::string from, to, message;
};

class BadSpecTest : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadSpecTest, IsRefusedNamingTheField) {
  const BadCase& c = GetParam();
  const absl::Status s = BuildStatus(Replace(testing::DoubleIntegratorJson(11), c.from, c.to));
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(std::string(s.message()), HasSubstr(c.message));
}

INSTANTIATE_TEST_SUITE_P(
    AllKinds, BadSpecTest,
    ::testing::Values(
        BadCase{"\"name\": \"double integrator\"", "\"nmae\": \"x\"", "nmae"},  // unknown field
        BadCase{"\"model\": \"double_integrator\"", "\"model\": \"nope\"", "unknown model 'nope'"},
        BadCase{"\"model\": \"double_integrator\"", "\"model\": \"\"", "model: missing"},
        BadCase{"\"lower\": -1, \"upper\": 1, \"nodes\": 11}",
                "\"lower\": 1, \"upper\": -1, \"nodes\": 11}",
                "axes[0]: lower (1) must be below upper (-1)"},
        BadCase{"\"nodes\": 11}", "\"nodes\": 1}", "axes[0].nodes: must be >= 2"},
        BadCase{", \"nodes\": 11}", "}", "axes[0].nodes: must be >= 2, got 0"},  // missing
        BadCase{"\"unit\": \"m\"", "\"unit\": \"kg\"", "axes[0].unit"},
        BadCase{"\"lower\": -1, \"upper\": 1, \"nodes\": 11}",
                "\"lower\": \"NaN\", \"upper\": 1, \"nodes\": 11}",
                "axes[0].lower: must be finite"},
        BadCase{"{\"name\": \"x\", \"unit\": \"m\", \"lower\": -1, \"upper\": 1, \"nodes\": 11},",
                "", "axes: model 'double_integrator' has 2 states, the spec gives 1"},
        BadCase{"\"name\": \"x\"", "\"name\": \"z\"", "axes[0].name: 'z'"},
        BadCase{"{\"name\": \"u\", \"lower\": -1, \"upper\": 1, \"count\": 2}",
                "{\"name\": \"u\", \"lower\": 1, \"upper\": -1, \"count\": 2}",
                "controls[0]: lower (1) > upper (-1)"},
        BadCase{"{\"name\": \"u\", \"lower\": -1, \"upper\": 1, \"count\": 2}", "{\"name\": \"u\"}",
                "controls[0]: missing values"},
        BadCase{
            "\"disturbances\": [{\"name\": \"v\", \"lower\": -0.5, \"upper\": 0.5, \"count\": 2}]",
            "\"disturbances\": []", "disturbances: the model has 1 components, the spec gives 0"},
        BadCase{"\"scheme\": \"FAST\"", "\"scheme\": \"FAST\", \"time_step\": \"FIXED\"",
                "solver.fixed_delta_s: must be > 0"},
        BadCase{"\"scheme\": \"FAST\"", "\"scheme\": \"FAST\", \"tolerance\": -1",
                "solver.tolerance: must be >= 0"},
        BadCase{"\"scheme\": \"FAST\"",
                "\"scheme\": \"FAST\", \"horizon_s\": 1, \"time_step\": \"LOCAL_CFL\"",
                "LOCAL_CFL cannot be used with horizon_s"},
        BadCase{"\"scheme\": \"FAST\"",
                "\"scheme\": \"FAST\", \"horizon_s\": 1, \"time_step\": \"LOCAL_SOLVE\"",
                "LOCAL_SOLVE cannot be used with horizon_s"},
        BadCase{"\"scheme\": \"FAST\"",
                "\"scheme\": \"FAST\", \"horizon_s\": 1, \"acceleration\": \"TAIL_EXTRAPOLATION\"",
                "TAIL_EXTRAPOLATION cannot be used with horizon_s"}));

// Unspecified, tail extrapolation is on exactly where it applies: steady solves with the
// fast scheme.
TEST(SpecTest, TailExtrapolationIsTheDefaultForSteadyFastSolves) {
  struct Case {
    const char* scheme;
    const char* extra;
    bool on;
  };
  for (const Case& c : {Case{"FAST", "", true}, Case{"REFERENCE", "", false},
                        Case{"FAST", ", \"horizon_s\": 1", false},
                        Case{"FAST", ", \"acceleration\": \"NO_ACCELERATION\"", false},
                        Case{"FAST", ", \"acceleration\": \"TAIL_EXTRAPOLATION\"", true},
                        Case{"REFERENCE", ", \"acceleration\": \"TAIL_EXTRAPOLATION\"", false}}) {
    Problem p = testing::MustBuild(testing::DoubleIntegratorJson(11, 1.0, 0.5, c.scheme, c.extra));
    EXPECT_EQ(p.settings.tail_extrapolation, c.on) << c.scheme << c.extra;
  }
}

TEST(SpecTest, GridOverTheMemoryBudgetIsResourceExhausted) {
  std::string json = testing::DoubleIntegratorJson(11);
  json = absl::StrReplaceAll(json, {{"\"nodes\": 11", "\"nodes\": 40000"}});
  const absl::Status s = BuildStatus(json);
  EXPECT_EQ(s.code(), absl::StatusCode::kResourceExhausted) << s;
  EXPECT_THAT(std::string(s.message()), HasSubstr("memory budget"));
}

// Issue 26, defect 10: a budget of 2^44 MiB no longer wraps to 0 bytes (<< 20).
TEST(SpecTest, AMemoryBudgetThatWouldOverflowIsRefused) {
  std::string json = testing::DoubleIntegratorJson(11);
  json = absl::StrReplaceAll(
      json, {{"\"solver\": {", "\"solver\": {\"memory_budget_mib\": 17592186044416, "}});
  const absl::Status s = BuildStatus(json);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
  EXPECT_THAT(std::string(s.message()), HasSubstr("solver.memory_budget_mib: at most"));
}

TEST(SpecTest, UnitsAreConvertedToTheModels) {
  absl::StatusOr<viab::v1::ProblemSpec> spec = ParseSpecJson(R"({
    "model": "air3d",
    "axes": [
      {"name": "x", "unit": "km", "lower": -0.006, "upper": 0.02, "nodes": 5},
      {"name": "y", "unit": "ft", "lower": -10, "upper": 10, "nodes": 5},
      {"name": "psi", "unit": "deg", "lower": 0, "upper": 360, "nodes": 8, "boundary": "PERIODIC"}
    ],
    "controls": [{"values": [-57.29577951308232, 0, 57.29577951308232], "unit": "deg/s"}],
    "disturbances": [{"lower": -1, "upper": 1, "count": 2}],
    "constraint": "MODEL"
  })");
  ASSERT_TRUE(spec.ok()) << spec.status();
  absl::StatusOr<Problem> p = BuildProblem(*spec, testing::ExampleModels());
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_DOUBLE_EQ(p->grid.axis(0).lower, -6.0);
  EXPECT_NEAR(p->grid.axis(1).upper, 3.048, 1e-12);
  EXPECT_NEAR(p->grid.axis(2).upper, 2 * M_PI, 1e-12);
  EXPECT_NEAR(p->grid.spacing(2), 2 * M_PI / 8, 1e-12);  // periodic: nodes cells
  EXPECT_NEAR(p->controls.values(0)[2], 1.0, 1e-12);
  EXPECT_TRUE(p->model_constraint);
}

TEST(SpecTest, ModelWithoutOwnConstraintRefusesModelConstraint) {
  const absl::Status s = BuildStatus(Replace(testing::DoubleIntegratorJson(11), "\"solver\"",
                                             "\"constraint\": \"MODEL\", \"solver\""));
  EXPECT_THAT(std::string(s.message()), HasSubstr("constraint: model 'double_integrator' has no"));
}

TEST(SpecTest, UnknownParameterIsNamed) {
  const absl::Status s = BuildStatus(Replace(testing::DoubleIntegratorJson(11), "\"solver\"",
                                             "\"parameters\": {\"mass\": 3}, \"solver\""));
  EXPECT_THAT(std::string(s.message()), HasSubstr("has no parameter 'mass'"));
}

}  // namespace
}  // namespace viab

namespace viab {
namespace {

// Two models under one name would make a kernel file's model ambiguous: the second is refused,
// naming it, and the first stays.
TEST(ModelRegistryTest, ADuplicateNameIsRefused) {
  ModelRegistry registry;
  ASSERT_TRUE(RegisterExampleModels(registry).ok());
  const absl::Status again = RegisterExampleModels(registry);
  EXPECT_EQ(again.code(), absl::StatusCode::kAlreadyExists);
  EXPECT_NE(again.message().find("double_integrator"), std::string::npos) << again;
  ModelEntry impostor{"air3d", "another game under a taken name", nullptr};
  const absl::Status taken = registry.Register(std::move(impostor));
  EXPECT_EQ(taken.code(), absl::StatusCode::kAlreadyExists);
  EXPECT_NE(registry.Find("air3d")->description, "another game under a taken name");
  EXPECT_EQ(registry.Names().size(), 7u);
  EXPECT_EQ(registry.Register({"", "nameless", nullptr}).code(),
            absl::StatusCode::kInvalidArgument);
  // A registry knows only what was registered into it.
  ModelRegistry empty;
  absl::StatusOr<std::unique_ptr<Dynamics>> none = empty.Create("double_integrator", {});
  EXPECT_EQ(none.status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace viab

namespace viab {
namespace {

// The kinds travel as enums; their names exist for files and output, and read back exactly.
TEST(KindsTest, NamesReadBackAndUnknownNamesAreRefused) {
  for (StopReason r : {StopReason::kNone, StopReason::kConverged, StopReason::kFixedPoint,
                       StopReason::kMaxIterations, StopReason::kMaxWallTime, StopReason::kHorizon,
                       StopReason::kInterrupted, StopReason::kCheckpoint}) {
    EXPECT_EQ(*ParseStopReasonName(StopReasonName(r)), r) << StopReasonName(r);
  }
  for (TimeStepKind t : {TimeStepKind::kLocalCfl, TimeStepKind::kGlobalCfl, TimeStepKind::kFixed,
                         TimeStepKind::kLocalSolve, TimeStepKind::kPreset}) {
    EXPECT_EQ(*ParseTimeStepName(TimeStepName(t)), t);
  }
  for (SchemeKind s : {SchemeKind::kFast, SchemeKind::kReference}) {
    EXPECT_EQ(*ParseSchemeName(SchemeName(s)), s);
  }
  for (AlgorithmKind a : {AlgorithmKind::kUpwind, AlgorithmKind::kOuter, AlgorithmKind::kInner}) {
    EXPECT_EQ(*ParseAlgorithmName(AlgorithmName(a)), a);
  }
  for (Soundness s : {Soundness::kNone, Soundness::kOuter, Soundness::kInner}) {
    EXPECT_EQ(*ParseSoundnessName(SoundnessName(s)), s);
  }
  for (AccelerationKind a : {AccelerationKind::kNone, AccelerationKind::kTailExtrapolation}) {
    EXPECT_EQ(*ParseAccelerationName(AccelerationName(a)), a);
  }
  const absl::StatusOr<StopReason> bad = ParseStopReasonName("converged-ish");
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("stop_reason 'converged-ish'"), std::string::npos)
      << bad.status();
  EXPECT_NE(bad.status().message().find("fixed_point"), std::string::npos) << bad.status();
  EXPECT_FALSE(ParseSchemeName("FAST").ok());  // the file's names are lower case
  for (Boundary b : {Boundary::kNotViable, Boundary::kPeriodic, Boundary::kExtrapolate}) {
    EXPECT_EQ(*ParseBoundaryName(BoundaryName(b)), b);
    EXPECT_EQ(BoundaryFromProto(BoundaryToProto(b)), b);
  }
  EXPECT_EQ(BoundaryFromProto(v1::BOUNDARY_UNSPECIFIED), Boundary::kNotViable);
  EXPECT_FALSE(ParseBoundaryName("wrap").ok());
}

}  // namespace
}  // namespace viab
