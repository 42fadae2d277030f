// The launcher's pieces that need no MPI: the progress line viabsolve prints and viabd reads
// (the format is a contract between two programs), and the flag checks of the mpirun
// launcher. The launcher itself runs against real processes in launcher_mpi_test.sh.
#include "server/solve_launcher.h"

#include <filesystem>
#include <fstream>

#include "gtest/gtest.h"

namespace viab::server {
namespace {

TEST(ProgressLine, ReadsViabsolvesLine) {
  Progress p;
  ASSERT_TRUE(ParseProgressLine(
      "progress iteration=6479 max_iterations=0 residual=1.01626e-06 tolerance=1e-06 "
      "kernel_fraction=0.770905 kernel_nodes=7864 elapsed_s=0.251 eta_s=0.008 "
      "fraction_done=0.970342 sweeps_per_s=2.591e+04",
      &p));
  EXPECT_EQ(p.iteration, 6479u);
  EXPECT_EQ(p.max_iterations, 0u);
  EXPECT_DOUBLE_EQ(p.residual, 1.01626e-06);
  EXPECT_DOUBLE_EQ(p.tolerance, 1e-06);
  EXPECT_DOUBLE_EQ(p.kernel_fraction, 0.770905);
  EXPECT_DOUBLE_EQ(p.elapsed_seconds, 0.251);
  EXPECT_DOUBLE_EQ(p.eta_seconds, 0.008);
  EXPECT_DOUBLE_EQ(p.fraction_done, 0.970342);
  EXPECT_DOUBLE_EQ(p.sweeps_per_second, 2.591e+04);
}

TEST(ProgressLine, ToleratesTagsAndNewKeys) {
  Progress p;
  // mpirun --tag-output prefixes each line; a later viabsolve may add fields.
  ASSERT_TRUE(ParseProgressLine(
      "[1,0]<stdout>:progress iteration=3 future_key=abc residual=0.5 eta_s=-1", &p));
  EXPECT_EQ(p.iteration, 3u);
  EXPECT_DOUBLE_EQ(p.residual, 0.5);
  EXPECT_DOUBLE_EQ(p.eta_seconds, -1);
}

TEST(ProgressLine, ReadsACompositesPart) {
  Progress p;
  ASSERT_TRUE(ParseProgressLine(
      "progress iteration=90 max_iterations=0 residual=0 tolerance=1e-06 kernel_fraction=0.38 "
      "kernel_nodes=2500 elapsed_s=0.1 eta_s=-1 fraction_done=-1 sweeps_per_s=900 part=1 parts=2 "
      "part_model=coupled_integrators_2",
      &p));
  EXPECT_EQ(p.iteration, 90u);
  EXPECT_EQ(p.part, 1u);
  EXPECT_EQ(p.parts, 2u);
  EXPECT_EQ(p.part_model, "coupled_integrators_2");
}

TEST(ProgressLine, RefusesOtherLines) {
  Progress p;
  p.iteration = 42;
  EXPECT_FALSE(ParseProgressLine("kernel     7864 nodes with V <= 0 = 77.090% of the grid", &p));
  EXPECT_FALSE(ParseProgressLine("checkpoint iteration=5 path=/tmp/x.h5", &p));
  EXPECT_FALSE(ParseProgressLine("progress iteration=abc residual=1", &p));
  EXPECT_EQ(p.iteration, 42u);  // untouched
}

TEST(MpirunLauncher, RefusesMissingPrograms) {
  MpirunOptions o;
  o.mpirun = "/nonexistent/mpirun";
  absl::StatusOr<std::unique_ptr<MpirunLauncher>> l = MpirunLauncher::Create(o);
  ASSERT_FALSE(l.ok());
  EXPECT_EQ(l.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(l.status().message(), "--mpirun /nonexistent/mpirun: not an executable file");

  o.mpirun = "no-such-launcher-anywhere";
  l = MpirunLauncher::Create(o);
  ASSERT_FALSE(l.ok());
  EXPECT_EQ(l.status().message(), "--mpirun no-such-launcher-anywhere: not found on PATH");

  // A file that exists but cannot be executed is refused as well.
  const std::string plain = (std::filesystem::temp_directory_path() / "viab_not_exec").string();
  std::ofstream(plain) << "not a program\n";
  std::filesystem::permissions(
      plain, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  o.mpirun = "/bin/sh";
  o.viabsolve = plain;
  l = MpirunLauncher::Create(o);
  ASSERT_FALSE(l.ok());
  EXPECT_EQ(l.status().message(), "--viabsolve " + plain + ": not an executable file");
  std::filesystem::remove(plain);

  o.viabsolve = "/bin/sh";
  o.ranks = 0;
  l = MpirunLauncher::Create(o);
  ASSERT_FALSE(l.ok());
  EXPECT_EQ(l.status().message(), "--mpi-ranks 0: must be at least 1");
}

TEST(MpirunLauncher, DescribesItsCommand) {
  MpirunOptions o;
  o.mpirun = "/bin/sh";
  o.mpirun_args = {"--oversubscribe", "--map-by", "ppr:1:node:pe=16", "a b"};
  o.ranks = 4;
  o.viabsolve = "/bin/true";
  absl::StatusOr<std::unique_ptr<MpirunLauncher>> l = MpirunLauncher::Create(o);
  ASSERT_TRUE(l.ok()) << l.status();
  EXPECT_EQ((*l)->Describe(),
            "/bin/sh --oversubscribe --map-by ppr:1:node:pe=16 'a b' -n 4 /bin/true");
}

}  // namespace
}  // namespace viab::server
