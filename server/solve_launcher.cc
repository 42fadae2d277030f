#include "server/solve_launcher.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <sstream>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "base/file.h"
#include "base/status_macros.h"
#include "server/log.h"
#include "solver/kernel_io.h"
#include "solver/verify.h"

extern char** environ;

namespace viab::server {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

// A cancelled job's command gets this long after SIGTERM before its whole tree is killed:
// nothing of it is kept, so there is no reason to wait for more than a clean exit.
constexpr std::chrono::seconds kCancelGrace(10);
// How much of the command's stderr a failed job's error quotes.
constexpr size_t kErrorTailBytes = 400;

bool IsExecutableFile(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) && access(path.c_str(), X_OK) == 0;
}

std::string ShellQuote(const std::string& s) {
  if (s.empty()) return "''";
  bool bare = true;
  for (char c : s) {
    const bool safe = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      std::strchr("_./=:,+-@%", c) != nullptr;
    if (!safe) bare = false;
  }
  if (bare) return s;
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

// Every process below `root` (by parent links in /proc). mpirun puts each rank in a process
// group of its own, so signalling mpirun's group does not reach them.
std::vector<pid_t> Descendants(pid_t root) {
  std::multimap<pid_t, pid_t> children;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator("/proc", ec)) {
    const std::string name = e.path().filename().string();
    int pid = 0;
    if (!absl::SimpleAtoi(name, &pid)) continue;
    // A process that exited meanwhile has no stat to read: it has no children either.
    absl::StatusOr<std::string> stat = base::ReadFile((e.path() / "stat").string());
    if (!stat.ok()) continue;
    // "pid (comm) state ppid ...": comm may hold spaces and parentheses.
    const size_t close = stat->rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(stat->substr(close + 1));
    std::string state;
    int ppid = 0;
    if (rest >> state >> ppid) children.emplace(ppid, pid);
  }
  std::vector<pid_t> out;
  std::vector<pid_t> todo = {root};
  while (!todo.empty()) {
    const pid_t p = todo.back();
    todo.pop_back();
    auto [lo, hi] = children.equal_range(p);
    for (auto it = lo; it != hi; ++it) {
      out.push_back(it->second);
      todo.push_back(it->second);
    }
  }
  return out;
}

// The tree is listed before anything is killed: once the root dies its children are
// re-parented and can no longer be found from it.
void KillTree(pid_t root, int sig) {
  const std::vector<pid_t> below = Descendants(root);
  kill(-root, sig);
  for (pid_t p : below) kill(p, sig);
}

// A started command: its process group (pgid == pid) and the read ends of its stdout and
// stderr. Whatever way the launching code leaves (an error, an early return), the
// destructor leaves no process of the command behind.
struct Child {
  pid_t pid = -1;
  int out_fd = -1;
  int err_fd = -1;
  bool reaped = false;
  int status = 0;

  Child() = default;
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() {
    if (out_fd >= 0) close(out_fd);
    if (err_fd >= 0) close(err_fd);
    if (pid > 0 && !reaped) {
      KillTree(pid, SIGKILL);
      while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
    }
  }
};

