#include "server/server.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "base/file.h"
#include "base/status_macros.h"
#include "grpcpp/ext/proto_server_reflection_plugin.h"
#include "grpcpp/security/server_credentials.h"
#include "grpcpp/server_builder.h"
#include "server/log.h"

namespace viab::server {

namespace {

// A PEM file named by a flag: a file that cannot be read is a bad flag (InvalidArgument, exit 2).
absl::StatusOr<std::string> ReadPem(const std::string& path, const char* flag) {
  absl::StatusOr<std::string> pem = base::ReadFile(path);
  if (!pem.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(flag, " ", pem.status().message()));
  }
  return pem;
}

// One server per store: two would both run the queued jobs. flock is released by the kernel
// when the process dies, so a kill -9 leaves no stale lock behind. The holder writes its pid
// into the file, so that a refused second server can name it. Returns the locked descriptor.
absl::StatusOr<int> LockStore(const std::string& store) {
  const std::filesystem::path jobs = std::filesystem::path(store) / ".jobs";
  std::error_code ec;
  std::filesystem::create_directories(jobs, ec);
  if (ec) return absl::InternalError(absl::StrCat("--store ", jobs.string(), ": ", ec.message()));
  const std::string lock_path = (jobs / "lock").string();
  const int fd = open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    return absl::InternalError(
        absl::StrCat("--store ", store, ": ", lock_path, ": ", std::strerror(errno)));
  }
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    char buf[32] = {};
    const ssize_t n = pread(fd, buf, sizeof buf - 1, 0);
    close(fd);
    std::string holder(buf, n > 0 ? static_cast<size_t>(n) : 0);
    holder = std::string(absl::StripAsciiWhitespace(holder));
    return absl::FailedPreconditionError(
        absl::StrCat("--store ", store, ": another viabd serves this store (", lock_path,
                     " is locked", holder.empty() ? "" : absl::StrCat(" by pid ", holder), ")"));
  }
  const std::string pid = absl::StrCat(getpid(), "\n");
  // A failure here only costs a refused second server the pid in its message; the lock holds.
  (void)!ftruncate(fd, 0);
  (void)!pwrite(fd, pid.data(), pid.size(), 0);
  return fd;
}

// The largest job id among the job files in `jobs_dir` (ID.checkpoint.h5, ID.spec.json,
// ID.result.h5), 0 if none.
int64_t LargestJobFileId(const std::filesystem::path& jobs_dir) {
  int64_t largest = 0;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(jobs_dir, ec)) {
    const std::string f = e.path().filename().string();
    const size_t dot = f.find('.');
    const std::string rest = dot == std::string::npos ? "" : f.substr(dot);
    int64_t id = 0;
    if ((rest == ".checkpoint.h5" || rest == ".spec.json" || rest == ".result.h5") &&
        absl::SimpleAtoi(f.substr(0, dot), &id)) {
      largest = std::max(largest, id);
    }
  }
  return largest;
}

std::string UtcStamp() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%dT%H%M%SZ", &tm);
  return buf;
}

