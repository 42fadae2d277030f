#include "server/kernel_store.h"

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "base/echo.h"
#include "base/file.h"
#include "base/status_macros.h"
#include "server/log.h"
#include "solver/composite.h"
#include "solver/kernel_io.h"

namespace viab::server {

namespace fs = std::filesystem;

namespace {

FileStamp StampOf(const fs::path& p) {
  std::error_code ec;
  FileStamp s;
  s.bytes = fs::file_size(p, ec);
  const auto t = fs::last_write_time(p, ec);
  s.mtime_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
  return s;
}

}  // namespace

std::string KernelStore::Redact(absl::string_view message) const {
  std::error_code ec;
  const std::string absolute = fs::absolute(dir_, ec).lexically_normal().string();
  std::string out(message);
  for (const std::string& d : {absolute, dir_}) {
    if (!d.empty() && d != "STORE") out = absl::StrReplaceAll(out, {{d, "STORE"}});
  }
  return out;
}

absl::Status ValidateKernelName(const std::string& name) {
  if (name.empty()) return absl::InvalidArgumentError("name: required");
  if (name.size() > 128) return absl::InvalidArgumentError("name: longer than 128 characters");
  if (name[0] == '.') return absl::InvalidArgumentError("name: must not start with '.'");
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.';
    if (!ok) {
      return absl::InvalidArgumentError(absl::StrCat(
          "name '", base::Echo(name), "': only letters, digits, '_', '-' and '.' are allowed"));
    }
  }
  return absl::OkStatus();
}

namespace {

absl::StatusOr<std::shared_ptr<LoadedKernel>> LoadMutable(const std::string& name,
                                                          const std::string& path,
                                                          const ModelRegistry& registry) {
  ASSIGN_OR_RETURN(Kernel kernel, ReadKernel(path));
  if (absl::Status s = AttachPartModels(kernel, registry); !s.ok()) {
    return absl::Status(s.code(), absl::StrCat(path, ": ", s.message()));
  }
  auto loaded = std::make_shared<LoadedKernel>();
  loaded->name = name;
  loaded->path = path;
  std::error_code ec;
  loaded->file_bytes = fs::file_size(path, ec);
  if (ec) loaded->file_bytes = 0;
  loaded->stamp = StampOf(path);
  absl::StatusOr<std::unique_ptr<Dynamics>> model =
      registry.Create(kernel.model, kernel.parameters);
  if (!model.ok()) {
    return absl::Status(model.status().code(),
                        absl::StrCat(path, ": model: ", model.status().message()));
  }
  if (static_cast<int>((*model)->states().size()) != kernel.grid.dims()) {
    return absl::DataLossError(absl::StrCat(path, ": model ", kernel.model, " has ",
                                            (*model)->states().size(), " states, the grid ",
                                            kernel.grid.dims()));
  }
  loaded->model = *std::move(model);
  ValueRange(kernel, &loaded->value_min, &loaded->value_max);
  loaded->kernel = std::move(kernel);
  return loaded;
}

}  // namespace

absl::StatusOr<std::shared_ptr<const LoadedKernel>> LoadKernelFile(const std::string& name,
                                                                   const std::string& path,
                                                                   const ModelRegistry& registry) {
  const auto start = std::chrono::steady_clock::now();
  ASSIGN_OR_RETURN(std::shared_ptr<LoadedKernel> k, LoadMutable(name, path, registry));
  k->load_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  k->loaded_unix =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  return std::shared_ptr<const LoadedKernel>(std::move(k));
}

std::string KernelStore::PathOf(const std::string& name) const {
  return (fs::path(dir_) / (name + ".h5")).string();
}