// posix_spawn rather than fork: viabd is multi-threaded and large (kernels in memory), and
// posix_spawn neither copies the address space nor runs anything but exec in the child.
absl::StatusOr<std::unique_ptr<Child>> Spawn(const std::vector<std::string>& args) {
  int out[2], err[2];
  if (pipe2(out, O_CLOEXEC) != 0) return absl::InternalError(std::strerror(errno));
  if (pipe2(err, O_CLOEXEC) != 0) {
    const int e = errno;
    close(out[0]);
    close(out[1]);
    return absl::InternalError(std::strerror(e));
  }
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&fa, out[1], 1);
  posix_spawn_file_actions_adddup2(&fa, err[1], 2);
  // No server descriptor (sockets, the database, the store's lock) may outlive viabd in a
  // child: a leaked lock would refuse the next viabd.
  posix_spawn_file_actions_addclosefrom_np(&fa, 3);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  // Its own process group: a terminal's Ctrl-C reaches viabd only (which then stops the
  // job its way), and the group is what a cancel signals. viabd blocks SIGTERM and SIGINT
  // in every thread (main.cc takes them with sigwait), and a child would inherit the mask.
  posix_spawnattr_setflags(&attr,
                           POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  posix_spawnattr_setpgroup(&attr, 0);
  sigset_t mask;
  sigemptyset(&mask);
  posix_spawnattr_setsigmask(&attr, &mask);
  sigset_t defaults;
  sigemptyset(&defaults);
  for (int sig : {SIGTERM, SIGINT, SIGHUP, SIGQUIT, SIGPIPE, SIGUSR1, SIGUSR2, SIGCHLD, SIGALRM}) {
    sigaddset(&defaults, sig);
  }
  posix_spawnattr_setsigdefault(&attr, &defaults);
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  auto child = std::make_unique<Child>();
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &fa, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  close(out[1]);
  close(err[1]);
  if (rc != 0) {
    close(out[0]);
    close(err[0]);
    return absl::FailedPreconditionError(
        absl::StrCat(args[0], ": cannot start: ", std::strerror(rc)));
  }
  child->pid = pid;
  child->out_fd = out[0];
  child->err_fd = err[0];
  fcntl(out[0], F_SETFL, fcntl(out[0], F_GETFL) | O_NONBLOCK);
  fcntl(err[0], F_SETFL, fcntl(err[0], F_GETFL) | O_NONBLOCK);
  return child;
}

// Reads what is there without blocking; false at end of file (the fd is then closed).
bool ReadSome(int* fd, std::string* into) {
  char buf[8192];
  for (;;) {
    const ssize_t n = read(*fd, buf, sizeof buf);
    if (n > 0) {
      into->append(buf, static_cast<size_t>(n));
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return true;
    close(*fd);
    *fd = -1;
    return false;
  }
}

// Splits complete lines off the front of `buf`.
template <typename F>
void TakeLines(std::string* buf, F on_line) {
  size_t start = 0;
  for (size_t nl; (nl = buf->find('\n', start)) != std::string::npos; start = nl + 1) {
    on_line(buf->substr(start, nl - start));
  }
  buf->erase(0, start);
}

bool ParseCheckpointLine(const std::string& line, uint64_t* iteration, std::string* path) {
  const size_t at = line.find("checkpoint iteration=");
  if (at == std::string::npos) return false;
  const std::string rest = line.substr(at + std::strlen("checkpoint iteration="));
  const size_t sp = rest.find(" path=");
  if (sp == std::string::npos) return false;
  // The path is the rest of the line: it may hold spaces.
  *path = rest.substr(sp + std::strlen(" path="));
  return absl::SimpleAtoi(rest.substr(0, sp), iteration);
}

std::string ExitDescription(const std::string& program, int status) {
  if (WIFEXITED(status)) return absl::StrCat(program, " exited with status ", WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    return absl::StrCat(program, " was killed by signal ", WTERMSIG(status), " (",
                        strsignal(WTERMSIG(status)), ")");
  }
  return absl::StrCat(program, " ended with wait status ", status);
}

// The end of the command's stderr, whole lines, on one line; viabsolve's own error line
// first when mpirun's closing banner would push it out of the tail.
std::string ErrorDetail(const std::string& stderr_text, const std::string& error_line) {
  std::vector<std::string> lines;
  for (absl::string_view l : absl::StrSplit(stderr_text, '\n', absl::SkipWhitespace())) {
    std::string s(l);
    // mpirun's banners are rows of dashes.
    if (s.find_first_not_of("- ") == std::string::npos) continue;
    lines.push_back(std::move(s));
  }
  std::vector<std::string> tail;
  size_t bytes = 0;
  for (auto it = lines.rbegin(); it != lines.rend(); ++it) {
    if (!tail.empty() && bytes + it->size() > kErrorTailBytes) break;
    bytes += it->size() + 3;
    tail.insert(tail.begin(), *it);
  }
  std::string out = absl::StrJoin(tail, " | ");
  if (out.size() > kErrorTailBytes) out = "..." + out.substr(out.size() - kErrorTailBytes);
  if (!error_line.empty() && out.find(error_line) == std::string::npos) {
    out = absl::StrCat(error_line, " | ... ", out);
  }
  return out.empty() ? "(no output on stderr)" : out;
}

}  // namespace

