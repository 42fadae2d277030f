// Remote solves: a bounded pool of worker threads runs queued jobs one solve each; progress
// lives in memory (for GetJob / WatchJob), state changes and checkpoints go to the job
// database, and finished kernels to the kernel store. No RPC ever waits on a solve: RPCs
// take a snapshot under a short mutex.
//
// Restart behaviour (docs/server.md): a job found RUNNING in the database was cut off by a
// crash; it is re-queued and resumes from its last checkpoint (STORE/.jobs/ID.checkpoint.h5)
// when that checkpoint passes CheckResumable, from scratch otherwise, and fails with a reason
// after kMaxRestarts such restarts (a job that crashes the server must not loop forever). A
// clean shutdown (SIGTERM) checkpoints running jobs and puts them back to QUEUED.
//
// Where a solve runs is the launcher's business (server/solve_launcher.h): in this process,
// or as an mpirun command; job states, checkpoints and the store work the same for both.
#ifndef VIAB_SERVER_SOLVE_MANAGER_H_
#define VIAB_SERVER_SOLVE_MANAGER_H_

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"
#include "server/job_store.h"
#include "server/kernel_store.h"
#include "server/solve_launcher.h"
#include "viab/v1/problem.pb.h"
#include "viab/v1/solve_service.pb.h"

namespace viab::server {

struct SolveOptions {
  int workers = 1;                 // concurrent solves
  int threads = 0;                 // per solve, when the spec says 0 (0: all cores)
  double checkpoint_seconds = 30;  // between checkpoints of a running job
  int max_restarts = 3;
  int nice = 10;  // scheduling niceness of the solve threads (0: as the server)
  // The largest solver.memory_budget_mib a job may ask for, and the budget of a job that asks
  // for none when below the solver's default (0: no cap). viabd: --max-job-memory-mib.
  uint64_t max_job_memory_mib = 0;
};

// The most bytes of a submitted spec's JSON (SubmitSolve refuses more, naming the limit).
constexpr size_t kMaxSpecJsonBytes = size_t{256} << 10;

bool IsFinal(v1::JobState s);

class SolveManager {
 public:
  // launcher: how jobs run; null: in this process.
  SolveManager(KernelStore* kernels, JobStore* jobs, SolveOptions options,
               std::unique_ptr<SolveLauncher> launcher = nullptr);
  ~SolveManager();

  // Reads the job database and re-queues unfinished jobs (see the file comment).
  absl::Status Recover();
  void Start();
  // Stops running jobs (each writes a checkpoint and goes back to QUEUED) and joins the
  // workers.
  void Shutdown();

  // Validates the spec at once: INVALID_ARGUMENT / RESOURCE_EXHAUSTED / NOT_FOUND (model)
  // from BuildProblem, ALREADY_EXISTS when an unfinished job already targets the name.
  absl::StatusOr<v1::Job> Submit(const v1::ProblemSpec& spec, const std::string& name);
  absl::StatusOr<v1::Job> Get(const std::string& id) const;
  std::vector<v1::Job> List() const;
  // One page of List() (v1.ListJobsRequest's rules): jobs with ids after `page_token`, at most
  // page_size of them (0: kDefaultPageSize, at most kMaxPageSize), and no more than
  // kMaxPageBytes serialised (always at least one).
  static constexpr uint32_t kDefaultPageSize = 100;
  static constexpr uint32_t kMaxPageSize = 1000;
  static constexpr size_t kMaxPageBytes = size_t{16} << 20;
  absl::StatusOr<v1::ListJobsResponse> ListPage(uint32_t page_size,
                                                const std::string& page_token) const;
  // Removes a finished job: its row, its entry and its files in STORE/.jobs/ (never its
  // kernel). NOT_FOUND, or FAILED_PRECONDITION while it is queued or running.
  absl::Status Delete(const std::string& id);
  absl::StatusOr<v1::Job> Cancel(const std::string& id);

  // Blocks until the job changes after `*version` (or it is final, or `deadline`); returns
  // its snapshot and sets *version.
  // Sweeps done by this process's solves (resumed sweeps not counted twice).
  uint64_t iterations_total() const { return iterations_total_.load(); }

  absl::StatusOr<v1::Job> WaitForChange(const std::string& id, uint64_t* version,
                                        std::chrono::steady_clock::time_point deadline) const;

 private:
  struct Entry {
    JobRecord record;
    std::atomic<bool> stop{false};
    std::atomic<bool> cancel_requested{false};  // set before stop; read by the launcher
    uint64_t version = 0;
  };

  void WorkerLoop();
  void Run(const std::shared_ptr<Entry>& entry);
  // Sets the state (and error), bumps the version, writes the row; called without mu_ held.
  void Finish(const std::shared_ptr<Entry>& entry, v1::JobState state, const std::string& error);
  void Persist(const std::shared_ptr<Entry>& entry);
  std::string CheckpointPath(const std::string& id) const;
  // Every file of the job in STORE/.jobs/ (whether it exists or not).
  std::vector<std::string> JobFiles(const std::string& id) const;
  bool HasCheckpoint(const Entry& e) const;

  KernelStore* const kernels_;
  JobStore* const jobs_;
  const SolveOptions options_;
  const std::unique_ptr<SolveLauncher> launcher_;

  mutable std::mutex mu_;
  mutable std::condition_variable change_cv_;  // any job changed
  std::condition_variable queue_cv_;
  std::map<std::string, std::shared_ptr<Entry>> entries_;  // by id
  std::deque<std::string> queue_;
  bool shutting_down_ = false;
  std::vector<std::thread> workers_;
  std::atomic<uint64_t> iterations_total_{0};
};

}  // namespace viab::server

#endif  // VIAB_SERVER_SOLVE_MANAGER_H_
