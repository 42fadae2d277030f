// The kernel store: a directory of kernel files (STORE/NAME.h5) and, in memory, one
// immutable loaded kernel per file. Queries take a std::shared_ptr<const LoadedKernel>
// under a short mutex and then work without any lock, so a query never waits on a load, a
// solve or a delete: replacing or deleting a kernel swaps the handle, and calls already
// holding the old one finish on it (TensorFlow Serving's source / loader / manager split).
#ifndef VIAB_SERVER_KERNEL_STORE_H_
#define VIAB_SERVER_KERNEL_STORE_H_

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "solver/dynamics.h"
#include "solver/kernel.h"

namespace viab::server {

// A kernel with what every query needs next to it: the model rebuilt from the registry with
// the kernel's own parameters (the feedback must use the dynamics it was solved for).
// What a rescan compares to tell a changed file from a known one.
struct FileStamp {
  int64_t mtime_ns = 0;
  uint64_t bytes = 0;
  bool operator==(const FileStamp& o) const { return mtime_ns == o.mtime_ns && bytes == o.bytes; }
};

struct LoadedKernel {
  std::string name;  // store name: the file name without ".h5"
  std::string path;
  uint64_t file_bytes = 0;
  FileStamp stamp;
  float value_min = 0, value_max = 0;
  // When it was loaded (Unix seconds) and how long reading and verifying it took.
  double loaded_unix = 0, load_seconds = 0;
  Kernel kernel;
  std::unique_ptr<Dynamics> model;
};

// Store names double as file names: [A-Za-z0-9_.-], 1..128 characters, no leading dot (the
// dot files are the server's own: .jobs/, temporaries).
absl::Status ValidateKernelName(const std::string& name);

// The loader: reads and verifies a kernel file and builds its model.
absl::StatusOr<std::shared_ptr<const LoadedKernel>> LoadKernelFile(const std::string& name,
                                                                   const std::string& path,
                                                                   const ModelRegistry& registry);

class KernelStore {
 public:
  // `registry` builds each kernel's model; it must outlive the store.
  KernelStore(std::string dir, const ModelRegistry& registry)
      : dir_(std::move(dir)), registry_(registry) {}

  const std::string& dir() const { return dir_; }
  // `message` with the store's directory replaced by "STORE": what a client is told never
  // says where the server keeps its files.
  std::string Redact(absl::string_view message) const;
  // The models the store's kernels (and the server's solves) are built with.
  const ModelRegistry& registry() const { return registry_; }
  std::string PathOf(const std::string& name) const;

  // The source: loads every STORE/*.h5. A file that does not load is logged and skipped, so
  // one corrupt kernel does not take the others down. Returns the number loaded.
  absl::StatusOr<int> LoadAll() { return Rescan(); }

  // Brings the handles in line with the directory: loads files that are new or changed since
  // they were loaded (a kernel copied in, or written by viabsolve), drops handles whose file
  // is gone. A file that failed to load is retried only once it changes, so a corrupt file is
  // logged once. Returns the number of kernels (re)loaded.
  absl::StatusOr<int> Rescan();

  // NOT_FOUND naming the kernel when absent.
  absl::StatusOr<std::shared_ptr<const LoadedKernel>> Get(const std::string& name) const;
  std::vector<std::shared_ptr<const LoadedKernel>> List() const;

  // Writes the kernel atomically to STORE/NAME.h5, loads it and swaps it in: queryable at
  // once, and a reader of the file never sees half of it.
  absl::Status Put(const std::string& name, const Kernel& kernel);
  // Takes over a whole kernel file written elsewhere in the store's file system (a launched
  // solve's output in .jobs/): verifies it by loading it, renames it to STORE/NAME.h5 and
  // swaps it in, so the store never serves (or rescans) a half-written file. Returns the
  // loaded kernel. On error the file is left where it was.
  absl::StatusOr<std::shared_ptr<const LoadedKernel>> Adopt(const std::string& name,
                                                            const std::string& path);
  absl::Status Delete(const std::string& name);

  // Removes the temporaries (.NAME.h5.tmp.PID, in the store and in .jobs/) that a writer
  // killed mid-write left behind. They are never loaded anyway (dot files); this only
  // reclaims their space. Only the server holding the store's lock may call it: another
  // live writer's temporary would go too. Returns the number removed.
  int RemoveStaleTemporaries();

  // Files that failed to load since the start (a counter for the metrics).
  uint64_t load_failures() const { return load_failures_.load(); }

 private:
  void Swap(const std::string& name, std::shared_ptr<const LoadedKernel> k);

  const std::string dir_;
  const ModelRegistry& registry_;
  // Serialises rescans with Put and Delete (held across their file I/O, never by a query), so
  // a rescan cannot resurrect a kernel being deleted.
  std::mutex scan_mu_;
  std::map<std::string, FileStamp> failed_;  // guarded by scan_mu_
  mutable std::mutex mu_;  // guards kernels_ only; held for a map operation, never for I/O
  std::map<std::string, std::shared_ptr<const LoadedKernel>> kernels_;
  std::atomic<uint64_t> load_failures_{0};
};

}  // namespace viab::server

#endif  // VIAB_SERVER_KERNEL_STORE_H_