// The job database, or a fresh one in its place when it is damaged. The kernels do not depend
// on it, so a file that is not a database (or fails SQLite's quick_check) must not keep the
// server from serving them: it is moved aside whole (with its -wal and -shm, for a salvage with
// `sqlite3 FILE .recover`), an error line says where and what was lost, and an empty table
// starts. Any other failure (disk full, permissions) refuses the start with the file left alone.
absl::StatusOr<std::unique_ptr<JobStore>> OpenJobDatabase(const std::filesystem::path& jobs_dir) {
  const std::string path = (jobs_dir / "jobs.db").string();
  // SQLite takes an empty file for an empty database: a job table truncated to nothing (a full
  // disk, a bad copy, a restore gone wrong) would start as if there had never been a job.
  std::error_code size_ec;
  if (std::filesystem::exists(path, size_ec) && std::filesystem::file_size(path, size_ec) == 0 &&
      !size_ec) {
    const int64_t last_id = LargestJobFileId(jobs_dir);
    LogError("job_database_empty",
             absl::StrCat(path,
                          ": the job database is an empty file (0 bytes): starting an empty job "
                          "table; if it held jobs, they are lost (restore it from a backup, "
                          "with viabd stopped)",
                          last_id > 0 ? absl::StrCat("; job files up to id ", last_id,
                                                     " remain in ", jobs_dir.string())
                                      : ""),
             {{"path", path}, {"next_job_id", last_id + 1}});
    ASSIGN_OR_RETURN(std::unique_ptr<JobStore> fresh, JobStore::Open(path));
    if (last_id > 0) RETURN_IF_ERROR(fresh->StartIdsAfter(last_id));
    return fresh;
  }
  absl::StatusOr<std::unique_ptr<JobStore>> db = JobStore::Open(path);
  if (db.ok() || db.status().code() != absl::StatusCode::kDataLoss) return db;
  std::string aside = absl::StrCat(path, ".corrupt-", UtcStamp());
  std::error_code ec;
  for (int n = 2; std::filesystem::exists(aside, ec); ++n) {
    aside = absl::StrCat(path, ".corrupt-", UtcStamp(), "-", n);
  }
  for (const char* suffix : {"", "-wal", "-shm"}) {
    const std::string from = path + suffix;
    if (!std::filesystem::exists(from, ec)) continue;
    std::filesystem::rename(from, aside + suffix, ec);
    if (ec) {
      return absl::InternalError(absl::StrCat(db.status().message(), "; moving it aside to ", aside,
                                              suffix, " failed: ", ec.message()));
    }
  }
  // No new job may take over a lost job's checkpoint (the operator may still resume it with
  // viabsolve --resume): ids start after those of the job files left in .jobs/.
  const int64_t last_id = LargestJobFileId(jobs_dir);
  LogError("job_database_corrupt",
           absl::StrCat(db.status().message(), ": moved to ", aside,
                        "; starting an empty job table (the jobs it held are lost; the kernels "
                        "are served as before)",
                        last_id > 0 ? absl::StrCat("; new job ids start at ", last_id + 1) : ""),
           {{"path", path},
            {"moved_to", aside},
            {"reason", db.status().message()},
            {"next_job_id", last_id + 1}});
  ASSIGN_OR_RETURN(std::unique_ptr<JobStore> fresh, JobStore::Open(path));
  if (last_id > 0) RETURN_IF_ERROR(fresh->StartIdsAfter(last_id));
  return fresh;
}

// Refuses what would open every mutation to the network, warns about a token sent in clear.
// Checked before the store is touched, like every flag, for each listener (`flag` names it).
absl::Status CheckExposure(const ServerOptions& options, const std::string& listen,
                           const char* flag) {
  if (IsLoopbackListen(listen)) return absl::OkStatus();
  const bool tls = !options.tls_cert.empty();
  if (options.token.empty()) {
    if (!options.allow_unauthenticated) {
      return absl::InvalidArgumentError(absl::StrCat(
          flag, " ", listen,
          ": not a loopback address, and no --token or --token-file: anyone who reaches the "
          "port could submit solves, cancel jobs and delete kernels. Give a token (with TLS "
          "beyond a trusted network), or --allow-unauthenticated when the network in front "
          "(a firewall, a published port, a Kubernetes Service) decides who connects"));
    }
    LogWarn("unauthenticated_listen",
            absl::StrCat(flag, " ", listen,
                         " without a token (--allow-unauthenticated): whoever reaches the port "
                         "can submit solves, cancel jobs and delete kernels"),
            {{"listen", listen}, {"flag", flag}, {"tls", tls}});
  } else if (!tls) {
    LogWarn("token_without_tls",
            absl::StrCat(flag, " ", listen,
                         " with a token but no TLS: the token crosses the network in clear "
                         "(--tls-cert/--tls-key)"),
            {{"listen", listen}, {"flag", flag}});
  }
  return absl::OkStatus();
}

}  // namespace