absl::StatusOr<LaunchOutcome> InProcessLauncher::Run(LaunchRequest& req) {
  const std::string& cp = req.checkpoint_path;
  SolveControl control;
  control.stop = req.stop;
  control.on_progress = req.on_progress;
  control.checkpoint_seconds = req.checkpoint_seconds;
  control.on_checkpoint = [&](const Kernel& k) {
    if (absl::Status s = WriteKernel(k, cp); !s.ok()) {
      LogWarn("job_checkpoint_failed",
              absl::StrCat("job ", req.job_id, ": checkpoint: ", s.message()),
              {{"job", req.job_id}, {"reason", s.message()}});
      return;
    }
    if (req.on_checkpoint) req.on_checkpoint(k.stats.iterations);
  };
  ASSIGN_OR_RETURN(Kernel kernel,
                   Solve(*req.problem, control, req.resume ? &*req.resume : nullptr));
  LaunchOutcome out;
  if (kernel.complete) {
    // The spec's verify section, so that the published kernel carries its figures. A cancel
    // keeps nothing, as during the solve; a shutdown or a failed check publishes the kernel
    // without them (`viabsolve verify` adds them later).
    if (std::optional<VerifyOptions> vo = SpecVerifyOptions(*req.problem)) {
      vo->cancelled = [&req] {
        return (req.cancel != nullptr && req.cancel->load()) ||
               (req.stop != nullptr && req.stop->load());
      };
      absl::StatusOr<Verification> v = VerifyKernel(kernel, *req.problem->model, *vo);
      if (v.ok()) {
        kernel.stats.verification = *std::move(v);
      } else if (req.cancel != nullptr && req.cancel->load()) {
        return out;
      } else {
        LogWarn("job_verify_failed",
                absl::StrCat("job ", req.job_id, ": the spec's verify section: ",
                             v.status().message(), "; the kernel is published without it"),
                {{"job", req.job_id}, {"reason", v.status().message()}});
      }
    }
    out.complete = true;
    out.kernel = std::make_unique<Kernel>(std::move(kernel));
    return out;
  }
  out.iteration = kernel.stats.iterations;
  if (req.cancel != nullptr && req.cancel->load()) return out;  // a cancelled job keeps nothing
  if (absl::Status s = WriteKernel(kernel, cp); s.ok()) {
    out.checkpointed = true;
  } else {
    LogWarn("job_checkpoint_failed",
            absl::StrCat("job ", req.job_id, ": checkpoint at shutdown: ", s.message()),
            {{"job", req.job_id}, {"reason", s.message()}});
  }
  return out;
}

absl::StatusOr<std::string> FindExecutable(const std::string& name) {
  if (name.find('/') != std::string::npos) {
    if (IsExecutableFile(name)) return fs::absolute(name).lexically_normal().string();
    return absl::NotFoundError(absl::StrCat(name, ": not an executable file"));
  }
  const char* path = std::getenv("PATH");
  for (absl::string_view dir : absl::StrSplit(path ? path : "", ':', absl::SkipEmpty())) {
    const std::string candidate = absl::StrCat(dir, "/", name);
    if (IsExecutableFile(candidate)) return candidate;
  }
  return absl::NotFoundError(absl::StrCat(name, ": not found on PATH"));
}

