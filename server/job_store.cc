#include "server/job_store.h"

#include <sqlite3.h>

#include "absl/strings/str_cat.h"

namespace viab::server {
namespace {

// A prepared statement freed on every path.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql) {
    rc_ = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr);
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  bool ok() const { return rc_ == SQLITE_OK; }
  sqlite3_stmt* get() { return stmt_; }

 private:
  sqlite3_stmt* stmt_ = nullptr;
  int rc_;
};

// A file that is not a database, or one whose pages are damaged, is DATA_LOSS: the server
// moves it aside (server.cc). Anything else (a full disk, a read-only or locked file) is
// INTERNAL, and the file is left alone: moving a sound database aside would lose its jobs.
absl::StatusCode CodeOf(sqlite3* db) {
  const int rc = sqlite3_errcode(db);
  return rc == SQLITE_NOTADB || rc == SQLITE_CORRUPT ? absl::StatusCode::kDataLoss
                                                     : absl::StatusCode::kInternal;
}

absl::Status DbError(sqlite3* db, const std::string& what) {
  return absl::Status(CodeOf(db), absl::StrCat("job database: ", what, ": ", sqlite3_errmsg(db)));
}

constexpr char kSchema[] =
    "CREATE TABLE IF NOT EXISTS jobs ("
    "  id INTEGER PRIMARY KEY AUTOINCREMENT,"
    "  name TEXT NOT NULL,"
    "  state INTEGER NOT NULL,"
    "  spec_json TEXT NOT NULL,"
    "  progress BLOB,"  // a serialized viab.v1.JobProgress
    "  error TEXT NOT NULL DEFAULT '',"
    "  created REAL, started REAL, finished REAL,"
    "  restarts INTEGER NOT NULL DEFAULT 0,"
    "  checkpoint TEXT NOT NULL DEFAULT '')";

}  // namespace

absl::StatusOr<std::unique_ptr<JobStore>> JobStore::Open(const std::string& path) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db,
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK) {
    absl::Status s = absl::InternalError(
        absl::StrCat(path, ": cannot open job database: ", db ? sqlite3_errmsg(db) : "?"));
    sqlite3_close(db);
    return s;
  }
  sqlite3_busy_timeout(db, 5000);
  std::unique_ptr<JobStore> store(new JobStore(db));
  for (const char* sql : {"PRAGMA journal_mode=WAL", "PRAGMA synchronous=FULL", kSchema}) {
    if (absl::Status s = store->Exec(sql); !s.ok()) {
      return absl::Status(s.code(), absl::StrCat(path, ": ", s.message()));
    }
  }
  // A header that reads but damaged pages: found now (the table is small, this is quick),
  // not by the first update of a running job.
  if (absl::Status s = store->QuickCheck(); !s.ok()) {
    return absl::Status(s.code(), absl::StrCat(path, ": ", s.message()));
  }
  return store;
}

absl::Status JobStore::QuickCheck() {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, "PRAGMA quick_check");
  if (!st.ok()) return DbError(db_, "quick_check");
  std::string result;
  int rc;
  while ((rc = sqlite3_step(st.get())) == SQLITE_ROW) {
    const unsigned char* t = sqlite3_column_text(st.get(), 0);
    if (t) absl::StrAppend(&result, result.empty() ? "" : "; ", reinterpret_cast<const char*>(t));
  }
  if (rc != SQLITE_DONE) return DbError(db_, "quick_check");
  if (result != "ok") return absl::DataLossError(absl::StrCat("job database: damaged: ", result));
  return absl::OkStatus();
}

absl::Status JobStore::StartIdsAfter(int64_t id) {
  std::lock_guard<std::mutex> lock(mu_);
  // AUTOINCREMENT keeps the largest id handed out in sqlite_sequence; a new row gets the
  // larger of that + 1 and the largest id in the table + 1.
  Statement del(db_, "DELETE FROM sqlite_sequence WHERE name = 'jobs'");
  if (!del.ok() || sqlite3_step(del.get()) != SQLITE_DONE) return DbError(db_, "sequence");
  Statement st(db_, "INSERT INTO sqlite_sequence (name, seq) VALUES ('jobs', ?)");
  if (!st.ok()) return DbError(db_, "sequence");
  sqlite3_bind_int64(st.get(), 1, id);
  if (sqlite3_step(st.get()) != SQLITE_DONE) return DbError(db_, "sequence");
  return absl::OkStatus();
}

JobStore::~JobStore() { sqlite3_close(db_); }

absl::Status JobStore::Exec(const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    absl::Status s = absl::Status(CodeOf(db_), absl::StrCat("job database: ", err ? err : "?"));
    sqlite3_free(err);
    return s;
  }
  return absl::OkStatus();
}

