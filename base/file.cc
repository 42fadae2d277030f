#include "base/file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>

#include "absl/strings/str_cat.h"

namespace viab::base {

namespace {

// The directory holding `path`, for the temporary file and the directory fsync.
std::string DirectoryOf(const std::string& path) {
  const size_t slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::string BaseNameOf(const std::string& path) {
  const size_t slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

absl::Status ErrnoError(int err, const std::string& path, absl::string_view what) {
  return absl::Status(absl::ErrnoToStatusCode(err),
                      absl::StrCat(path, ": ", what, " (", std::strerror(err), ")"));
}

// fsync of a file or directory by name: a file's data is flushed whichever descriptor asks, so
// the writer's own descriptor need not still be open.
int SyncByName(const std::string& path, bool directory) {
  const int fd = open(path.c_str(), (directory ? O_RDONLY | O_DIRECTORY : O_RDONLY) | O_CLOEXEC);
  if (fd < 0) return errno;
  const int rc = fsync(fd);
  const int err = errno;
  close(fd);
  return rc == 0 ? 0 : err;
}

}  // namespace

absl::StatusOr<std::string> ReadFile(const std::string& path) {
  const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return ErrnoError(errno, path, "cannot open");
  std::string out;
  char buffer[1 << 16];
  while (true) {
    const ssize_t n = read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      close(fd);
      return ErrnoError(err, path, "cannot read");
    }
    if (n == 0) break;
    out.append(buffer, static_cast<size_t>(n));
  }
  close(fd);
  return out;
}

absl::Status CommitFileAtomically(const std::string& temp_path, const std::string& final_path) {
  if (const int err = SyncByName(temp_path, false); err != 0) {
    unlink(temp_path.c_str());
    return ErrnoError(err, final_path, absl::StrCat("fsync of the temporary ", temp_path));
  }
  if (rename(temp_path.c_str(), final_path.c_str()) != 0) {
    const int err = errno;
    unlink(temp_path.c_str());
    return ErrnoError(err, final_path, absl::StrCat("renaming ", temp_path, " over it"));
  }
  // The rename lives in the directory: until the directory is on disk a crash may bring back
  // the old name (or no name at all).
  const std::string dir = DirectoryOf(final_path);
  if (const int err = SyncByName(dir, true); err != 0) {
    return ErrnoError(err, final_path, absl::StrCat("fsync of the directory ", dir));
  }
  return absl::OkStatus();
}

absl::Status WriteFileAtomically(const std::string& path, const std::string& contents) {
  // Hidden, and unique per process and call, so that concurrent writers of one target never
  // share a temporary and a directory listing does not show it as a real file. 0666 (less the
  // umask) gives the mode a plain open would.
  static std::atomic<uint64_t> counter{0};
  const std::string prefix = absl::StrCat(DirectoryOf(path), "/.", BaseNameOf(path), ".tmp.",
                                          static_cast<long>(getpid()), ".");
  std::string tmp;
  int fd = -1;
  for (int attempt = 0; fd < 0; ++attempt) {
    tmp = absl::StrCat(prefix, counter.fetch_add(1));
    fd = open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    // EEXIST: a temporary left by an earlier process with the same pid; take the next name.
    if (fd < 0 && (errno != EEXIST || attempt >= 100)) {
      return ErrnoError(errno, path, absl::StrCat("cannot create the temporary ", tmp));
    }
  }
  size_t done = 0;
  while (done < contents.size()) {
    const ssize_t n = write(fd, contents.data() + done, contents.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      // write returns 0 only for a zero-length request, so n <= 0 here means errno is set.
      const int err = errno;
      close(fd);
      unlink(tmp.c_str());
      return ErrnoError(err, path, absl::StrCat("writing the temporary ", tmp));
    }
    done += static_cast<size_t>(n);
  }
  // close reports deferred write errors on some file systems (NFS).
  if (close(fd) != 0) {
    const int err = errno;
    unlink(tmp.c_str());
    return ErrnoError(err, path, absl::StrCat("closing the temporary ", tmp));
  }
  return CommitFileAtomically(tmp, path);
}

}  // namespace viab::base
