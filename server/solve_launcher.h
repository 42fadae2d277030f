// How a job's solve runs: in viabd's own process (a worker thread calls Solve), or as a
// separate command that viabd starts and watches (mpirun -n N viabsolve ..., so that one job
// can use more memory and cores than the server's machine has). The solve manager owns the
// job's state, database row and store; a launcher only turns one request into an outcome and
// reports progress and checkpoints on the way, so the manager treats both alike.
#ifndef VIAB_SERVER_SOLVE_LAUNCHER_H_
#define VIAB_SERVER_SOLVE_LAUNCHER_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "solver/kernel.h"
#include "solver/problem.h"
#include "solver/solver.h"

namespace viab::server {

// One run of one job.
struct LaunchRequest {
  std::string job_id;
  std::string spec_json;             // the spec as solved (the server's thread count filled in)
  const Problem* problem = nullptr;  // built from spec_json
  // A checkpoint that passed CheckResumable, read from checkpoint_path. A launcher that
  // needs only the file may reset it to give the memory back for the whole run.
  std::optional<Kernel> resume;
  std::string checkpoint_path;  // STORE/.jobs/ID.checkpoint.h5, for every launcher alike
  std::string work_dir;         // STORE/.jobs: where a launcher keeps its files
  double checkpoint_seconds = 30;
  // stop: end the run early. cancel is set before stop when the job is being cancelled (no
  // checkpoint wanted); stop alone means the server is shutting down (checkpoint wanted).
  const std::atomic<bool>* stop = nullptr;
  const std::atomic<bool>* cancel = nullptr;
  // Called from the launching thread.
  std::function<void(const Progress&)> on_progress;
  std::function<void(uint64_t iteration)> on_checkpoint;  // a whole checkpoint is at the path
};

struct LaunchOutcome {
  bool complete = false;
  // When complete, one of: the kernel (in process) or a kernel file written by a command,
  // whole (written atomically), for the store to take over.
  std::unique_ptr<Kernel> kernel;
  std::string kernel_file;
  // When not complete (stopped): whether this stop left its checkpoint at checkpoint_path.
  bool checkpointed = false;
  uint64_t iteration = 0;
};

class SolveLauncher {
 public:
  virtual ~SolveLauncher() = default;
  // For the log: "in-process" or the command's shape.
  virtual std::string Describe() const = 0;
  // Blocks until the solve ends. An error status means the job failed (its message says
  // why); a stop requested through the request is an outcome, not an error.
  virtual absl::StatusOr<LaunchOutcome> Run(LaunchRequest& request) = 0;
};

class InProcessLauncher : public SolveLauncher {
 public:
  std::string Describe() const override { return "in-process"; }
  absl::StatusOr<LaunchOutcome> Run(LaunchRequest& request) override;
};

struct MpirunOptions {
  std::string mpirun;  // path, or a name looked up on PATH
  std::vector<std::string> mpirun_args;
  int ranks = 2;
  std::string viabsolve;  // path; empty: next to viabd's executable, its build tree, or PATH
};

// Starts `MPIRUN ARGS -n RANKS VIABSOLVE SPEC -o OUT --checkpoint CP --checkpoint-every S
// --progress-format lines [--resume CP]` per job in a process group of its own, and follows
// its stdout for progress (docs/server.md, "Launchers").
class MpirunLauncher : public SolveLauncher {
 public:
  // Resolves and checks the executables: INVALID_ARGUMENT naming the flag at fault.
  static absl::StatusOr<std::unique_ptr<MpirunLauncher>> Create(const MpirunOptions& options);

  std::string Describe() const override;
  absl::StatusOr<LaunchOutcome> Run(LaunchRequest& request) override;

  const std::string& mpirun() const { return mpirun_; }
  const std::string& viabsolve() const { return viabsolve_; }

 private:
  MpirunLauncher() = default;
  std::vector<std::string> Command(const LaunchRequest& request, const std::string& spec_path,
                                   const std::string& out_path, bool resume) const;

  std::string mpirun_;
  std::vector<std::string> mpirun_args_;
  int ranks_ = 2;
  std::string viabsolve_;
};

// A program name as a path: itself when it holds a '/', else the first executable match on
// PATH. NOT_FOUND when there is none.
absl::StatusOr<std::string> FindExecutable(const std::string& name);

// The viabsolve that goes with this viabd: beside it (an installation, the container), in
// its build tree (build/server/viabd -> build/apps/viabsolve/viabsolve), else on PATH.
absl::StatusOr<std::string> FindViabsolve();

// Parses one `progress key=value ...` line of viabsolve --progress-format lines; false when
// the line is not one. Unknown keys are skipped, so viabsolve may add fields.
bool ParseProgressLine(const std::string& line, Progress* progress);

}  // namespace viab::server

#endif  // VIAB_SERVER_SOLVE_LAUNCHER_H_