absl::StatusOr<std::string> FindViabsolve() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path dir = self.parent_path();
    for (const fs::path& p :
         {dir / "viabsolve",
          (dir / ".." / "apps" / "viabsolve" / "viabsolve").lexically_normal()}) {
      if (IsExecutableFile(p.string())) return p.string();
    }
  }
  absl::StatusOr<std::string> on_path = FindExecutable("viabsolve");
  if (on_path.ok()) return on_path;
  return absl::NotFoundError(absl::StrCat("no viabsolve beside ", ec ? "viabd" : self.string(),
                                          ", in its build tree or on PATH"));
}

// The floating-point keys of a progress line and the Progress fields they set.
constexpr std::pair<absl::string_view, double Progress::*> kDoubleFields[] = {
    {"residual", &Progress::residual},
    {"tolerance", &Progress::tolerance},
    {"kernel_fraction", &Progress::kernel_fraction},
    {"elapsed_s", &Progress::elapsed_seconds},
    {"eta_s", &Progress::eta_seconds},
    {"fraction_done", &Progress::fraction_done},
    {"sweeps_per_s", &Progress::sweeps_per_second},
};

bool ParseProgressLine(const std::string& line, Progress* p) {
  const size_t at = line.find("progress iteration=");
  if (at == std::string::npos) return false;
  Progress out;
  bool have_iteration = false;
  for (absl::string_view kv : absl::StrSplit(
           absl::string_view(line).substr(at + std::strlen("progress ")), ' ', absl::SkipEmpty())) {
    const size_t eq = kv.find('=');
    if (eq == absl::string_view::npos) continue;
    const absl::string_view key = kv.substr(0, eq), value = kv.substr(eq + 1);
    double d = 0;
    uint64_t u = 0;
    if (key == "iteration" && absl::SimpleAtoi(value, &u)) {
      out.iteration = u;
      have_iteration = true;
    } else if (key == "max_iterations" && absl::SimpleAtoi(value, &u)) {
      out.max_iterations = u;
    } else if (key == "part" && absl::SimpleAtoi(value, &u)) {
      out.part = static_cast<uint32_t>(u);
    } else if (key == "parts" && absl::SimpleAtoi(value, &u)) {
      out.parts = static_cast<uint32_t>(u);
    } else if (key == "part_model") {
      out.part_model = std::string(value);
    } else if (absl::SimpleAtod(value, &d)) {
      for (const auto& [name, field] : kDoubleFields) {
        if (key == name) out.*field = d;
      }
    }
  }
  if (!have_iteration) return false;
  *p = out;
  return true;
}

absl::StatusOr<std::unique_ptr<MpirunLauncher>> MpirunLauncher::Create(
    const MpirunOptions& options) {
  std::unique_ptr<MpirunLauncher> l(new MpirunLauncher());
  const std::string mpirun = options.mpirun.empty() ? "mpirun" : options.mpirun;
  absl::StatusOr<std::string> found = FindExecutable(mpirun);
  if (!found.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("--mpirun ", found.status().message()));
  }
  l->mpirun_ = *found;
  if (options.ranks < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("--mpi-ranks ", options.ranks, ": must be at least 1"));
  }
  l->ranks_ = options.ranks;
  l->mpirun_args_ = options.mpirun_args;
  if (options.viabsolve.empty()) {
    found = FindViabsolve();
    if (!found.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("--viabsolve: ", found.status().message(), "; give --viabsolve PATH"));
    }
  } else {
    found = FindExecutable(options.viabsolve);
    if (!found.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("--viabsolve ", found.status().message()));
    }
  }
  l->viabsolve_ = *found;
  return l;
}

std::string MpirunLauncher::Describe() const {
  std::vector<std::string> words = {mpirun_};
  words.insert(words.end(), mpirun_args_.begin(), mpirun_args_.end());
  words.push_back("-n");
  words.push_back(std::to_string(ranks_));
  words.push_back(viabsolve_);
  std::vector<std::string> quoted;
  for (const std::string& w : words) quoted.push_back(ShellQuote(w));
  return absl::StrJoin(quoted, " ");
}

