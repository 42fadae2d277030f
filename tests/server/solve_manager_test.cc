// The solve manager on its own (no gRPC): what a restart does with each job row it finds,
// so that no job is ever lost and none loops forever.
#include "server/solve_manager.h"

#include <fcntl.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "gtest/gtest.h"
#include "server/log.h"
#include "solver/models/examples.h"
#include "solver/problem.h"
#include "tests/server/server_process.h"
#include "tests/solver/test_specs.h"

namespace viab::server {
namespace {

std::string SpecJson() {
  return viab::testing::ReadFile(std::string(VIAB_SOURCE_DIR) + "/examples/double_integrator.json");
}

JobRecord Row(const std::string& name, v1::JobState state, uint32_t restarts) {
  JobRecord r;
  r.job.set_name(name);
  r.job.set_state(state);
  r.job.set_spec_json(SpecJson());
  r.job.set_restarts(restarts);
  return r;
}

v1::Job WaitFinal(SolveManager& m, const std::string& id) {
  for (int i = 0; i < 600; ++i) {
    absl::StatusOr<v1::Job> j = m.Get(id);
    if (j.ok() && IsFinal(j->state())) return *j;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return *m.Get(id);
}

TEST(SolveManager, RestartRequeuesRunningJobsAndGivesUpAfterTooManyCrashes) {
  const std::string dir = viab::testing::TempDir("manager");
  std::filesystem::create_directories(dir + "/.jobs");
  std::string fresh_id, crashed_id, done_id, garbage_id;
  {
    auto db = JobStore::Open(dir + "/.jobs/jobs.db");
    ASSERT_TRUE(db.ok()) << db.status();
    JobRecord fresh = Row("fresh", v1::RUNNING, 0);      // cut off once: resume
    JobRecord crashed = Row("crashed", v1::RUNNING, 3);  // the fourth crash: give up
    JobRecord done = Row("done", v1::SUCCEEDED, 0);
    JobRecord garbage = Row("garbage", v1::RUNNING, 1);  // its checkpoint is unreadable
    for (JobRecord* r : {&fresh, &crashed, &done, &garbage}) ASSERT_TRUE((*db)->Insert(*r).ok());
    fresh_id = fresh.job.id();
    crashed_id = crashed.job.id();
    done_id = done.job.id();
    garbage_id = garbage.job.id();
  }
  { std::ofstream(dir + "/.jobs/" + garbage_id + ".checkpoint.h5") << "torn"; }

  auto db = JobStore::Open(dir + "/.jobs/jobs.db");
  ASSERT_TRUE(db.ok());
  KernelStore kernels(dir, viab::testing::ExampleModels());
  SolveOptions options;
  options.threads = 1;
  SolveManager manager(&kernels, db->get(), options);
  ASSERT_TRUE(manager.Recover().ok());

  v1::Job crashed = *manager.Get(crashed_id);
  EXPECT_EQ(crashed.state(), v1::FAILED);
  EXPECT_NE(crashed.error().find("giving up"), std::string::npos) << crashed.error();
  EXPECT_EQ(manager.Get(done_id)->state(), v1::SUCCEEDED);
  EXPECT_EQ(manager.Get(fresh_id)->state(), v1::QUEUED);
  EXPECT_EQ(manager.Get(fresh_id)->restarts(), 1u);

  manager.Start();
  // Both re-queued jobs finish: one from scratch (no checkpoint), one from scratch because its
  // checkpoint does not read.
  for (const std::string& id : {fresh_id, garbage_id}) {
    v1::Job j = WaitFinal(manager, id);
    EXPECT_EQ(j.state(), v1::SUCCEEDED) << id << ": " << j.error();
  }
  EXPECT_TRUE(kernels.Get("fresh").ok());
  EXPECT_TRUE(kernels.Get("garbage").ok());
  EXPECT_FALSE(std::filesystem::exists(dir + "/.jobs/" + garbage_id + ".checkpoint.h5"));
  manager.Shutdown();

  // The rows say the same after all this.
  auto rows = (*db)->List();
  ASSERT_TRUE(rows.ok());
  ASSERT_EQ(rows->size(), 4u);
  for (const JobRecord& r : *rows) EXPECT_TRUE(IsFinal(r.job.state())) << r.job.id();
  std::filesystem::remove_all(dir);
}

// A job given up after too many restarts leaves a trace and no litter: one job_finished line
// (FAILED, with the reason and the restart count) and its checkpoint removed from .jobs/.
TEST(SolveManager, AJobGivenUpAfterTooManyRestartsIsLoggedAndItsCheckpointRemoved) {
  const std::string dir = viab::testing::TempDir("manager-giveup");
  std::filesystem::create_directories(dir + "/.jobs");
  std::string id;
  {
    auto db = JobStore::Open(dir + "/.jobs/jobs.db");
    ASSERT_TRUE(db.ok()) << db.status();
    JobRecord crashed = Row("crashed", v1::RUNNING, 3);
    crashed.checkpoint_path = dir + "/.jobs/1.checkpoint.h5";
    ASSERT_TRUE((*db)->Insert(crashed).ok());
    id = crashed.job.id();
  }
  const std::string checkpoint = dir + "/.jobs/" + id + ".checkpoint.h5";
  { std::ofstream(checkpoint) << "the last checkpoint of a job that crashed the server"; }

  const std::string log_path = dir + "/log";
  const int log_fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ASSERT_GE(log_fd, 0);
  SetLogFd(log_fd);
  auto db = JobStore::Open(dir + "/.jobs/jobs.db");
  ASSERT_TRUE(db.ok());
  KernelStore kernels(dir, viab::testing::ExampleModels());
  SolveManager manager(&kernels, db->get(), SolveOptions());
  ASSERT_TRUE(manager.Recover().ok());
  SetLogFd(2);
  close(log_fd);

  v1::Job j = *manager.Get(id);
  EXPECT_EQ(j.state(), v1::FAILED);
  EXPECT_FALSE(std::filesystem::exists(checkpoint)) << "the checkpoint stays on disk for good";
  const std::string log = viab::testing::ReadFile(log_path);
  EXPECT_NE(log.find("level=error event=job_finished"), std::string::npos) << log;
  EXPECT_NE(log.find("job=" + id), std::string::npos) << log;
  EXPECT_NE(log.find("state=FAILED"), std::string::npos) << log;
  EXPECT_NE(log.find("restarts=4"), std::string::npos) << log;
  EXPECT_NE(log.find("giving up"), std::string::npos) << log;
  // The row no longer points at the removed file.
  auto rows = (*db)->List();
  ASSERT_TRUE(rows.ok());
  ASSERT_EQ(rows->size(), 1u);
  EXPECT_EQ((*rows)[0].job.state(), v1::FAILED);
  EXPECT_TRUE((*rows)[0].checkpoint_path.empty()) << (*rows)[0].checkpoint_path;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace viab::server