absl::StatusOr<int> KernelStore::Rescan() {
  std::lock_guard<std::mutex> scan_lock(scan_mu_);
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) return absl::InternalError(absl::StrCat("--store ", dir_, ": ", ec.message()));
  std::vector<fs::path> files;
  for (const fs::directory_entry& e : fs::directory_iterator(dir_, ec)) {
    const fs::path& p = e.path();
    // Dot files are the server's own (.jobs/) and WriteKernel's temporaries.
    if (e.is_regular_file() && p.extension() == ".h5" && p.filename().string()[0] != '.') {
      files.push_back(p);
    }
  }
  if (ec) return absl::InternalError(absl::StrCat("--store ", dir_, ": ", ec.message()));
  std::sort(files.begin(), files.end());
  std::map<std::string, std::shared_ptr<const LoadedKernel>> current;
  {
    std::lock_guard<std::mutex> lock(mu_);
    current = kernels_;
  }
  int loaded = 0;
  std::map<std::string, bool> present;
  for (const fs::path& p : files) {
    const std::string name = p.stem().string();
    present[name] = true;
    const FileStamp stamp = StampOf(p);
    auto known = current.find(name);
    if (known != current.end() && known->second->stamp == stamp) continue;
    auto failed = failed_.find(name);
    if (failed != failed_.end() && failed->second == stamp) continue;
    if (!ValidateKernelName(name).ok()) {
      LogWarn("kernel_skipped", absl::StrCat("skipping ", p.string(), ": not a valid kernel name"),
              {{"path", p.string()}, {"reason", "not a valid kernel name"}});
      load_failures_.fetch_add(1);
      failed_[name] = stamp;
      continue;
    }
    absl::StatusOr<std::shared_ptr<const LoadedKernel>> k =
        LoadKernelFile(name, p.string(), registry_);
    if (!k.ok()) {
      // The file stays where it is (an operator may want to look at it); it is not served and
      // is retried only when it changes.
      LogWarn("kernel_skipped", absl::StrCat("skipping ", p.string(), ": ", k.status().message()),
              {{"path", p.string()},
               {"code", absl::StatusCodeToString(k.status().code())},
               {"reason", k.status().message()}});
      load_failures_.fetch_add(1);
      failed_[name] = stamp;
      continue;
    }
    failed_.erase(name);
    if (known != current.end()) {
      LogInfo("kernel_reloaded", absl::StrCat("reloaded ", p.string()),
              {{"path", p.string()}, {"kernel", name}});
    } else {
      LogInfo("kernel_loaded", absl::StrCat("loaded ", p.string()),
              {{"path", p.string()},
               {"kernel", name},
               {"nodes", static_cast<int64_t>((*k)->kernel.grid.size())},
               {"bytes", (*k)->file_bytes}});
    }
    Swap(name, *std::move(k));
    ++loaded;
  }
  for (const auto& [name, k] : current) {
    if (present.count(name)) continue;
    LogInfo("kernel_unloaded", absl::StrCat(k->path, " is gone from the store; unloaded"),
            {{"path", k->path}, {"kernel", name}});
    std::shared_ptr<const LoadedKernel> old;
    std::lock_guard<std::mutex> lock(mu_);
    auto it = kernels_.find(name);
    if (it != kernels_.end() && it->second == k) {
      old = std::move(it->second);
      kernels_.erase(it);
    }
  }
  for (auto it = failed_.begin(); it != failed_.end();) {
    it = present.count(it->first) ? std::next(it) : failed_.erase(it);
  }
  return loaded;
}

absl::StatusOr<std::shared_ptr<const LoadedKernel>> KernelStore::Get(
    const std::string& name) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = kernels_.find(name);
  if (it == kernels_.end())
    return absl::NotFoundError(absl::StrCat("kernel '", base::Echo(name), "': not found"));
  return it->second;
}

std::vector<std::shared_ptr<const LoadedKernel>> KernelStore::List() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<std::shared_ptr<const LoadedKernel>> out;
  out.reserve(kernels_.size());
  for (const auto& [name, k] : kernels_) out.push_back(k);
  return out;
}

