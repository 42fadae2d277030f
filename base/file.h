#ifndef VIAB_BASE_FILE_H_
#define VIAB_BASE_FILE_H_

// Whole-file reads and the one durable way to write a file. Every file that a reader must never
// see half-written (kernels, job specs, trajectories, downloads, the port file) goes through
// WriteFileAtomically or, when another library writes the bytes, CommitFileAtomically.

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace viab::base {

// The whole content of `path`, bytes as they are. A failure names the path and the OS reason
// ("/x/spec.json: cannot open (No such file or directory)"); its code follows errno
// (NotFound, PermissionDenied, ...).
absl::StatusOr<std::string> ReadFile(const std::string& path);

// Replaces `path` with `contents` so that, even across a crash or power loss, a reader finds
// either the old file or the whole new one: the bytes go to a temporary file in the same
// directory, which is then committed by CommitFileAtomically. On failure the temporary is
// removed, the old file (if any) is left as it was, and the status names `path` and the step
// that failed.
absl::Status WriteFileAtomically(const std::string& path, const std::string& contents);

// The commit step of WriteFileAtomically, for writers that must produce the temporary file
// themselves (HDF5, a streamed download): fsyncs `temp_path`, renames it over `final_path` and
// fsyncs `final_path`'s directory, so that the new name survives a crash. `temp_path` must be
// on the same file system as `final_path` (rename(2) is atomic only within one; the same
// directory is simplest). On a failure before the rename, `temp_path` is removed and
// `final_path` is untouched; if only the directory fsync fails, the rename has happened but is
// not known to be durable, and that is reported too. The status names `final_path` and the
// step that failed.
absl::Status CommitFileAtomically(const std::string& temp_path, const std::string& final_path);

}  // namespace viab::base

#endif  // VIAB_BASE_FILE_H_
