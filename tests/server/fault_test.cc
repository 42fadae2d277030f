// Faults against a real viabd (label server):
//   KillNineDuringKernelWrite   kill -9 while a finished solve's kernel is being written: the
//                               half file is never served, the temporary is removed on restart,
//                               the job runs again and its kernel is whole.
//   CorruptAndTruncatedKernels  a bit flip (checksum) and a truncation in store files: each is
//                               refused with its reason in the log, the rest served.
//   DownloadOfAKernelDamaged... a served kernel's file damaged on disk: Value goes on from
//                               memory, Download fails with DATA_LOSS before sending a byte.
//   CorruptJobDatabase...       jobs.db overwritten with junk: moved aside, a fresh job table,
//                               the kernels served.
//   RestartUnderQueryLoad       clients query continuously while viabd is killed (-9, then
//                               SIGTERM) and restarted on the same port: every client gets
//                               answers again, none crashes.
// Disk full is tests/server/disk_full_test.sh (it needs a tmpfs mount).
#include <poll.h>
#include <sys/inotify.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "client/viab_client.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "solver/kernel_io.h"
#include "solver/models/examples.h"
#include "solver/problem.h"
#include "tests/server/server_process.h"
#include "tests/solver/test_specs.h"
#include "viab/v1/kernel_service.grpc.pb.h"

