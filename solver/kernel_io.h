// The kernel file: HDF5, laid out so that h5py and MATLAB's h5read open it directly
// (docs/kernel-format.md). Writes are atomic: a temporary file in the same directory,
// fsync, then rename, so a reader never sees half a kernel.
#ifndef VIAB_SOLVER_KERNEL_IO_H_
#define VIAB_SOLVER_KERNEL_IO_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "solver/kernel.h"

namespace viab {

inline constexpr char kKernelFormat[] = "viab.kernel";
// 2: a 512-byte HDF5 user block in front carries a CRC-32 of the whole HDF5 part, checked
// before libhdf5 parses anything (docs/kernel-format.md).
inline constexpr int kKernelFormatVersion = 2;
// A composite kernel's root (docs/kernel-format.md, "Composite kernels"): the whole game's
// items without a value, and /parts/<i>, each a version-2 kernel of its own. Single games
// stay version 2, so older readers read them unchanged and refuse a composite by version.
inline constexpr int kCompositeKernelFormatVersion = 3;

absl::Status WriteKernel(const Kernel& kernel, const std::string& path);

// Reads and verifies a kernel file: the whole-file CRC-32 first (so libhdf5 never parses a
// damaged file: it can crash on one), then format, version, shapes, and the CRC-32 of the
// values; any mismatch is an error naming the file and what is wrong.
absl::StatusOr<Kernel> ReadKernel(const std::string& path);

}  // namespace viab

#endif  // VIAB_SOLVER_KERNEL_IO_H_