void KernelStore::Swap(const std::string& name, std::shared_ptr<const LoadedKernel> k) {
  std::shared_ptr<const LoadedKernel> old;  // released after the lock: its free can be slow
  {
    std::lock_guard<std::mutex> lock(mu_);
    std::shared_ptr<const LoadedKernel>& slot = kernels_[name];
    old = std::move(slot);
    slot = std::move(k);
  }
}

absl::Status KernelStore::Put(const std::string& name, const Kernel& kernel) {
  RETURN_IF_ERROR(ValidateKernelName(name));
  std::lock_guard<std::mutex> scan_lock(scan_mu_);
  const std::string path = PathOf(name);
  RETURN_IF_ERROR(WriteKernel(kernel, path));
  // Loading back what was written verifies the file and builds the handle the same way a
  // restart would.
  ASSIGN_OR_RETURN(std::shared_ptr<const LoadedKernel> k, LoadKernelFile(name, path, registry_));
  LogInfo("kernel_stored", absl::StrCat("stored ", path),
          {{"path", path},
           {"kernel", name},
           {"nodes", static_cast<int64_t>(k->kernel.grid.size())},
           {"bytes", k->file_bytes}});
  Swap(name, std::move(k));
  return absl::OkStatus();
}

absl::StatusOr<std::shared_ptr<const LoadedKernel>> KernelStore::Adopt(const std::string& name,
                                                                       const std::string& path) {
  RETURN_IF_ERROR(ValidateKernelName(name));
  std::lock_guard<std::mutex> scan_lock(scan_mu_);
  // Loaded before the rename: a file that does not read never replaces a served kernel.
  ASSIGN_OR_RETURN(std::shared_ptr<LoadedKernel> k, LoadMutable(name, path, registry_));
  const std::string target = PathOf(name);
  // The same durable commit as WriteKernel's (the file is in .jobs/, on the store's file
  // system): synced, renamed over the target, and the directory synced.
  RETURN_IF_ERROR(base::CommitFileAtomically(path, target));
  k->path = target;
  k->stamp = StampOf(target);
  LogInfo("kernel_stored", absl::StrCat("stored ", target, " (from ", path, ")"),
          {{"path", target},
           {"kernel", name},
           {"nodes", static_cast<int64_t>(k->kernel.grid.size())},
           {"bytes", k->file_bytes}});
  std::shared_ptr<const LoadedKernel> loaded = std::move(k);
  Swap(name, loaded);
  return loaded;
}

absl::Status KernelStore::Delete(const std::string& name) {
  std::lock_guard<std::mutex> scan_lock(scan_mu_);
  std::shared_ptr<const LoadedKernel> old;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = kernels_.find(name);
    if (it == kernels_.end()) {
      return absl::NotFoundError(absl::StrCat("kernel '", base::Echo(name), "': not found"));
    }
    old = std::move(it->second);
    kernels_.erase(it);
  }
  std::error_code ec;
  fs::remove(old->path, ec);
  if (ec) return absl::InternalError(absl::StrCat(old->path, ": ", ec.message()));
  return absl::OkStatus();
}

int KernelStore::RemoveStaleTemporaries() {
  std::lock_guard<std::mutex> scan_lock(scan_mu_);
  int removed = 0;
  for (const fs::path& d : {fs::path(dir_), fs::path(dir_) / ".jobs"}) {
    std::error_code ec;
    for (const fs::directory_entry& e : fs::directory_iterator(d, ec)) {
      const std::string f = e.path().filename().string();
      // WriteKernel's temporaries: "." + target file name + ".tmp." + pid.
      if (f.size() < 2 || f[0] != '.' || f.find(".h5.tmp.") == std::string::npos) continue;
      std::error_code rm;
      if (fs::remove(e.path(), rm)) {
        LogWarn("temporary_removed",
                absl::StrCat("removed ", e.path().string(), " (left by a writer that died)"),
                {{"path", e.path().string()}});
        ++removed;
      }
    }
  }
  return removed;
}

}  // namespace viab::server
