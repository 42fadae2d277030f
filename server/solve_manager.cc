#include "server/solve_manager.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "base/echo.h"
#include "base/status_macros.h"
#include "server/log.h"
#include "solver/discriminating_scheme.h"
#include "solver/kernel_io.h"
#include "solver/problem.h"
#include "solver/solver.h"

namespace viab::server {

namespace fs = std::filesystem;

namespace {

double Now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

void CopyProgress(const Progress& p, v1::JobProgress* out) {
  out->set_iteration(p.iteration);
  out->set_max_iterations(p.max_iterations);
  out->set_residual(p.residual);
  out->set_tolerance(p.tolerance);
  out->set_kernel_fraction(p.kernel_fraction);
  out->set_elapsed_seconds(p.elapsed_seconds);
  out->set_eta_seconds(p.eta_seconds);
  out->set_fraction_done(p.fraction_done);
  out->set_part(p.part);
  out->set_parts(p.parts);
  out->set_part_model(p.part_model);
}

// The spec as the server will solve it: the server's thread count where the spec has none,
// and a memory budget no larger than the server's cap (0: none) where the spec has none.
absl::StatusOr<v1::ProblemSpec> JobSpec(const std::string& spec_json, const SolveOptions& o) {
  absl::StatusOr<v1::ProblemSpec> spec = ParseSpecJson(spec_json);
  if (!spec.ok()) return spec.status();
  v1::SolverOptions* solver = spec->mutable_solver();
  if (solver->threads() == 0 && o.threads > 0) solver->set_threads(o.threads);
  if (solver->memory_budget_mib() == 0 && o.max_job_memory_mib > 0 &&
      o.max_job_memory_mib < kDefaultMemoryBudgetMib) {
    solver->set_memory_budget_mib(o.max_job_memory_mib);
  }
  return spec;
}

absl::StatusOr<Problem> BuildJobProblem(const std::string& spec_json, const SolveOptions& o,
                                        const ModelRegistry& registry) {
  ASSIGN_OR_RETURN(v1::ProblemSpec spec, JobSpec(spec_json, o));
  return BuildProblem(spec, registry);
}

}  // namespace

bool IsFinal(v1::JobState s) { return s == v1::SUCCEEDED || s == v1::FAILED || s == v1::CANCELLED; }

SolveManager::SolveManager(KernelStore* kernels, JobStore* jobs, SolveOptions options,
                           std::unique_ptr<SolveLauncher> launcher)
    : kernels_(kernels),
      jobs_(jobs),
      options_(options),
      launcher_(launcher ? std::move(launcher) : std::make_unique<InProcessLauncher>()) {}

SolveManager::~SolveManager() { Shutdown(); }

std::string SolveManager::CheckpointPath(const std::string& id) const {
  return (fs::path(kernels_->dir()) / ".jobs" / (id + ".checkpoint.h5")).string();
}

std::vector<std::string> SolveManager::JobFiles(const std::string& id) const {
  // The checkpoint, and what a killed mpirun launch leaves (server/solve_launcher.cc).
  const fs::path dir = fs::path(kernels_->dir()) / ".jobs";
  return {CheckpointPath(id), (dir / (id + ".spec.json")).string(),
          (dir / (id + ".result.h5")).string()};
}

void SolveManager::Persist(const std::shared_ptr<Entry>& entry) {
  JobRecord copy;
  {
    std::lock_guard<std::mutex> lock(mu_);
    copy = entry->record;
  }
  if (absl::Status s = jobs_->Update(copy); !s.ok()) {
    LogError("job_persist_failed", absl::StrCat("job ", copy.job.id(), ": ", s.message()),
             {{"job", copy.job.id()}, {"reason", s.message()}});
  }
}

bool SolveManager::HasCheckpoint(const Entry& e) const {
  std::error_code ec;
  return !e.record.checkpoint_path.empty() || fs::exists(CheckpointPath(e.record.job.id()), ec);
}

absl::Status SolveManager::Recover() {
  ASSIGN_OR_RETURN(std::vector<JobRecord> rows, jobs_->List());
  std::vector<std::shared_ptr<Entry>> changed, given_up;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (JobRecord& r : rows) {
      auto e = std::make_shared<Entry>();
      const v1::JobState state = r.job.state();
      e->record = std::move(r);
      v1::Job& job = e->record.job;
      if (state == v1::RUNNING) {
        // The server died under this job (a clean stop would have set QUEUED).
        job.set_restarts(job.restarts() + 1);
        if (static_cast<int>(job.restarts()) > options_.max_restarts) {
          job.set_state(v1::FAILED);
          job.set_error(absl::StrCat("the server stopped ", job.restarts(),
                                     " times while this job was running; giving up"));
          job.set_finished(Now());
          // Nothing will resume it: its checkpoint (as large as a kernel) would stay for good.
          e->record.checkpoint_path.clear();
          given_up.push_back(e);
        } else {
          job.set_state(v1::QUEUED);
          const bool cp = HasCheckpoint(*e);
          LogWarn(
              "job_requeued",
              absl::StrCat("job ", job.id(), " was running when the server stopped; re-queued",
                           cp ? " to resume from its checkpoint" : " from scratch (no checkpoint)"),
              {{"job", job.id()}, {"restarts", job.restarts()}, {"checkpoint", cp}});
        }
        changed.push_back(e);
      }
      if (job.state() == v1::QUEUED) queue_.push_back(job.id());
      entries_[job.id()] = e;
    }
  }
  for (const auto& e : given_up) {
    const v1::Job& job = e->record.job;
    std::vector<std::string> removed;
    for (const std::string& path : JobFiles(job.id())) {
      std::error_code ec;
      if (fs::remove(path, ec)) removed.push_back(path);
    }
    // The same event as any other end of a job, so that one filter on job_finished sees them
    // all; the restart count and the removed files say what happened here.
    LogError("job_finished", absl::StrCat("job ", job.id(), " FAILED: ", job.error()),
             {{"job", job.id()},
              {"name", job.name()},
              {"state", "FAILED"},
              {"error", job.error()},
              {"restarts", job.restarts()},
              {"removed", absl::StrJoin(removed, ",")}});
  }
  for (const auto& e : changed) Persist(e);
  return absl::OkStatus();
}