namespace viab {
namespace {

namespace fs = std::filesystem;
using client::ClientOptions;
using client::ViabClient;
using testing::ServerProcess;

// The helpers return their failures; each caller ASSERTs on them (a failed StatusOr is never
// dereferenced, so a broken fixture fails its test instead of crashing the binary).
absl::StatusOr<v1::ProblemSpec> Spec(int nodes, uint64_t max_iterations) {
  absl::StatusOr<v1::ProblemSpec> spec = ParseSpecJson(
      testing::ReadFile(std::string(VIAB_SOURCE_DIR) + "/examples/double_integrator.json"));
  if (!spec.ok()) return spec.status();
  for (v1::Axis& a : *spec->mutable_axes()) a.set_nodes(nodes);
  if (max_iterations > 0) {
    spec->mutable_solver()->set_max_iterations(max_iterations);
    spec->mutable_solver()->set_tolerance(1e-12);
  }
  return spec;
}

absl::StatusOr<std::unique_ptr<ViabClient>> Connect(const std::string& target,
                                                    double timeout = 10) {
  ClientOptions o;
  o.target = target;
  o.timeout_seconds = timeout;
  return ViabClient::Connect(o);
}

v1::Job WaitFinal(ViabClient& c, const std::string& id, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  v1::Job last;
  while (std::chrono::steady_clock::now() < end) {
    absl::StatusOr<v1::Job> j = c.GetJob(id);
    if (j.ok()) {
      last = *j;
      if (last.state() == v1::SUCCEEDED || last.state() == v1::FAILED ||
          last.state() == v1::CANCELLED) {
        return last;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return last;
}

// Solves the double integrator at `nodes` per axis as kernel `name` and waits for SUCCEEDED.
::testing::AssertionResult SolveToSuccess(ViabClient& c, int nodes, const std::string& name) {
  absl::StatusOr<v1::ProblemSpec> spec = Spec(nodes, 0);
  if (!spec.ok()) return ::testing::AssertionFailure() << spec.status();
  absl::StatusOr<v1::Job> job = c.SubmitSolve(*spec, name);
  if (!job.ok()) return ::testing::AssertionFailure() << job.status();
  const v1::Job done = WaitFinal(c, job->id(), 60);
  if (done.state() != v1::SUCCEEDED) {
    return ::testing::AssertionFailure()
           << "job " << job->id() << " ended " << v1::JobState_Name(done.state());
  }
  return ::testing::AssertionSuccess();
}

// The same through a connection of its own, closed before the caller goes on.
::testing::AssertionResult SolveToSuccess(const std::string& target, int nodes,
                                          const std::string& name) {
  absl::StatusOr<std::unique_ptr<ViabClient>> connected = Connect(target);
  if (!connected.ok()) return ::testing::AssertionFailure() << connected.status();
  return SolveToSuccess(**connected, nodes, name);
}

bool WaitForLog(const ServerProcess& s, const std::string& text, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (s.Log().find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

std::vector<std::string> TempFiles(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string f = e.path().filename().string();
    if (f.find(".h5.tmp.") != std::string::npos) out.push_back(e.path().string());
  }
  return out;
}

// Each test's stores, removed when it ends (a failed ASSERT included; the test's ServerProcess,
// a local of its body, has been killed by then), and its connections.
class Faults : public ::testing::Test {
 protected:
  void TearDown() override {
    for (const std::string& dir : stores_) fs::remove_all(dir);
  }
  std::string NewStore(const std::string& tag) {
    stores_.push_back(testing::TempDir(tag));
    return stores_.back();
  }
  // A client of `server` in *c (replacing what was there), or the failure.
  static ::testing::AssertionResult ConnectTo(const ServerProcess& server,
                                              std::unique_ptr<ViabClient>* c) {
    absl::StatusOr<std::unique_ptr<ViabClient>> connected = Connect(server.target());
    if (!connected.ok()) return ::testing::AssertionFailure() << connected.status();
    *c = *std::move(connected);
    return ::testing::AssertionSuccess();
  }

 private:
  std::vector<std::string> stores_;
};

TEST_F(Faults, KillNineDuringKernelWriteLeavesNoHalfFile) {
  const std::string store = NewStore("fault-write");
  ServerProcess server(store, {"--threads", "2", "--checkpoint-every", "600"});
  ASSERT_TRUE(server.Start()) << server.Log();
  std::unique_ptr<ViabClient> c;
  ASSERT_TRUE(ConnectTo(server, &c));

  // inotify sees the temporary the moment WriteKernel creates it; writing and fsyncing
  // 5.8 MB takes far longer than the kill, so the process dies with the file half written.
  const int in = inotify_init1(IN_CLOEXEC | IN_NONBLOCK);
  ASSERT_GE(in, 0);
  ASSERT_GE(inotify_add_watch(in, store.c_str(), IN_CREATE), 0);
  absl::StatusOr<v1::ProblemSpec> spec = Spec(1201, 5);
  ASSERT_TRUE(spec.ok()) << spec.status();
  auto job = c->SubmitSolve(*spec, "big");
  ASSERT_TRUE(job.ok()) << job.status();
  std::string temp;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (temp.empty() && std::chrono::steady_clock::now() < end) {
    pollfd p{in, POLLIN, 0};
    if (poll(&p, 1, 200) <= 0) continue;
    alignas(inotify_event) char buf[4096];
    const ssize_t n = read(in, buf, sizeof buf);
    for (ssize_t off = 0; off < n;) {
      const auto* ev = reinterpret_cast<const inotify_event*>(buf + off);
      if (ev->len > 0 && std::string(ev->name).find(".big.h5.tmp.") == 0) {
        temp = store + "/" + ev->name;
        // Let the writer put 1 MiB down first (it cannot finish in this time: the
        // values alone are 5.8 MB and are fsynced before the rename).
        std::error_code ec;
        for (int i = 0; i < 20000 && fs::file_size(temp, ec) < (1u << 20); ++i) {
          std::this_thread::sleep_for(std::chrono::microseconds(100));
        }
        server.Kill(SIGKILL);
        break;
      }
      off += static_cast<ssize_t>(sizeof(inotify_event) + ev->len);
    }
  }
  close(in);
  ASSERT_FALSE(temp.empty()) << "the kernel's temporary never appeared\n" << server.Log();
  ASSERT_TRUE(fs::exists(temp)) << "killed after the rename?";
  EXPECT_FALSE(fs::exists(store + "/big.h5")) << "a kernel file appeared before it was whole";
  const uint64_t half_bytes = fs::file_size(temp);
  // What the killed writer left does not read as a kernel: had it been renamed in, the
  // loader would still have refused it.
  EXPECT_FALSE(ReadKernel(temp).ok()) << temp << " (" << half_bytes << " bytes) reads";
  std::printf("killed during the write of %s: %llu bytes on disk\n", temp.c_str(),
              static_cast<unsigned long long>(half_bytes));

  ASSERT_TRUE(server.Start()) << server.Log();
  ASSERT_TRUE(ConnectTo(server, &c));
  EXPECT_FALSE(fs::exists(temp)) << "the temporary was not cleaned up";
  EXPECT_NE(server.Log().find("event=temporary_removed"), std::string::npos) << server.Log();
  auto list = c->ListKernels();
  ASSERT_TRUE(list.ok()) << list.status();
  EXPECT_TRUE(list->empty());  // nothing half-written is served
  // The job was RUNNING when the server died: re-queued (from scratch: no checkpoint) and
  // finished; its kernel is whole (ReadKernel checks the CRC) and served.
  v1::Job done = WaitFinal(*c, job->id(), 60);
  ASSERT_EQ(done.state(), v1::SUCCEEDED) << done.error() << "\n" << server.Log();
  EXPECT_EQ(done.restarts(), 1u);
  EXPECT_TRUE(ReadKernel(store + "/big.h5").ok());
  EXPECT_TRUE(c->Value("big", {{0, 0}}).ok());
  EXPECT_TRUE(TempFiles(store).empty());
  EXPECT_EQ(server.Kill(SIGTERM), 0);
}

TEST_F(Faults, CorruptAndTruncatedKernelsAreRefusedTheRestServed) {
  const std::string store = NewStore("fault-corrupt");
  ServerProcess server(store, {"--threads", "2", "--rescan-every", "0.2"});
  ASSERT_TRUE(server.Start()) << server.Log();
  std::unique_ptr<ViabClient> c;
  ASSERT_TRUE(ConnectTo(server, &c));
  ASSERT_TRUE(SolveToSuccess(*c, 201, "di"));
  const std::string good = testing::ReadFile(store + "/di.h5");
  ASSERT_GT(good.size(), 100000u);

  // Copies of a good kernel: one with a flipped bit in its values (the bulk of the file),
  // one cut in half; written elsewhere and renamed in, as a careful copy would.
  std::string flipped = good;
  flipped[flipped.size() * 3 / 4] ^= 0x10;
  {
    std::ofstream(store + "/.flip.tmp", std::ios::binary) << flipped;
    std::ofstream(store + "/.trunc.tmp", std::ios::binary) << good.substr(0, good.size() / 2);
  }
  fs::rename(store + "/.flip.tmp", store + "/flipped.h5");
  fs::rename(store + "/.trunc.tmp", store + "/truncated.h5");
  EXPECT_TRUE(WaitForLog(server, "skipping " + store + "/flipped.h5", 10)) << server.Log();
  EXPECT_TRUE(WaitForLog(server, "skipping " + store + "/truncated.h5", 10)) << server.Log();
  const std::string log = server.Log();
  // The whole-file checksum (kernel format 2) refuses both before libhdf5 parses them.
  EXPECT_NE(log.find("skipping " + store + "/flipped.h5: " + store +
                     "/flipped.h5: file checksum mismatch (the file is corrupted)"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("/truncated.h5: truncated or extended"), std::string::npos) << log;
  EXPECT_NE(log.find("event=kernel_skipped"), std::string::npos);

  auto list = c->ListKernels();
  ASSERT_TRUE(list.ok()) << list.status();
  ASSERT_EQ(list->size(), 1u);
  EXPECT_EQ((*list)[0].name(), "di");
  EXPECT_EQ(c->GetKernel("flipped").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(c->GetKernel("truncated").status().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(c->Value("di", {{0, 0}}).ok());

  // And on a fresh start: the same refusals, the good kernel served.
  EXPECT_EQ(server.Kill(SIGTERM), 0);
  ASSERT_TRUE(server.Start()) << server.Log();
  ASSERT_TRUE(ConnectTo(server, &c));
  list = c->ListKernels();
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->size(), 1u);
  EXPECT_TRUE(c->Value("di", {{0, 0}}).ok());
  EXPECT_EQ(server.Kill(SIGTERM), 0);
}

// A served kernel's file damaged in place after it was loaded: the rescan refuses the file and
// Value goes on from the verified copy in memory, and Download sends none of the damaged bytes:
// DATA_LOSS before the first chunk, no file written by the client. Restored, it downloads again.
TEST_F(Faults, DownloadOfAKernelDamagedOnDiskIsRefused) {
  const std::string store = NewStore("fault-download");
  ServerProcess server(store, {"--threads", "2", "--rescan-every", "0.2"});
  ASSERT_TRUE(server.Start()) << server.Log();
  std::unique_ptr<ViabClient> c;
  ASSERT_TRUE(ConnectTo(server, &c));
  ASSERT_TRUE(SolveToSuccess(*c, 201, "di"));
  const std::string path = store + "/di.h5";
  const std::string good = testing::ReadFile(path);
  ASSERT_GT(good.size(), 100000u);
  absl::StatusOr<std::vector<double>> before = c->Value("di", {{0.1, 0.2}});
  ASSERT_TRUE(before.ok()) << before.status();

  // One byte flipped in place (the inode and the open handle stay), as a failing disk would.
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(good.size() * 3 / 4));
    f.put(static_cast<char>(good[good.size() * 3 / 4] ^ 0x10));
  }
  EXPECT_TRUE(WaitForLog(server, "skipping " + path, 10)) << server.Log();
  EXPECT_NE(server.Log().find("checksum mismatch"), std::string::npos) << server.Log();
  absl::StatusOr<std::vector<double>> after = c->Value("di", {{0.1, 0.2}});
  ASSERT_TRUE(after.ok()) << after.status();
  EXPECT_EQ(*after, *before);  // the verified copy in memory

  // Through viab_client: DATA_LOSS, and neither the target nor its temporary is left.
  const std::string out = store + "/../download-damaged.h5";
  absl::StatusOr<uint64_t> bytes = c->Download("di", out);
  EXPECT_EQ(bytes.status().code(), absl::StatusCode::kDataLoss) << bytes.status();
  EXPECT_NE(bytes.status().message().find("checksum"), std::string::npos) << bytes.status();
  // The client learns which kernel, never where the server keeps its files (issue 26).
  EXPECT_EQ(bytes.status().message().find(store), std::string::npos) << bytes.status();
  EXPECT_NE(bytes.status().message().find("STORE/di.h5"), std::string::npos) << bytes.status();
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".part"));
  // On the wire: not one chunk of the damaged file.
  {
    auto channel = grpc::CreateChannel(server.target(), grpc::InsecureChannelCredentials());
    auto stub = v1::KernelService::NewStub(channel);
    grpc::ClientContext ctx;
    v1::DownloadRequest request;
    request.set_kernel("di");
    request.set_chunk_bytes(4096);
    auto reader = stub->Download(&ctx, request);
    v1::DownloadChunk chunk;
    uint64_t received = 0;
    while (reader->Read(&chunk)) received += chunk.data().size();
    const grpc::Status status = reader->Finish();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::DATA_LOSS) << status.error_message();
    EXPECT_EQ(received, 0u) << "bytes of a file that fails its checksum were sent";
  }

  // The file restored: the rescan reloads it and the download is the store's file again.
  { std::ofstream(store + "/.restore.tmp", std::ios::binary) << good; }
  fs::rename(store + "/.restore.tmp", path);
  EXPECT_TRUE(WaitForLog(server, "reloaded " + path, 10)) << server.Log();
  bytes = c->Download("di", out);
  ASSERT_TRUE(bytes.ok()) << bytes.status();
  EXPECT_EQ(testing::ReadFile(out), good);
  fs::remove(out);
  EXPECT_EQ(server.Kill(SIGTERM), 0);
}

// A job database that is not one (here: overwritten with junk) does not keep viabd from
// serving its intact kernels: it is moved aside as jobs.db.corrupt-<UTC time> with an error
// line, a fresh job table starts, and new job ids start after the ids of the job files left
// in .jobs/ (so no new job takes over a lost job's checkpoint).
TEST_F(Faults, CorruptJobDatabaseIsMovedAsideAndTheKernelsServed) {
  const std::string store = NewStore("fault-jobsdb");
  // One solve thread: two OpenMP threads spinning at their barriers crawl on a loaded 2-core
  // machine, and these solves only need to exist.
  ServerProcess server(store, {"--threads", "1"});
  ASSERT_TRUE(server.Start()) << server.Log();
  ASSERT_TRUE(SolveToSuccess(server.target(), 41, "di"));
  ASSERT_EQ(server.Kill(SIGTERM), 0);
  const std::string jobs = store + "/.jobs";
  const std::string junk(8192, 'x');
  for (const char* suffix : {"-wal", "-shm"}) fs::remove(jobs + "/jobs.db" + suffix);
  { std::ofstream(jobs + "/jobs.db", std::ios::binary) << junk; }
  // A lost job's checkpoint, which the operator may still want (viabsolve --resume).
  { std::ofstream(jobs + "/7.checkpoint.h5", std::ios::binary) << "a lost job's checkpoint"; }

  ASSERT_TRUE(server.Start()) << "viabd did not start on a corrupt jobs.db\n" << server.Log();
  const std::string log = server.Log();
  EXPECT_NE(log.find("level=error event=job_database_corrupt"), std::string::npos) << log;
  std::vector<std::string> aside;
  for (const auto& e : fs::directory_iterator(jobs)) {
    if (e.path().filename().string().rfind("jobs.db.corrupt-", 0) == 0) {
      aside.push_back(e.path().string());
    }
  }
  ASSERT_EQ(aside.size(), 1u) << log;
  EXPECT_EQ(testing::ReadFile(aside[0]), junk);  // kept as it was, for a salvage
  EXPECT_NE(log.find(aside[0]), std::string::npos) << "the line names where it went\n" << log;

  std::unique_ptr<ViabClient> c;
  ASSERT_TRUE(ConnectTo(server, &c));
  EXPECT_TRUE(c->Value("di", {{0, 0}}).ok());  // the kernels are intact and served
  absl::StatusOr<std::vector<v1::Job>> listed = c->ListJobs();
  ASSERT_TRUE(listed.ok()) << listed.status();
  EXPECT_TRUE(listed->empty());
  absl::StatusOr<v1::ProblemSpec> spec = Spec(41, 0);
  ASSERT_TRUE(spec.ok()) << spec.status();
  auto job = c->SubmitSolve(*spec, "small");
  ASSERT_TRUE(job.ok()) << job.status();
  EXPECT_EQ(job->id(), "8");
  EXPECT_EQ(WaitFinal(*c, job->id(), 60).state(), v1::SUCCEEDED);
  EXPECT_TRUE(fs::exists(jobs + "/7.checkpoint.h5"));
  EXPECT_EQ(server.Kill(SIGTERM), 0);
  // The fresh table is a real one: the next start finds the job, and says nothing of corruption.
  ASSERT_TRUE(server.Start()) << server.Log();
  ASSERT_TRUE(ConnectTo(server, &c));
  listed = c->ListJobs();
  ASSERT_TRUE(listed.ok()) << listed.status();
  EXPECT_EQ(listed->size(), 1u);
  EXPECT_EQ(server.Kill(SIGTERM), 0);
}

TEST_F(Faults, RestartUnderQueryLoad) {
  const std::string store = NewStore("fault-restart");
  ServerProcess server(store, {"--threads", "2"});
  ASSERT_TRUE(server.Start()) << server.Log();
  ASSERT_TRUE(SolveToSuccess(server.target(), 101, "di"));
  // Restarts listen on the same port, as a supervisor restarting the service would.
  server.set_listen("127.0.0.1:" + std::to_string(server.port()));
  const std::string target = server.target();

  constexpr int kClients = 4;
  std::atomic<bool> stop{false};
  std::atomic<int> phase{0};  // bumped after each restart
  std::vector<std::atomic<int>> ok(kClients), failed(kClients), ok_after(kClients);
  std::vector<std::thread> clients;
  for (int t = 0; t < kClients; ++t) {
    clients.emplace_back([&, t] {
      // Short deadlines: a call to a dead server fails fast instead of hanging.
      absl::StatusOr<std::unique_ptr<ViabClient>> connected = Connect(target, 1.0);
      if (!connected.ok()) {
        ADD_FAILURE() << connected.status();
        return;
      }
      std::unique_ptr<ViabClient> mine = *std::move(connected);
      std::mt19937 rng(t);
      std::uniform_real_distribution<double> d(-1, 1);
      while (!stop.load()) {
        const int seen = phase.load();
        absl::Status s = t % 2 == 0
                             ? mine->Value("di", {{d(rng), d(rng)}}).status()
                             : mine->Feedback("di", {{{d(rng), d(rng)}, 0.05, {}, {}}}).status();
        if (s.ok()) {
          ++ok[t];
          if (seen == 2) ++ok_after[t];
        } else {
          ++failed[t];
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(server.Kill(SIGKILL), -SIGKILL);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_TRUE(server.Start()) << server.Log();
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  EXPECT_EQ(server.Kill(SIGTERM), 0) << server.Log();
  ASSERT_TRUE(server.Start()) << server.Log();
  const auto restarted = std::chrono::steady_clock::now();
  phase.store(2);
  // Every client must get answers again after the last restart (gRPC reconnects with
  // backoff; 20 s is far beyond its first retries).
  bool all = false;
  while (!all && std::chrono::steady_clock::now() - restarted < std::chrono::seconds(20)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    all = true;
    for (int t = 0; t < kClients; ++t) all = all && ok_after[t].load() >= 10;
  }
  const double recovery =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - restarted).count();
  stop.store(true);
  for (std::thread& th : clients) th.join();
  for (int t = 0; t < kClients; ++t) {
    std::printf("client %d: %d ok, %d failed, %d ok after the last restart\n", t, ok[t].load(),
                failed[t].load(), ok_after[t].load());
    EXPECT_GE(ok_after[t].load(), 10) << "client " << t << " never recovered";
  }
  std::printf("all clients answered again %.2f s after the last restart\n", recovery);
  EXPECT_TRUE(all);
  EXPECT_EQ(server.Kill(SIGTERM), 0);
}

}  // namespace
}  // namespace viab
