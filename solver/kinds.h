// The solver's kinds as types: what a solve computes, with which scheme and time step, why it
// stopped and what its kernel is known to be. Code compares these; their names (Name*, Parse*)
// exist only for the kernel file and for output.
#ifndef VIAB_SOLVER_KINDS_H_
#define VIAB_SOLVER_KINDS_H_

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace viab {

enum class SchemeKind { kFast, kReference };
// kPreset: the discriminating algorithms' own delta (solver/discriminating_scheme.h); the
// others are eq. (9)'s.
enum class TimeStepKind { kLocalCfl, kGlobalCfl, kFixed, kLocalSolve, kPreset };
// What the solve computes: eq. (9) (no soundness claim), or the outer / inner kernels of
// solver/discriminating_scheme.h.
enum class AlgorithmKind { kUpwind, kOuter, kInner };
// What the kernel is known to be, with a test or a proof behind it (docs/solver.md).
enum class Soundness { kNone, kOuter, kInner };
enum class AccelerationKind { kNone, kTailExtrapolation };
// kConverged: eq. (9)'s residual under the tolerance; kFixedPoint: OUTER/INNER, a sweep
// changed no node; kCheckpoint: a partial kernel written during a solve; kNone: not solved.
enum class StopReason {
  kNone,
  kConverged,
  kFixedPoint,
  kMaxIterations,
  kMaxWallTime,
  kHorizon,
  kInterrupted,
  kCheckpoint
};

const char* SchemeName(SchemeKind s);
const char* TimeStepName(TimeStepKind t);
const char* AlgorithmName(AlgorithmKind a);
const char* SoundnessName(Soundness s);
const char* AccelerationName(AccelerationKind a);
const char* StopReasonName(StopReason r);

// The names back (a kernel file's attributes); an unknown name is INVALID_ARGUMENT naming it.
absl::StatusOr<SchemeKind> ParseSchemeName(absl::string_view name);
absl::StatusOr<TimeStepKind> ParseTimeStepName(absl::string_view name);
absl::StatusOr<AlgorithmKind> ParseAlgorithmName(absl::string_view name);
absl::StatusOr<Soundness> ParseSoundnessName(absl::string_view name);
absl::StatusOr<AccelerationKind> ParseAccelerationName(absl::string_view name);
absl::StatusOr<StopReason> ParseStopReasonName(absl::string_view name);

}  // namespace viab

#endif  // VIAB_SOLVER_KINDS_H_