void SolveManager::Start() {
  std::error_code ec;
  fs::create_directories(fs::path(kernels_->dir()) / ".jobs", ec);
  for (int i = 0; i < std::max(1, options_.workers); ++i) {
    workers_.emplace_back([this] { WorkerLoop(); });
  }
}

void SolveManager::Shutdown() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (shutting_down_ && workers_.empty()) return;
    shutting_down_ = true;
    for (auto& [id, e] : entries_) {
      if (e->record.job.state() == v1::RUNNING) e->stop.store(true);
    }
  }
  queue_cv_.notify_all();
  change_cv_.notify_all();
  for (std::thread& t : workers_) t.join();
  workers_.clear();
}

absl::StatusOr<v1::Job> SolveManager::Submit(const v1::ProblemSpec& spec, const std::string& name) {
  if (!name.empty()) {
    RETURN_IF_ERROR(ValidateKernelName(name));
  }
  const std::string json = SpecToJson(spec);
  // The spec is stored in the job table, answered by every ListJobs and written into the
  // kernel file: its size is bounded here.
  if (json.size() > kMaxSpecJsonBytes) {
    return absl::InvalidArgumentError(absl::StrCat(
        "spec: its JSON has ", json.size(), " bytes, over the limit of ", kMaxSpecJsonBytes));
  }
  const uint64_t budget = spec.solver().memory_budget_mib();
  if (options_.max_job_memory_mib > 0 && budget > options_.max_job_memory_mib) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "spec: solver.memory_budget_mib: ", budget, " MiB is over this server's limit of ",
        options_.max_job_memory_mib, " MiB per job (viabd --max-job-memory-mib)"));
  }
  // Every check BuildProblem makes (fields, units, the memory budget) happens here, before
  // the job exists, so a bad spec is the caller's error and never a FAILED job.
  absl::StatusOr<Problem> problem = BuildJobProblem(json, options_, kernels_->registry());
  if (!problem.ok()) {
    // An unknown model is the spec's fault here, not a missing resource of the server.
    const absl::StatusCode code = problem.status().code() == absl::StatusCode::kNotFound
                                      ? absl::StatusCode::kInvalidArgument
                                      : problem.status().code();
    return absl::Status(code, absl::StrCat("spec: ", problem.status().message()));
  }
  // OUTER's and INNER's step against their tables (the bounds are estimated: milliseconds).
  if (absl::Status step = CheckKernelStep(*problem); !step.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("spec: ", step.message()));
  }
  for (size_t i = 0; i < problem->parts.size(); ++i) {
    if (absl::Status step = CheckKernelStep(problem->parts[i]); !step.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("spec: parts[", i, "].", step.message()));
    }
  }
  auto e = std::make_shared<Entry>();
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (shutting_down_) return absl::UnavailableError("the server is shutting down");
    if (!name.empty()) {
      for (const auto& [id, other] : entries_) {
        if (other->record.job.name() == name && !IsFinal(other->record.job.state())) {
          return absl::AlreadyExistsError(
              absl::StrCat("name '", name, "': job ", id, " is already solving it"));
        }
      }
    }
  }
  v1::Job& job = e->record.job;
  job.set_name(name);
  job.set_state(v1::QUEUED);
  job.set_spec_json(json);
  job.set_created(Now());
  job.mutable_progress()->set_eta_seconds(-1);  // not known yet (0 would read "done")
  job.mutable_progress()->set_fraction_done(-1);
  RETURN_IF_ERROR(jobs_->Insert(e->record));
  if (name.empty()) {
    job.set_name(absl::StrCat("job-", job.id()));
    RETURN_IF_ERROR(jobs_->Update(e->record));
  }
  v1::Job snapshot;
  {
    std::lock_guard<std::mutex> lock(mu_);
    entries_[job.id()] = e;
    queue_.push_back(job.id());
    snapshot = job;
  }
  queue_cv_.notify_one();
  change_cv_.notify_all();
  return snapshot;
}

