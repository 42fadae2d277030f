// Progress of a long solve on the terminal: a redrawn bar on a TTY, plain lines (at most
// one every few seconds) otherwise, so logs stay readable.
#ifndef VIAB_APPS_VIABSOLVE_PROGRESS_BAR_H_
#define VIAB_APPS_VIABSOLVE_PROGRESS_BAR_H_

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

#include "solver/solver.h"

namespace viab {

std::string FormatDuration(double seconds);

class ProgressBar {
 public:
  explicit ProgressBar(std::FILE* out, bool quiet = false);
  void Update(const Progress& p);
  // Ends the bar's line.
  void Finish();

 private:
  std::FILE* out_;
  bool tty_;
  bool quiet_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point last_;
};

// Progress for a program rather than a person (--progress-format lines; viabd's mpirun
// launcher reads it): one line per report, key=value pairs, flushed at once because the
// reader is a pipe, at most every quarter second so a fast solve does not flood it.
//   progress iteration=N max_iterations=N residual=X tolerance=X kernel_fraction=X
//            kernel_nodes=N elapsed_s=X eta_s=X fraction_done=X sweeps_per_s=X
//   checkpoint iteration=N path=FILE
class ProgressLines {
 public:
  ProgressLines(std::FILE* out, int64_t grid_nodes) : out_(out), grid_nodes_(grid_nodes) {}
  void Update(const Progress& p);
  // A checkpoint is whole at `path` (written atomically).
  void Checkpoint(uint64_t iteration, const std::string& path);

 private:
  std::FILE* out_;
  int64_t grid_nodes_;
  bool written_ = false;
  uint32_t part_ = 0;  // a composite's part of the last line (its first line always goes out)
  std::chrono::steady_clock::time_point last_;
};

}  // namespace viab

#endif  // VIAB_APPS_VIABSOLVE_PROGRESS_BAR_H_