std::vector<std::string> MpirunLauncher::Command(const LaunchRequest& req,
                                                 const std::string& spec_path,
                                                 const std::string& out_path, bool resume) const {
  std::vector<std::string> a = {mpirun_};
  a.insert(a.end(), mpirun_args_.begin(), mpirun_args_.end());
  // -n rather than -np: Open MPI and MPICH take both, srun only -n.
  a.insert(a.end(), {"-n", std::to_string(ranks_), viabsolve_, spec_path, "-o", out_path,
                     "--checkpoint", req.checkpoint_path, "--checkpoint-every",
                     absl::StrCat(req.checkpoint_seconds), "--progress-format", "lines"});
  if (resume) a.insert(a.end(), {"--resume", req.checkpoint_path});
  return a;
}

absl::StatusOr<LaunchOutcome> MpirunLauncher::Run(LaunchRequest& req) {
  // viabsolve reads the checkpoint itself; the manager's copy only proved it usable.
  const bool resume = req.resume.has_value();
  req.resume.reset();
  const fs::path dir(req.work_dir);
  const std::string spec_path = (dir / (req.job_id + ".spec.json")).string();
  const std::string out_path = (dir / (req.job_id + ".result.h5")).string();
  struct RemoveSpec {
    const std::string& path;
    ~RemoveSpec() {
      std::error_code ec;
      fs::remove(path, ec);
    }
  } remove_spec{spec_path};
  // The command may start on another node of a cluster: the spec must be on disk, whole,
  // under its final name before it does.
  RETURN_IF_ERROR(base::WriteFileAtomically(spec_path, req.spec_json));
  std::error_code ec;
  fs::remove(out_path, ec);  // an earlier run's, never adopted

  const std::vector<std::string> args = Command(req, spec_path, out_path, resume);
  std::vector<std::string> quoted;
  for (const std::string& a : args) quoted.push_back(ShellQuote(a));
  const std::string command = absl::StrJoin(quoted, " ");
  ASSIGN_OR_RETURN(const std::unique_ptr<Child> spawned, Spawn(args));
  Child& child = *spawned;
  LogInfo("job_launched", absl::StrCat("job ", req.job_id, " launched: ", command),
          {{"job", req.job_id}, {"pid", static_cast<int>(child.pid)}, {"command", command}});

  std::string out_buf, err_text, error_line;
  bool sent_stop = false, sent_term = false, sent_kill = false;
  Clock::time_point term_at;
  bool checkpoint_after_stop = false, saw_checkpoint = false;
  uint64_t last_iteration = 0, checkpoint_iteration = 0;
  auto on_out_line = [&](const std::string& line) {
    Progress p;
    uint64_t it = 0;
    std::string path;
    if (ParseProgressLine(line, &p)) {
      last_iteration = p.iteration;
      if (req.on_progress) req.on_progress(p);
    } else if (ParseCheckpointLine(line, &it, &path) && path == req.checkpoint_path) {
      if (req.on_checkpoint) req.on_checkpoint(it);
      saw_checkpoint = true;
      checkpoint_iteration = it;
      if (sent_stop) checkpoint_after_stop = true;
    }
  };
  auto read_pipes = [&] {
    if (child.out_fd >= 0) {
      ReadSome(&child.out_fd, &out_buf);
      TakeLines(&out_buf, on_out_line);
    }
    if (child.err_fd >= 0) {
      ReadSome(&child.err_fd, &err_text);
      size_t start = 0;
      for (size_t nl; (nl = err_text.find('\n', start)) != std::string::npos; start = nl + 1) {
        const std::string line = err_text.substr(start, nl - start);
        if (line.find("viabsolve: error:") != std::string::npos) error_line = line;
      }
      // Only the tail is ever quoted.
      if (err_text.size() > 16384) err_text.erase(0, err_text.size() - 8192);
    }
  };
  for (;;) {
    pollfd fds[2];
    nfds_t n = 0;
    for (int fd : {child.out_fd, child.err_fd}) {
      if (fd >= 0) fds[n++] = {fd, POLLIN, 0};
    }
    // 200 ms: how soon a cancel or a shutdown reaches the command.
    if (n > 0) {
      poll(fds, n, 200);
    } else {
      usleep(200 * 1000);  // it closed both pipes; waiting for it to exit
    }
    read_pipes();
    const pid_t r = waitpid(child.pid, &child.status, WNOHANG);
    if (r == child.pid || (r < 0 && errno == ECHILD)) {
      child.reaped = true;
      break;
    }
    const bool cancel = req.cancel != nullptr && req.cancel->load();
    if (!sent_stop && req.stop != nullptr && req.stop->load()) {
      // A shutdown wants the checkpoint: SIGUSR1, which mpirun forwards to every rank and
      // viabsolve takes as SIGTERM (mpirun kills the ranks a second after a SIGTERM, before
      // a large checkpoint is written). A cancel wants nothing: SIGTERM.
      kill(-child.pid, cancel ? SIGTERM : SIGUSR1);
      sent_stop = true;
      if (cancel) {
        sent_term = true;
        term_at = Clock::now();
      }
    } else if (sent_stop && !sent_term && cancel) {
      kill(-child.pid, SIGTERM);
      sent_term = true;
      term_at = Clock::now();
    }
    if (sent_term && !sent_kill && Clock::now() - term_at > kCancelGrace) {
      LogWarn("job_killed",
              absl::StrCat("job ", req.job_id, ": no exit ", kCancelGrace.count(),
                           " s after SIGTERM; killing its processes"),
              {{"job", req.job_id}, {"pid", static_cast<int>(child.pid)}});
      KillTree(child.pid, SIGKILL);
      sent_kill = true;
    }
  }
  // What it wrote before it exited is still in the pipes.
  read_pipes();
  if (!out_buf.empty()) {
    on_out_line(out_buf);
    out_buf.clear();
  }

  LaunchOutcome outcome;
  if (WIFEXITED(child.status) && WEXITSTATUS(child.status) == 0) {
    if (fs::exists(out_path, ec)) {
      outcome.complete = true;
      outcome.kernel_file = out_path;
      return outcome;
    }
    return absl::InternalError(absl::StrCat(fs::path(args[0]).filename().string(),
                                            " exited with status 0 but wrote no ", out_path, ": ",
                                            ErrorDetail(err_text, error_line)));
  }
  fs::remove(out_path, ec);
  // The stop may have reached the command before viabd's own signal did (a service manager
  // signalling every process of the unit): 130 is viabsolve's exit after writing the
  // checkpoint of an interruption, whose line then came last.
  const bool interrupted = WIFEXITED(child.status) && WEXITSTATUS(child.status) == 130;
  if (interrupted && saw_checkpoint) checkpoint_after_stop = true;
  if (sent_stop || (req.stop != nullptr && req.stop->load())) {
    if (!checkpoint_after_stop && !(req.cancel != nullptr && req.cancel->load())) {
      LogWarn("job_checkpoint_failed",
              absl::StrCat("job ", req.job_id, ": ",
                           ExitDescription(fs::path(args[0]).filename().string(), child.status),
                           " without a checkpoint of this stop; the job resumes from its last "
                           "one (or from scratch)"),
              {{"job", req.job_id}, {"reason", ErrorDetail(err_text, error_line)}});
    }
    outcome.checkpointed = checkpoint_after_stop;
    outcome.iteration = checkpoint_after_stop ? checkpoint_iteration : last_iteration;
    return outcome;
  }
  return absl::InternalError(
      absl::StrCat(ExitDescription(fs::path(args[0]).filename().string(), child.status), ": ",
                   ErrorDetail(err_text, error_line)));
}

}  // namespace viab::server