absl::StatusOr<v1::Job> SolveManager::Get(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = entries_.find(id);
  if (it == entries_.end())
    return absl::NotFoundError(absl::StrCat("job '", base::Echo(id), "': not found"));
  return it->second->record.job;
}

std::vector<v1::Job> SolveManager::List() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<v1::Job> out;
  for (const auto& [id, e] : entries_) out.push_back(e->record.job);
  std::sort(out.begin(), out.end(), [](const v1::Job& a, const v1::Job& b) {
    return std::stoll(a.id()) < std::stoll(b.id());
  });
  return out;
}

absl::StatusOr<v1::ListJobsResponse> SolveManager::ListPage(uint32_t page_size,
                                                            const std::string& page_token) const {
  if (page_size > kMaxPageSize) {
    return absl::InvalidArgumentError(
        absl::StrCat("page_size: at most ", kMaxPageSize, ", got ", page_size));
  }
  if (page_size == 0) page_size = kDefaultPageSize;
  int64_t after = 0;
  if (!page_token.empty() && (!absl::SimpleAtoi(page_token, &after) || after < 0)) {
    return absl::InvalidArgumentError(absl::StrCat("page_token: '", base::Echo(page_token),
                                                   "' is not one this server handed out"));
  }
  std::lock_guard<std::mutex> lock(mu_);
  std::map<int64_t, const Entry*> by_id;  // entries_ is ordered by the id's text
  for (const auto& [id, e] : entries_) {
    const int64_t n = std::stoll(id);
    if (n > after) by_id.emplace(n, e.get());
  }
  v1::ListJobsResponse out;
  size_t bytes = 0;
  for (auto it = by_id.begin(); it != by_id.end(); ++it) {
    const v1::Job& job = it->second->record.job;
    const size_t size = job.ByteSizeLong();
    if (out.jobs_size() >= static_cast<int>(page_size) ||
        (out.jobs_size() > 0 && bytes + size > kMaxPageBytes)) {
      out.set_next_page_token(absl::StrCat(std::prev(it)->first));
      break;
    }
    *out.add_jobs() = job;
    bytes += size;
  }
  return out;
}

absl::Status SolveManager::Delete(const std::string& id) {
  std::shared_ptr<Entry> e;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = entries_.find(id);
    if (it == entries_.end()) {
      return absl::NotFoundError(absl::StrCat("job '", base::Echo(id), "': not found"));
    }
    const v1::JobState state = it->second->record.job.state();
    if (!IsFinal(state)) {
      return absl::FailedPreconditionError(absl::StrCat(
          "job ", id, " is ", v1::JobState_Name(state), ": cancel it first (CancelJob)"));
    }
    e = it->second;
  }
  // The row first: a crash between the two leaves files the next start ignores, never a row
  // whose files are gone.
  RETURN_IF_ERROR(jobs_->Delete(id));
  for (const std::string& path : JobFiles(id)) {
    std::error_code ec;
    fs::remove(path, ec);
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    entries_.erase(id);
  }
  change_cv_.notify_all();
  LogInfo("job_deleted", absl::StrCat("job ", id, " deleted"),
          {{"job", id}, {"name", e->record.job.name()}});
  return absl::OkStatus();
}

