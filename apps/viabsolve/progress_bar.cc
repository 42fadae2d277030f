#include "apps/viabsolve/progress_bar.h"

#include <unistd.h>

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace viab {

std::string FormatDuration(double seconds) {
  if (!(seconds >= 0)) return "?";
  const long s = std::lround(seconds);
  if (s < 60) return absl::StrCat(s, "s");
  if (s < 3600) return absl::StrFormat("%dm%02ds", s / 60, s % 60);
  return absl::StrFormat("%dh%02dm", s / 3600, (s % 3600) / 60);
}

ProgressBar::ProgressBar(std::FILE* out, bool quiet)
    : out_(out), tty_(isatty(fileno(out)) != 0), quiet_(quiet) {}

void ProgressBar::Update(const Progress& p) {
  if (quiet_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  if (drawn_ && since < (tty_ ? 0.1 : 5.0)) return;
  last_ = now;
  drawn_ = true;
  const std::string eta = p.eta_seconds >= 0 ? FormatDuration(p.eta_seconds) : "?";
  const std::string part =
      p.parts > 0 ? absl::StrFormat("part %d/%d %s  ", p.part + 1, p.parts, p.part_model) : "";
  const std::string stats =
      part + absl::StrFormat(
                 "it %d  residual %.2e (tol %.0e)  kernel %.2f%%  %.1f it/s  elapsed %s  ETA %s",
                 p.iteration, p.residual, p.tolerance, 100 * p.kernel_fraction, p.sweeps_per_second,
                 FormatDuration(p.elapsed_seconds), eta);
  if (tty_) {
    constexpr int kWidth = 24;
    const double f = p.fraction_done >= 0 ? std::min(1.0, p.fraction_done) : 0;
    const int filled = static_cast<int>(f * kWidth);
    std::string bar(filled, '#');
    bar.append(kWidth - filled, '-');
    std::fprintf(out_, "\r\033[K[%s] %3.0f%%  %s", bar.c_str(), 100 * f, stats.c_str());
  } else {
    std::fprintf(out_, "viabsolve: %s\n", stats.c_str());
  }
  std::fflush(out_);
}

void ProgressBar::Finish() {
  if (tty_ && drawn_ && !quiet_) std::fprintf(out_, "\n");
  std::fflush(out_);
}

void ProgressLines::Update(const Progress& p) {
  const auto now = std::chrono::steady_clock::now();
  if (written_ && p.part == part_ && now - last_ < std::chrono::milliseconds(250)) return;
  last_ = now;
  written_ = true;
  part_ = p.part;
  std::fprintf(
      out_,
      "progress iteration=%llu max_iterations=%llu residual=%.6g tolerance=%.6g "
      "kernel_fraction=%.6g kernel_nodes=%lld elapsed_s=%.3f eta_s=%.3f "
      "fraction_done=%.6g sweeps_per_s=%.4g%s\n",
      static_cast<unsigned long long>(p.iteration),
      static_cast<unsigned long long>(p.max_iterations), p.residual, p.tolerance, p.kernel_fraction,
      std::llround(p.kernel_fraction * static_cast<double>(grid_nodes_)), p.elapsed_seconds,
      p.eta_seconds, p.fraction_done, p.sweeps_per_second,
      // A composite's part: the figures are that part's (kernel_nodes: its share
      // of the whole grid's nodes).
      p.parts > 0
          ? absl::StrFormat(" part=%u parts=%u part_model=%s", p.part, p.parts, p.part_model)
                .c_str()
          : "");
  std::fflush(out_);
}

void ProgressLines::Checkpoint(uint64_t iteration, const std::string& path) {
  std::fprintf(out_, "checkpoint iteration=%llu path=%s\n",
               static_cast<unsigned long long>(iteration), path.c_str());
  std::fflush(out_);
}

}  // namespace viab