bool IsLoopbackListen(const std::string& listen) {
  if (absl::StartsWith(listen, "unix:") || absl::StartsWith(listen, "unix-abstract:")) {
    return true;
  }
  std::string host;
  if (absl::StartsWith(listen, "[")) {
    const size_t close = listen.find(']');
    if (close == std::string::npos) return false;
    host = listen.substr(1, close - 1);
  } else {
    const size_t colon = listen.rfind(':');
    host = colon == std::string::npos ? listen : listen.substr(0, colon);
  }
  if (absl::AsciiStrToLower(host) == "localhost") return true;
  in_addr v4;
  if (inet_pton(AF_INET, host.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6;
  if (inet_pton(AF_INET6, host.c_str(), &v6) == 1) {
    if (IN6_IS_ADDR_LOOPBACK(&v6)) return true;
    // ::ffff:127.x.x.x, an IPv4 loopback address in IPv6 form.
    return IN6_IS_ADDR_V4MAPPED(&v6) && v6.s6_addr[12] == 127;
  }
  return false;
}

absl::StatusOr<std::unique_ptr<Server>> Server::Start(const ServerOptions& options) {
  if (options.tls_cert.empty() != options.tls_key.empty()) {
    return absl::InvalidArgumentError("--tls-cert and --tls-key: give both or neither");
  }
  if (options.max_batch < 1) return absl::InvalidArgumentError("--max-batch: must be >= 1");
  if (options.models == nullptr) {
    return absl::InvalidArgumentError("models: no model registry given (ServerOptions.models)");
  }
  // Checked before the store is touched: a bad flag is refused with nothing changed.
  // The metrics carry no secrets and change nothing, but they tell whoever reaches the port what
  // is served and how busy the server is.
  if (!options.metrics_listen.empty() && !IsLoopbackListen(options.metrics_listen)) {
    LogWarn("metrics_beyond_loopback",
            absl::StrCat("--metrics-listen ", options.metrics_listen,
                         ": not a loopback address: whoever reaches the port reads the metrics "
                         "(kernels, jobs, call rates); they are served without token or TLS"),
            {{"metrics_listen", options.metrics_listen}});
  }
  RETURN_IF_ERROR(CheckExposure(options, options.listen, "--listen"));
  if (!options.http_listen.empty()) {
    RETURN_IF_ERROR(CheckExposure(options, options.http_listen, "--http-listen"));
  }
  std::unique_ptr<SolveLauncher> launcher;
  if (options.launcher == "mpirun") {
    ASSIGN_OR_RETURN(launcher, MpirunLauncher::Create(options.mpirun));
  } else if (options.launcher == "in-process") {
    launcher = std::make_unique<InProcessLauncher>();
  } else {
    return absl::InvalidArgumentError(
        absl::StrCat("--launcher ", options.launcher, ": expected in-process or mpirun"));
  }
  std::unique_ptr<Server> s(new Server());
  s->launcher_ = launcher->Describe();
  // The lock before anything reads the store: a second viabd must fail at once, not after
  // loading and checksumming every kernel (minutes for a large store).
  ASSIGN_OR_RETURN(s->lock_fd_, LockStore(options.store));
  s->kernels_ = std::make_unique<KernelStore>(options.store, *options.models);
  // Holding the lock, nobody else writes here: what a killed writer left behind can go.
  s->kernels_->RemoveStaleTemporaries();
  ASSIGN_OR_RETURN(s->kernels_loaded_, s->kernels_->LoadAll());
  ASSIGN_OR_RETURN(s->jobs_, OpenJobDatabase(std::filesystem::path(options.store) / ".jobs"));
  SolveOptions so;
  so.workers = options.workers;
  so.threads = options.threads;
  so.checkpoint_seconds = options.checkpoint_seconds;
  so.nice = options.solve_nice;
  so.max_job_memory_mib = options.max_job_memory_mib;
  s->manager_ =
      std::make_unique<SolveManager>(s->kernels_.get(), s->jobs_.get(), so, std::move(launcher));
  RETURN_IF_ERROR(s->manager_->Recover());

  s->auth_ = std::make_unique<Authorizer>(options.token);
  s->kernel_service_ =
      std::make_unique<KernelServiceImpl>(s->kernels_.get(), s->auth_.get(), options.max_batch);
  s->solve_service_ =
      std::make_unique<SolveServiceImpl>(s->manager_.get(), s->auth_.get(), &s->stopping_);
  s->health_service_ = std::make_unique<HealthServiceImpl>(&s->stopping_);
  s->grpc_kernel_service_ = std::make_unique<GrpcKernelService>(s->kernel_service_.get());
  s->grpc_solve_service_ = std::make_unique<GrpcSolveService>(s->solve_service_.get());
  s->grpc_health_service_ = std::make_unique<GrpcHealthService>(s->health_service_.get());

  std::shared_ptr<grpc::ServerCredentials> creds;
  if (!options.tls_cert.empty()) {
    ASSIGN_OR_RETURN(std::string cert, ReadPem(options.tls_cert, "--tls-cert"));
    ASSIGN_OR_RETURN(std::string key, ReadPem(options.tls_key, "--tls-key"));
    grpc::SslServerCredentialsOptions ssl;
    ssl.pem_key_cert_pairs.push_back({key, cert});
    creds = grpc::SslServerCredentials(ssl);
  } else {
    creds = grpc::InsecureServerCredentials();
  }
  s->metrics_ = std::make_unique<Metrics>();
  {
    using Sample = Metrics::Sample;
    KernelStore* ks = s->kernels_.get();
    SolveManager* sm = s->manager_.get();
    s->metrics_->AddGauge(
        {"viabd_kernels_loaded", Metrics::Type::kGauge, "Kernels served from the store.", [ks] {
           return std::vector<Sample>{{{}, static_cast<double>(ks->List().size())}};
         }});
    s->metrics_->AddGauge({"viabd_kernel_bytes", Metrics::Type::kGauge,
                           "Bytes of the kernel files served (their values are held in memory).",
                           [ks] {
                             double bytes = 0;
                             for (const auto& k : ks->List()) bytes += k->file_bytes;
                             return std::vector<Sample>{{{}, bytes}};
                           }});
    s->metrics_->AddGauge(
        {"viabd_kernel_load_failures_total", Metrics::Type::kCounter,
         "Kernel files that failed to load (checksum, truncated, unknown model).", [ks] {
           return std::vector<Sample>{{{}, static_cast<double>(ks->load_failures())}};
         }});
    s->metrics_->AddGauge(
        {"viabd_jobs", Metrics::Type::kGauge, "Jobs in the job database, by state.", [sm] {
           std::map<std::string, int> by_state;
           for (int st = v1::JobState_MIN; st <= v1::JobState_MAX; ++st) {
             if (v1::JobState_IsValid(st) && st != v1::JOB_STATE_UNSPECIFIED) {
               by_state[v1::JobState_Name(static_cast<v1::JobState>(st))] = 0;
             }
           }
           for (const v1::Job& j : sm->List()) ++by_state[v1::JobState_Name(j.state())];
           std::vector<Sample> out;
           for (const auto& [name, n] : by_state) {
             out.push_back({{{"state", name}}, static_cast<double>(n)});
           }
           return out;
         }});
    s->metrics_->AddGauge(
        {"viabd_solve_iterations_total", Metrics::Type::kCounter,
         "Solver sweeps done by this process's jobs.", [sm] {
           return std::vector<Sample>{{{}, static_cast<double>(sm->iterations_total())}};
         }});
  }

  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(options.listen, creds, &s->port_);
  builder.SetMaxReceiveMessageSize(static_cast<int>(kMaxMessageBytes));
  builder.SetMaxSendMessageSize(static_cast<int>(kMaxMessageBytes));
  // The synchronous server's default of 2 pollers makes every burst of concurrent calls
  // spawn and retire threads; keeping up to max_pollers alive measured 30-50 % more unary
  // Feedback throughput with 16 clients on 2 cores (docs/performance.md).
  builder.SetSyncServerOption(grpc::ServerBuilder::SyncServerOption::MAX_POLLERS,
                              std::max(2, options.max_pollers));
  builder.RegisterService(s->grpc_kernel_service_.get());
  builder.RegisterService(s->grpc_solve_service_.get());
  // Our own grpc.health.v1.Health rather than grpc::EnableDefaultHealthCheckService: the
  // default one carries no descriptor that reflection could describe (docs/server.md).
  builder.RegisterService(s->grpc_health_service_.get());
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> interceptors;
  interceptors.push_back(MetricsInterceptorFactory(s->metrics_.get()));
  builder.experimental().SetInterceptorCreators(std::move(interceptors));
  s->server_ = builder.BuildAndStart();
  if (!s->server_ || s->port_ == 0) {
    return absl::UnavailableError(absl::StrCat("--listen ", options.listen, ": cannot listen"));
  }
  if (!options.metrics_listen.empty()) {
    ASSIGN_OR_RETURN(s->metrics_http_,
                     MetricsHttpServer::Start(options.metrics_listen, s->metrics_.get()));
  }
  if (!options.http_listen.empty()) {
    HttpOptions http;
    http.listen = options.http_listen;
    http.tls_cert = options.tls_cert;
    http.tls_key = options.tls_key;
    http.allow_origin = options.http_allow_origin;
    ASSIGN_OR_RETURN(s->http_,
                     HttpApi::Start(http, {s->kernel_service_.get(), s->solve_service_.get(),
                                           s->health_service_.get(), s->metrics_.get()}));
  }
  s->manager_->Start();
  s->rescan_seconds_ = options.rescan_seconds;
  if (options.rescan_seconds > 0) s->rescanner_ = std::thread([p = s.get()] { p->RescanLoop(); });
  return s;
}

void Server::RescanLoop() {
  std::unique_lock<std::mutex> lock(rescan_mu_);
  while (!stopping_.load()) {
    rescan_cv_.wait_for(lock, std::chrono::duration<double>(rescan_seconds_),
                        [this] { return stopping_.load(); });
    if (stopping_.load()) break;
    lock.unlock();
    // Loading happens here, off every RPC thread; queries keep their handles meanwhile.
    absl::StatusOr<int> n = kernels_->Rescan();
    if (!n.ok()) {
      LogError("rescan_failed", absl::StrCat("rescan: ", n.status().message()),
               {{"reason", n.status().message()}});
    }
    lock.lock();
  }
}

void Server::Shutdown(std::chrono::milliseconds grace) {
  if (shut_down_) return;
  shut_down_ = true;
  {
    std::lock_guard<std::mutex> lock(rescan_mu_);
    stopping_.store(true);
  }
  rescan_cv_.notify_all();
  if (rescanner_.joinable()) rescanner_.join();
  // Jobs first: each stops after its current sweep and writes a checkpoint while the server
  // still answers queries. A Start that failed half way leaves some of these null.
  if (manager_) manager_->Shutdown();
  if (server_) {
    server_->Shutdown(std::chrono::system_clock::now() + grace);
    server_->Wait();
  }
  // After gRPC's grace: its requests in flight finish (a watch stream ends, stopping_ is set).
  if (http_) http_->Stop();
  metrics_http_.reset();
}

Server::~Server() {
  Shutdown(std::chrono::milliseconds(0));
  if (lock_fd_ >= 0) close(lock_fd_);
}

}  // namespace viab::server