absl::StatusOr<v1::Job> SolveManager::Cancel(const std::string& id) {
  std::shared_ptr<Entry> e;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = entries_.find(id);
    if (it == entries_.end()) {
      return absl::NotFoundError(absl::StrCat("job '", base::Echo(id), "': not found"));
    }
    e = it->second;
    const v1::JobState state = e->record.job.state();
    if (IsFinal(state)) {
      return absl::FailedPreconditionError(
          absl::StrCat("job ", id, " has already ended (", v1::JobState_Name(state), ")"));
    }
    if (state == v1::RUNNING) {
      // The worker sees the flag after the current sweep (or its command's exit) and
      // finishes the job as CANCELLED.
      e->cancel_requested.store(true);
      e->stop.store(true);
      return e->record.job;
    }
  }
  Finish(e, v1::CANCELLED, "cancelled before it started");
  return Get(id);
}

absl::StatusOr<v1::Job> SolveManager::WaitForChange(
    const std::string& id, uint64_t* version,
    std::chrono::steady_clock::time_point deadline) const {
  std::unique_lock<std::mutex> lock(mu_);
  auto it = entries_.find(id);
  if (it == entries_.end())
    return absl::NotFoundError(absl::StrCat("job '", base::Echo(id), "': not found"));
  const std::shared_ptr<Entry> e = it->second;
  change_cv_.wait_until(lock, deadline, [&] {
    return e->version != *version || IsFinal(e->record.job.state()) || shutting_down_;
  });
  *version = e->version;
  return e->record.job;
}

void SolveManager::Finish(const std::shared_ptr<Entry>& e, v1::JobState state,
                          const std::string& error) {
  if (IsFinal(state)) {
    std::string id, name;
    {
      std::lock_guard<std::mutex> lock(mu_);
      id = e->record.job.id();
      name = e->record.job.name();
    }
    const std::string st = v1::JobState_Name(state);
    Log(state == v1::FAILED ? LogLevel::kError : LogLevel::kInfo, "job_finished",
        absl::StrCat("job ", id, " ", st, error.empty() ? "" : ": ", error),
        {{"job", id}, {"name", name}, {"state", st}, {"error", error}});
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    e->record.job.set_state(state);
    e->record.job.set_error(kernels_->Redact(error));  // the log line keeps the path
    if (IsFinal(state)) e->record.job.set_finished(Now());
    ++e->version;
  }
  change_cv_.notify_all();
  Persist(e);
}

void SolveManager::WorkerLoop() {
  // Solves run niced (the OpenMP threads a solve starts inherit it): on a small machine a
  // query must preempt a sweep, not queue behind it.
  if (options_.nice > 0) {
    (void)setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), options_.nice);
  }
  for (;;) {
    std::shared_ptr<Entry> e;
    {
      std::unique_lock<std::mutex> lock(mu_);
      queue_cv_.wait(lock, [&] { return shutting_down_ || !queue_.empty(); });
      if (shutting_down_) return;
      const std::string id = queue_.front();
      queue_.pop_front();
      auto it = entries_.find(id);
      if (it == entries_.end() || it->second->record.job.state() != v1::QUEUED) continue;
      e = it->second;
      e->record.job.set_state(v1::RUNNING);
      if (e->record.job.started() == 0) e->record.job.set_started(Now());
      ++e->version;
    }
    change_cv_.notify_all();
    Persist(e);
    LogInfo("job_started", absl::StrCat("job ", e->record.job.id(), " running"),
            {{"job", e->record.job.id()}, {"name", e->record.job.name()}});
    Run(e);
  }
}

