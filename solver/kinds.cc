#include "solver/kinds.h"

#include "solver/name_table.h"

namespace viab {
namespace {

constexpr NameTable<SchemeKind, 2> kSchemes{
    {{SchemeKind::kFast, "fast"}, {SchemeKind::kReference, "reference"}}};
constexpr NameTable<TimeStepKind, 5> kTimeSteps{{{TimeStepKind::kLocalCfl, "local_cfl"},
                                                 {TimeStepKind::kGlobalCfl, "global_cfl"},
                                                 {TimeStepKind::kFixed, "fixed"},
                                                 {TimeStepKind::kLocalSolve, "local_solve"},
                                                 {TimeStepKind::kPreset, "preset"}}};
constexpr NameTable<AlgorithmKind, 3> kAlgorithms{{{AlgorithmKind::kUpwind, "upwind"},
                                                   {AlgorithmKind::kOuter, "outer"},
                                                   {AlgorithmKind::kInner, "inner"}}};
constexpr NameTable<Soundness, 3> kSoundness{
    {{Soundness::kNone, "none"}, {Soundness::kOuter, "outer"}, {Soundness::kInner, "inner"}}};
constexpr NameTable<AccelerationKind, 2> kAccelerations{
    {{AccelerationKind::kNone, "none"},
     {AccelerationKind::kTailExtrapolation, "tail_extrapolation"}}};
constexpr NameTable<StopReason, 8> kStopReasons{{{StopReason::kNone, ""},
                                                 {StopReason::kConverged, "converged"},
                                                 {StopReason::kFixedPoint, "fixed_point"},
                                                 {StopReason::kMaxIterations, "max_iterations"},
                                                 {StopReason::kMaxWallTime, "max_wall_time"},
                                                 {StopReason::kHorizon, "horizon"},
                                                 {StopReason::kInterrupted, "interrupted"},
                                                 {StopReason::kCheckpoint, "checkpoint"}}};

}  // namespace

const char* SchemeName(SchemeKind s) { return kSchemes.Name(s); }
const char* TimeStepName(TimeStepKind t) { return kTimeSteps.Name(t); }
const char* AlgorithmName(AlgorithmKind a) { return kAlgorithms.Name(a); }
const char* SoundnessName(Soundness s) { return kSoundness.Name(s); }
const char* AccelerationName(AccelerationKind a) { return kAccelerations.Name(a); }
const char* StopReasonName(StopReason r) { return kStopReasons.Name(r); }

absl::StatusOr<SchemeKind> ParseSchemeName(absl::string_view name) {
  return kSchemes.Parse(name, "scheme");
}
absl::StatusOr<TimeStepKind> ParseTimeStepName(absl::string_view name) {
  return kTimeSteps.Parse(name, "time_step");
}
absl::StatusOr<AlgorithmKind> ParseAlgorithmName(absl::string_view name) {
  return kAlgorithms.Parse(name, "algorithm");
}
absl::StatusOr<Soundness> ParseSoundnessName(absl::string_view name) {
  return kSoundness.Parse(name, "soundness");
}
absl::StatusOr<AccelerationKind> ParseAccelerationName(absl::string_view name) {
  return kAccelerations.Parse(name, "acceleration");
}
absl::StatusOr<StopReason> ParseStopReasonName(absl::string_view name) {
  return kStopReasons.Parse(name, "stop_reason");
}

}  // namespace viab