absl::Status JobStore::Insert(JobRecord& r) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_,
               "INSERT INTO jobs (name, state, spec_json, progress, error, created, started, "
               "finished, restarts, checkpoint) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  if (!st.ok()) return DbError(db_, "insert");
  const std::string progress = r.job.progress().SerializeAsString();
  sqlite3_bind_text(st.get(), 1, r.job.name().c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int(st.get(), 2, r.job.state());
  sqlite3_bind_text(st.get(), 3, r.job.spec_json().c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_blob(st.get(), 4, progress.data(), static_cast<int>(progress.size()),
                    SQLITE_TRANSIENT);
  sqlite3_bind_text(st.get(), 5, r.job.error().c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_double(st.get(), 6, r.job.created());
  sqlite3_bind_double(st.get(), 7, r.job.started());
  sqlite3_bind_double(st.get(), 8, r.job.finished());
  sqlite3_bind_int(st.get(), 9, static_cast<int>(r.job.restarts()));
  sqlite3_bind_text(st.get(), 10, r.checkpoint_path.c_str(), -1, SQLITE_TRANSIENT);
  if (sqlite3_step(st.get()) != SQLITE_DONE) return DbError(db_, "insert");
  r.job.set_id(absl::StrCat(sqlite3_last_insert_rowid(db_)));
  return absl::OkStatus();
}

absl::Status JobStore::Update(const JobRecord& r) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_,
               "UPDATE jobs SET name = ?, state = ?, progress = ?, error = ?, started = ?, "
               "finished = ?, restarts = ?, checkpoint = ? WHERE id = ?");
  if (!st.ok()) return DbError(db_, "update");
  const std::string progress = r.job.progress().SerializeAsString();
  sqlite3_bind_text(st.get(), 1, r.job.name().c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int(st.get(), 2, r.job.state());
  sqlite3_bind_blob(st.get(), 3, progress.data(), static_cast<int>(progress.size()),
                    SQLITE_TRANSIENT);
  sqlite3_bind_text(st.get(), 4, r.job.error().c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_double(st.get(), 5, r.job.started());
  sqlite3_bind_double(st.get(), 6, r.job.finished());
  sqlite3_bind_int(st.get(), 7, static_cast<int>(r.job.restarts()));
  sqlite3_bind_text(st.get(), 8, r.checkpoint_path.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int64(st.get(), 9, std::stoll(r.job.id()));
  if (sqlite3_step(st.get()) != SQLITE_DONE) return DbError(db_, "update");
  return absl::OkStatus();
}

absl::Status JobStore::Delete(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, "DELETE FROM jobs WHERE id = ?");
  if (!st.ok()) return DbError(db_, "delete");
  sqlite3_bind_int64(st.get(), 1, std::stoll(id));
  if (sqlite3_step(st.get()) != SQLITE_DONE) return DbError(db_, "delete");
  return absl::OkStatus();
}

absl::StatusOr<std::vector<JobRecord>> JobStore::List() {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_,
               "SELECT id, name, state, spec_json, progress, error, created, started, finished, "
               "restarts, checkpoint FROM jobs ORDER BY id");
  if (!st.ok()) return DbError(db_, "select");
  std::vector<JobRecord> out;
  int rc;
  while ((rc = sqlite3_step(st.get())) == SQLITE_ROW) {
    JobRecord r;
    auto text = [&](int col) {
      const unsigned char* t = sqlite3_column_text(st.get(), col);
      return t ? std::string(reinterpret_cast<const char*>(t)) : std::string();
    };
    r.job.set_id(absl::StrCat(sqlite3_column_int64(st.get(), 0)));
    r.job.set_name(text(1));
    r.job.set_state(static_cast<v1::JobState>(sqlite3_column_int(st.get(), 2)));
    r.job.set_spec_json(text(3));
    const void* blob = sqlite3_column_blob(st.get(), 4);
    if (blob) {
      r.job.mutable_progress()->ParseFromArray(blob, sqlite3_column_bytes(st.get(), 4));
    }
    r.job.set_error(text(5));
    r.job.set_created(sqlite3_column_double(st.get(), 6));
    r.job.set_started(sqlite3_column_double(st.get(), 7));
    r.job.set_finished(sqlite3_column_double(st.get(), 8));
    r.job.set_restarts(static_cast<uint32_t>(sqlite3_column_int(st.get(), 9)));
    r.checkpoint_path = text(10);
    out.push_back(std::move(r));
  }
  if (rc != SQLITE_DONE) return DbError(db_, "select");
  return out;
}

}  // namespace viab::server
