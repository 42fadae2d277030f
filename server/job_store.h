// Persistent job records: an embedded SQLite database (STORE/.jobs/jobs.db) in WAL mode
// with synchronous=FULL, so a row written before a crash (kill -9, power) is there after it.
// The solve manager keeps the live progress in memory and writes a row on every state
// change and checkpoint; the database is what a restart trusts.
#ifndef VIAB_SERVER_JOB_STORE_H_
#define VIAB_SERVER_JOB_STORE_H_

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "viab/v1/solve_service.pb.h"

struct sqlite3;

namespace viab::server {

struct JobRecord {
  v1::Job job;                  // id, name, state, progress, error, spec, timestamps, restarts
  std::string checkpoint_path;  // empty: no checkpoint yet
};

class JobStore {
 public:
  // DATA_LOSS when the file is not a database or fails SQLite's quick_check (the caller may
  // move it aside); INTERNAL for any other failure.
  static absl::StatusOr<std::unique_ptr<JobStore>> Open(const std::string& path);
  ~JobStore();

  // Assigns job.id (the row id) and stores the row.
  absl::Status Insert(JobRecord& record);
  absl::Status Update(const JobRecord& record);
  // Removes the row of job `id` (a decimal row id); no row is not an error.
  absl::Status Delete(const std::string& id);
  absl::StatusOr<std::vector<JobRecord>> List();
  // The next inserted row gets an id above `id` (an empty table started after a lost one
  // must not reuse the ids of the job files still in STORE/.jobs/).
  absl::Status StartIdsAfter(int64_t id);

 private:
  explicit JobStore(sqlite3* db) : db_(db) {}
  absl::Status Exec(const char* sql);
  absl::Status QuickCheck();

  std::mutex mu_;  // one connection, used by several threads
  sqlite3* db_;
};

}  // namespace viab::server

#endif  // VIAB_SERVER_JOB_STORE_H_