void SolveManager::Run(const std::shared_ptr<Entry>& e) {
  std::string id, spec_json, checkpoint_path;
  {
    std::lock_guard<std::mutex> lock(mu_);
    id = e->record.job.id();
    spec_json = e->record.job.spec_json();
    checkpoint_path = e->record.checkpoint_path;
  }
  // The file may be newer than the row: a crash between writing a checkpoint and recording
  // it leaves the file (written atomically, so whole) and the old row.
  std::error_code exists_ec;
  if (fs::exists(CheckpointPath(id), exists_ec)) checkpoint_path = CheckpointPath(id);
  absl::StatusOr<v1::ProblemSpec> spec = JobSpec(spec_json, options_);
  absl::StatusOr<Problem> problem =
      spec.ok() ? BuildProblem(*spec, kernels_->registry()) : spec.status();
  if (!problem.ok()) {
    Finish(e, v1::FAILED, absl::StrCat("spec: ", problem.status().message()));
    return;
  }
  std::optional<Kernel> resume;
  if (!checkpoint_path.empty()) {
    absl::StatusOr<Kernel> k = ReadKernel(checkpoint_path);
    absl::Status s = k.ok() ? CheckResumable(*problem, *k) : k.status();
    if (s.ok()) {
      LogInfo("job_resumed",
              absl::StrCat("job ", id, " resumes from ", checkpoint_path, " at iteration ",
                           k->stats.iterations),
              {{"job", id}, {"checkpoint", checkpoint_path}, {"iteration", k->stats.iterations}});
      resume = *std::move(k);
    } else {
      LogWarn("job_checkpoint_unusable",
              absl::StrCat("job ", id, ": checkpoint unusable (", s.message(),
                           "); starting from scratch"),
              {{"job", id}, {"checkpoint", checkpoint_path}, {"reason", s.message()}});
    }
  }
  const std::string cp = CheckpointPath(id);
  LaunchRequest req;
  req.job_id = id;
  req.spec_json = SpecToJson(*spec);
  req.problem = &*problem;
  int64_t last_iteration = resume ? static_cast<int64_t>(resume->stats.iterations) : 0;
  req.resume = std::move(resume);
  req.checkpoint_path = cp;
  req.work_dir = (fs::path(kernels_->dir()) / ".jobs").string();
  req.checkpoint_seconds = options_.checkpoint_seconds;
  req.stop = &e->stop;
  req.cancel = &e->cancel_requested;
  auto last_notify = std::chrono::steady_clock::now() - std::chrono::seconds(1);
  req.on_progress = [&](const Progress& p) {
    // Counted before the throttle below: the metric counts every sweep of this process.
    if (static_cast<int64_t>(p.iteration) > last_iteration) {
      iterations_total_.fetch_add(static_cast<uint64_t>(p.iteration - last_iteration));
      last_iteration = static_cast<int64_t>(p.iteration);
    }
    // Watchers need a few updates a second, not one per sweep.
    const auto now = std::chrono::steady_clock::now();
    if (now - last_notify < std::chrono::milliseconds(100)) return;
    last_notify = now;
    {
      std::lock_guard<std::mutex> lock(mu_);
      CopyProgress(p, e->record.job.mutable_progress());
      ++e->version;
    }
    change_cv_.notify_all();
  };
  req.on_checkpoint = [&](uint64_t) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      e->record.checkpoint_path = cp;
    }
    Persist(e);
  };
  absl::StatusOr<LaunchOutcome> outcome = launcher_->Run(req);
  std::error_code ec;
  if (!outcome.ok()) {
    Finish(e, v1::FAILED, std::string(outcome.status().message()));
    return;
  }
  if (outcome->complete) {
    std::string name;
    {
      std::lock_guard<std::mutex> lock(mu_);
      name = e->record.job.name();
    }
    SolveStats stats;
    if (outcome->kernel) {
      stats = outcome->kernel->stats;
      if (absl::Status s = kernels_->Put(name, *outcome->kernel); !s.ok()) {
        Finish(e, v1::FAILED, absl::StrCat("storing the kernel: ", s.message()));
        return;
      }
    } else {
      absl::StatusOr<std::shared_ptr<const LoadedKernel>> k =
          kernels_->Adopt(name, outcome->kernel_file);
      if (!k.ok()) {
        fs::remove(outcome->kernel_file, ec);
        Finish(e, v1::FAILED, absl::StrCat("storing the kernel: ", k.status().message()));
        return;
      }
      stats = (*k)->kernel.stats;
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      v1::JobProgress* p = e->record.job.mutable_progress();
      p->set_iteration(stats.iterations);
      p->set_residual(stats.residual);
      p->set_kernel_fraction(stats.kernel_fraction);
      p->set_elapsed_seconds(stats.wall_seconds);
      p->set_eta_seconds(0);
      p->set_fraction_done(1);
      e->record.checkpoint_path.clear();
    }
    fs::remove(cp, ec);
    Finish(e, v1::SUCCEEDED, "");
    return;
  }
  // Interrupted: by a cancel, or by a shutdown that will resume the job on the next start.
  if (e->cancel_requested.load()) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      e->record.checkpoint_path.clear();
    }
    fs::remove(cp, ec);
    Finish(e, v1::CANCELLED, "cancelled while running");
    return;
  }
  if (outcome->checkpointed) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      e->record.checkpoint_path = cp;
    }
    LogInfo("job_checkpointed",
            absl::StrCat("job ", id, " checkpointed at iteration ", outcome->iteration,
                         "; resumes on restart"),
            {{"job", id}, {"iteration", outcome->iteration}});
  }
  Finish(e, v1::QUEUED, "");
}

}  // namespace viab::server
