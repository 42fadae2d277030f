// The server's pieces on their own, against real files: the kernel store (source, loader and
// handles), the job store (a real SQLite file), the metrics exposition and its HTTP listener
// (prometheus-cpp's, on a real socket on loopback), what --listen counts as loopback.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "gtest/gtest.h"
#include "server/job_store.h"
#include "server/kernel_store.h"
#include "server/metrics.h"
#include "server/server.h"
#include "solver/kernel_io.h"
#include "solver/models/examples.h"
#include "solver/problem.h"
#include "solver/solver.h"
#include "tests/server/server_process.h"
#include "tests/solver/test_specs.h"

namespace viab::server {
namespace {

namespace fs = std::filesystem;

Kernel SolveDoubleIntegrator(int nodes) {
  absl::StatusOr<v1::ProblemSpec> spec = ParseSpecJson(
      viab::testing::ReadFile(std::string(VIAB_SOURCE_DIR) + "/examples/double_integrator.json"));
  EXPECT_TRUE(spec.ok()) << spec.status();
  if (!spec.ok()) return Kernel();
  for (v1::Axis& a : *spec->mutable_axes()) a.set_nodes(nodes);
  absl::StatusOr<Problem> problem = BuildProblem(*spec, viab::testing::ExampleModels());
  EXPECT_TRUE(problem.ok()) << problem.status();
  if (!problem.ok()) return Kernel();
  absl::StatusOr<Kernel> kernel = Solve(*problem);
  EXPECT_TRUE(kernel.ok()) << kernel.status();
  return kernel.ok() ? *std::move(kernel) : Kernel();
}

TEST(KernelStoreTest, NamesThatAreNotFileNamesAreRefused) {
  for (const char* good : {"di", "reduced_aircraft_demo", "a.b-c_1"}) {
    EXPECT_TRUE(ValidateKernelName(good).ok()) << good;
  }
  for (const std::string& bad : {std::string(""), std::string(".hidden"), std::string("a/b"),
                                 std::string("a b"), std::string(129, 'x'), std::string("..")}) {
    EXPECT_EQ(ValidateKernelName(bad).code(), absl::StatusCode::kInvalidArgument) << bad;
  }
}

TEST(KernelStoreTest, PutGetListDeleteAndHandlesOutliveTheFile) {
  const std::string dir = viab::testing::TempDir("store-put");
  KernelStore store(dir, viab::testing::ExampleModels());
  const Kernel k = SolveDoubleIntegrator(41);
  ASSERT_TRUE(store.Put("di", k).ok());
  EXPECT_TRUE(fs::exists(store.PathOf("di")));
  absl::StatusOr<std::shared_ptr<const LoadedKernel>> got = store.Get("di");
  ASSERT_TRUE(got.ok()) << got.status();
  EXPECT_EQ((*got)->kernel.values, k.values);
  ASSERT_NE((*got)->model, nullptr);  // the loader rebuilt the model
  EXPECT_EQ((*got)->model->states().size(), 2u);
  EXPECT_EQ(store.List().size(), 1u);

  // A handle held by a query survives the delete; the store no longer has the kernel.
  const std::shared_ptr<const LoadedKernel> held = *got;
  ASSERT_TRUE(store.Delete("di").ok());
  EXPECT_FALSE(fs::exists(store.PathOf("di")));
  absl::StatusOr<std::shared_ptr<const LoadedKernel>> gone = store.Get("di");
  EXPECT_EQ(gone.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(gone.status().message().find("di"), std::string::npos) << gone.status();
  EXPECT_EQ(held->kernel.values, k.values);
  EXPECT_EQ(store.Delete("di").code(), absl::StatusCode::kNotFound);
  fs::remove_all(dir);
}

TEST(KernelStoreTest, RescanFollowsTheDirectoryAndLogsACorruptFileOnce) {
  const std::string dir = viab::testing::TempDir("store-rescan");
  KernelStore store(dir, viab::testing::ExampleModels());
  absl::StatusOr<int> n = store.LoadAll();
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(*n, 0);

  // A kernel written into the directory by someone else (viabsolve) appears on a rescan.
  const Kernel small = SolveDoubleIntegrator(21);
  ASSERT_TRUE(WriteKernel(small, dir + "/copied.h5").ok());
  n = store.Rescan();
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(*n, 1);
  ASSERT_TRUE(store.Get("copied").ok());
  EXPECT_EQ((*store.Get("copied"))->kernel.grid.axis(0).nodes, 21);
  // Nothing changed: nothing reloaded.
  EXPECT_EQ(*store.Rescan(), 0);
  // Replaced by a different kernel: reloaded.
  const Kernel bigger = SolveDoubleIntegrator(31);
  ASSERT_TRUE(WriteKernel(bigger, dir + "/copied.h5").ok());
  EXPECT_EQ(*store.Rescan(), 1);
  EXPECT_EQ((*store.Get("copied"))->kernel.grid.axis(0).nodes, 31);

  // A corrupt file is skipped and counted once, not at every rescan; the good one is served.
  { std::ofstream(dir + "/corrupt.h5") << "not a kernel"; }
  EXPECT_EQ(*store.Rescan(), 0);
  EXPECT_EQ(store.load_failures(), 1u);
  EXPECT_EQ(*store.Rescan(), 0);
  EXPECT_EQ(store.load_failures(), 1u);
  EXPECT_EQ(store.Get("corrupt").status().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(store.Get("copied").ok());

  // The file gone: the handle goes too.
  fs::remove(dir + "/copied.h5");
  ASSERT_TRUE(store.Rescan().ok());
  EXPECT_EQ(store.Get("copied").status().code(), absl::StatusCode::kNotFound);
  fs::remove_all(dir);
}

TEST(KernelStoreTest, AdoptMovesAVerifiedFileAndLeavesABadOneWhereItWas) {
  const std::string dir = viab::testing::TempDir("store-adopt");
  fs::create_directories(dir + "/.jobs");
  KernelStore store(dir, viab::testing::ExampleModels());
  ASSERT_TRUE(WriteKernel(SolveDoubleIntegrator(21), dir + "/.jobs/7.out.h5").ok());
  absl::StatusOr<std::shared_ptr<const LoadedKernel>> adopted =
      store.Adopt("job7", dir + "/.jobs/7.out.h5");
  ASSERT_TRUE(adopted.ok()) << adopted.status();
  EXPECT_FALSE(fs::exists(dir + "/.jobs/7.out.h5"));
  EXPECT_TRUE(fs::exists(store.PathOf("job7")));
  EXPECT_TRUE(store.Get("job7").ok());

  { std::ofstream(dir + "/.jobs/8.out.h5") << "torn"; }
  EXPECT_FALSE(store.Adopt("job8", dir + "/.jobs/8.out.h5").ok());
  EXPECT_TRUE(fs::exists(dir + "/.jobs/8.out.h5"));
  EXPECT_FALSE(fs::exists(store.PathOf("job8")));
  fs::remove_all(dir);
}

TEST(KernelStoreTest, StaleTemporariesAreRemovedAndNothingElse) {
  const std::string dir = viab::testing::TempDir("store-temps");
  fs::create_directories(dir + "/.jobs");
  KernelStore store(dir, viab::testing::ExampleModels());
  ASSERT_TRUE(store.Put("keep", SolveDoubleIntegrator(21)).ok());
  for (const std::string& t : {dir + "/.keep.h5.tmp.12345", dir + "/.jobs/.x.h5.tmp.999"}) {
    std::ofstream(t) << "half a kernel";
  }
  { std::ofstream(dir + "/notes.txt") << "a user's file"; }
  EXPECT_EQ(store.RemoveStaleTemporaries(), 2);
  EXPECT_FALSE(fs::exists(dir + "/.keep.h5.tmp.12345"));
  EXPECT_FALSE(fs::exists(dir + "/.jobs/.x.h5.tmp.999"));
  EXPECT_TRUE(fs::exists(dir + "/notes.txt"));
  EXPECT_TRUE(fs::exists(store.PathOf("keep")));
  fs::remove_all(dir);
}

TEST(JobStoreTest, RowsSurviveReopeningTheDatabase) {
  const std::string dir = viab::testing::TempDir("jobs-db");
  const std::string path = dir + "/jobs.db";
  std::string first_id, second_id;
  {
    absl::StatusOr<std::unique_ptr<JobStore>> db = JobStore::Open(path);
    ASSERT_TRUE(db.ok()) << db.status();
    JobRecord a, b;
    a.job.set_name("a");
    a.job.set_state(v1::QUEUED);
    b.job.set_name("b");
    b.job.set_state(v1::RUNNING);
    b.job.mutable_progress()->set_iteration(17);
    ASSERT_TRUE((*db)->Insert(a).ok());
    ASSERT_TRUE((*db)->Insert(b).ok());
    EXPECT_FALSE(a.job.id().empty());
    EXPECT_NE(a.job.id(), b.job.id());  // ids are assigned, and distinct
    first_id = a.job.id();
    second_id = b.job.id();
    a.job.set_state(v1::SUCCEEDED);
    a.checkpoint_path = "/somewhere/ckpt.h5";
    ASSERT_TRUE((*db)->Update(a).ok());
  }
  absl::StatusOr<std::unique_ptr<JobStore>> db = JobStore::Open(path);
  ASSERT_TRUE(db.ok()) << db.status();
  absl::StatusOr<std::vector<JobRecord>> rows = (*db)->List();
  ASSERT_TRUE(rows.ok()) << rows.status();
  ASSERT_EQ(rows->size(), 2u);
  for (const JobRecord& r : *rows) {
    if (r.job.id() == first_id) {
      EXPECT_EQ(r.job.name(), "a");
      EXPECT_EQ(r.job.state(), v1::SUCCEEDED);
      EXPECT_EQ(r.checkpoint_path, "/somewhere/ckpt.h5");
    } else {
      EXPECT_EQ(r.job.id(), second_id);
      EXPECT_EQ(r.job.state(), v1::RUNNING);
      EXPECT_EQ(r.job.progress().iteration(), 17u);
    }
  }
  fs::remove_all(dir);
}

TEST(JobStoreTest, ANonDatabaseFileIsAnErrorNotACrash) {
  const std::string dir = viab::testing::TempDir("jobs-bad");
  { std::ofstream(dir + "/jobs.db") << std::string(4096, 'x'); }
  absl::StatusOr<std::unique_ptr<JobStore>> db = JobStore::Open(dir + "/jobs.db");
  // DATA_LOSS, which the server answers by moving the file aside (any other code would
  // refuse the start instead).
  ASSERT_FALSE(db.ok());
  EXPECT_EQ(db.status().code(), absl::StatusCode::kDataLoss) << db.status();
  EXPECT_NE(db.status().message().find("not a database"), std::string::npos) << db.status();
  fs::remove_all(dir);
}

TEST(MetricsTest, RenderIsThePrometheusTextFormat) {
  Metrics m;
  m.RecordCall("viab.v1.KernelService", "Value", 0, 0.0002);
  m.RecordCall("viab.v1.KernelService", "Value", 0, 0.003);
  m.RecordCall("viab.v1.KernelService", "Value", 3, 0.00001);
  m.RecordCall("viab.v1.SolveService", "ListJobs", 0, 0.5);   // counted, not timed
  m.RecordCall("viab.v1.SolveService", "ListJobs", 99, 0.5);  // no such code: UNKNOWN
  int reads = 0;
  m.AddGauge({"viabd_kernels", Metrics::Type::kGauge, "kernels in memory", [&reads] {
                ++reads;
                return std::vector<Metrics::Sample>{{{}, static_cast<double>(reads)}};
              }});
  m.AddGauge({"viabd_jobs", Metrics::Type::kGauge, "jobs by state", [] {
                return std::vector<Metrics::Sample>{{{{"state", "RUNNING"}}, 1},
                                                    {{{"state", "QUEUED"}}, 4}};
              }});
  m.AddGauge({"viabd_things_total", Metrics::Type::kCounter, "things counted", [] {
                return std::vector<Metrics::Sample>{{{}, 7}};
              }});
  const std::string text = m.Render();
  auto has = [&](const std::string& s) { return text.find(s) != std::string::npos; };
  EXPECT_TRUE(has("# HELP viabd_kernels kernels in memory\n# TYPE viabd_kernels gauge")) << text;
  EXPECT_TRUE(has("viabd_kernels 1\n")) << text;
  EXPECT_TRUE(has("viabd_jobs{state=\"QUEUED\"} 4")) << text;
  EXPECT_TRUE(has("# TYPE viabd_things_total counter\nviabd_things_total 7")) << text;
  EXPECT_TRUE(has("# TYPE viabd_resident_memory_bytes gauge")) << text;
  // Calls by service, method and code name; the latency histogram only for the timed
  // queries, its buckets cumulative and ending in +Inf = count.
  EXPECT_TRUE(
      has("# HELP viabd_grpc_requests_total gRPC calls handled, by service, method and "
          "status code.\n# TYPE viabd_grpc_requests_total counter"))
      << text;
  EXPECT_TRUE(
      has("viabd_grpc_requests_total{code=\"OK\",method=\"Value\",service=\"viab.v1."
          "KernelService\"} 2"))
      << text;
  EXPECT_TRUE(
      has("{code=\"INVALID_ARGUMENT\",method=\"Value\",service=\"viab.v1.KernelService\"} 1"))
      << text;
  EXPECT_TRUE(has("{code=\"UNKNOWN\",method=\"ListJobs\",service=\"viab.v1.SolveService\"} 1"))
      << text;
  EXPECT_TRUE(has("# TYPE viabd_grpc_request_duration_seconds histogram")) << text;
  EXPECT_FALSE(has("viabd_grpc_request_duration_seconds_count{method=\"ListJobs\"")) << text;
  const std::string value = "method=\"Value\",service=\"viab.v1.KernelService\"";
  EXPECT_TRUE(has("_bucket{" + value + ",le=\"+Inf\"} 3")) << text;
  EXPECT_TRUE(has("_bucket{" + value + ",le=\"5e-05\"} 1")) << text;
  EXPECT_TRUE(has("_bucket{" + value + ",le=\"0.00025\"} 2")) << text;
  EXPECT_TRUE(has("_bucket{" + value + ",le=\"0.005\"} 3")) << text;
  EXPECT_TRUE(has("_count{" + value + "} 3")) << text;
  // Every line is a comment or "name{labels} value".
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] == '#') continue;
    EXPECT_NE(line.rfind(' '), std::string::npos) << line;
  }
  // Scrape-time gauges are read at every render.
  EXPECT_NE(m.Render().find("viabd_kernels 2\n"), std::string::npos);
}

TEST(MetricsTest, TheHttpListenerServesMetricsOnLoopback) {
  Metrics m;
  m.AddGauge({"viabd_up", Metrics::Type::kGauge, "1 while serving", [] {
                return std::vector<Metrics::Sample>{{{}, 1}};
              }});
  absl::StatusOr<std::unique_ptr<MetricsHttpServer>> http =
      MetricsHttpServer::Start("127.0.0.1:0", &m);
  ASSERT_TRUE(http.ok()) << http.status();
  auto get = [&](const std::string& path) {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>((*http)->port()));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    std::string reply;
    if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0) {
      const std::string request =
          "GET " + path + " HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n";
      if (write(fd, request.data(), request.size()) == static_cast<ssize_t>(request.size())) {
        char buf[4096];
        ssize_t got;
        while ((got = read(fd, buf, sizeof(buf))) > 0) reply.append(buf, static_cast<size_t>(got));
      }
    }
    close(fd);
    return reply;
  };
  const std::string metrics = get("/metrics");
  EXPECT_EQ(metrics.rfind("HTTP/1.1 200 OK\r\n", 0), 0u) << metrics;
  EXPECT_NE(metrics.find("Content-Type: text/plain"), std::string::npos) << metrics;
  EXPECT_NE(metrics.find("viabd_up 1"), std::string::npos) << metrics;
  EXPECT_NE(get("/nope").find("404"), std::string::npos);
  // A port in use is an error naming it.
  absl::StatusOr<std::unique_ptr<MetricsHttpServer>> again =
      MetricsHttpServer::Start("127.0.0.1:" + std::to_string((*http)->port()), &m);
  EXPECT_FALSE(again.ok());
  EXPECT_FALSE(MetricsHttpServer::Start("not-an-address:x", &m).ok());
}

// What --listen counts as loopback (no token needed) and as the network (a token, or
// --allow-unauthenticated).
TEST(ListenTest, LoopbackAddressesAreToldFromTheNetwork) {
  for (const char* local : {"127.0.0.1:50051", "127.1.2.3:0", "localhost:9", "LOCALHOST:9",
                            "[::1]:50051", "[::ffff:127.0.0.1]:1", "unix:/run/viabd.sock"}) {
    EXPECT_TRUE(IsLoopbackListen(local)) << local;
  }
  for (const char* network : {"0.0.0.0:50051", "[::]:50051", ":50051", "10.1.2.3:50051",
                              "viabd.example.org:50051", "[::ffff:10.0.0.1]:1", "[::1"}) {
    EXPECT_FALSE(IsLoopbackListen(network)) << network;
  }
}

}  // namespace
}  // namespace viab::server
