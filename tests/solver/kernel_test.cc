// Queries on a kernel (interpolation, feedback) and the kernel file.
#include "solver/kernel.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

#include "gtest/gtest.h"
#include "solver/feedback.h"
#include "solver/kernel_io.h"
#include "solver/slice.h"
#include "solver/solver.h"
#include "tests/solver/test_specs.h"

namespace viab {
namespace {

namespace fs = std::filesystem;
using testing::DoubleIntegratorJson;
using testing::MustBuild;

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("viab_kernel_test_" + std::to_string(getpid()) + "_" + std::to_string(counter_++));
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
  static inline int counter_ = 0;
};

// A kernel whose values are an affine function of the coordinates, which multilinear
// interpolation reproduces exactly.
Kernel AffineKernel() {
  Kernel k;
  k.grid = Grid({{"a", "m", -1, 3, 5, Boundary::kNotViable},
                 {"b", "deg", 0, 10, 6, Boundary::kExtrapolate},
                 {"c", "1", 0, 1, 3, Boundary::kNotViable}});
  k.values.resize(k.grid.size());
  std::vector<double> x(3);
  for (int64_t n = 0; n < k.grid.size(); ++n) {
    k.grid.Coordinates(n, absl::MakeSpan(x));
    k.values[n] = static_cast<float>(0.5 * x[0] - 0.1 * x[1] + 2 * x[2] - 1);
  }
  return k;
}

TEST(KernelValueTest, InterpolationReproducesAffineFunctions) {
  Kernel k = AffineKernel();
  for (auto x : {std::vector<double>{0.3, 7.7, 0.25}, std::vector<double>{-1, 0, 0},
                 std::vector<double>{3, 10, 1}, std::vector<double>{2.99, 4.5, 0.51}}) {
    EXPECT_NEAR(k.Value(x), 0.5 * x[0] - 0.1 * x[1] + 2 * x[2] - 1, 1e-5);
  }
}

TEST(KernelValueTest, OutsideTheBoxIsNotViableExceptWhereExtrapolated) {
  Kernel k = AffineKernel();
  std::fill(k.values.begin(), k.values.end(), -1.0f);
  EXPECT_LT(k.Value(std::vector<double>{1, 5, 0.5}), 0);
  EXPECT_GT(k.Value(std::vector<double>{3.5, 5, 0.5}), 0);  // a beyond its upper end
  EXPECT_GT(k.Value(std::vector<double>{1, 5, -0.2}), 0);
  EXPECT_LT(k.Value(std::vector<double>{1, 12, 0.5}), 0);  // b extrapolates
}

TEST(KernelValueTest, PeriodicAxisWraps) {
  Kernel k;
  k.grid = Grid({{"psi", "rad", 0, 2 * M_PI, 8, Boundary::kPeriodic},
                 {"r", "1", 0, 1, 2, Boundary::kNotViable}});
  k.values.resize(16);
  for (int i = 0; i < 8; ++i) k.values[i * 2] = k.values[i * 2 + 1] = static_cast<float>(i);
  const double h = 2 * M_PI / 8;
  EXPECT_NEAR(k.Value(std::vector<double>{7.5 * h, 0.5}), 3.5, 1e-6);  // between node 7 and 0
  EXPECT_NEAR(k.Value(std::vector<double>{-0.5 * h, 0.5}), 3.5, 1e-6);
  EXPECT_NEAR(k.Value(std::vector<double>{2 * M_PI + 2 * h, 0.5}), 2.0, 1e-6);
}

TEST(KernelFileTest, RoundTripKeepsEverything) {
  TempDir dir;
  Problem p = MustBuild(DoubleIntegratorJson(21));
  absl::StatusOr<Kernel> k = Solve(p);
  ASSERT_TRUE(k.ok());
  const std::string path = dir.file("k.h5");
  ASSERT_TRUE(WriteKernel(*k, path).ok());
  absl::StatusOr<Kernel> r = ReadKernel(path);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->values, k->values);
  EXPECT_EQ(r->model, "double_integrator");
  EXPECT_EQ(r->name, "double integrator");
  EXPECT_TRUE(r->complete);
  EXPECT_EQ(r->grid.axis(1).name, "y");
  EXPECT_EQ(r->grid.axis(1).unit, "m/s");
  EXPECT_EQ(r->controls.all_values(), k->controls.all_values());
  EXPECT_EQ(r->control_variables[0].name, "u");
  EXPECT_EQ(r->stats.iterations, k->stats.iterations);
  EXPECT_EQ(r->stats.residual_history, k->stats.residual_history);
  EXPECT_EQ(r->stats.kernel_history, k->stats.kernel_history);
  EXPECT_EQ(r->stats.stop_reason, StopReason::kConverged);
  EXPECT_EQ(r->stats.acceleration, AccelerationKind::kTailExtrapolation);
  EXPECT_EQ(r->stats.extrapolation_jumps, k->stats.extrapolation_jumps);
  EXPECT_GT(r->stats.extrapolation_jumps, 0u);
  EXPECT_EQ(r->stats.extrapolation_undone, k->stats.extrapolation_undone);
  EXPECT_EQ(r->spec_json, k->spec_json);
  // Only the kernel is left in the directory: the temporary file was renamed.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
}

TEST(KernelFileTest, CorruptedAndTruncatedFilesAreRefused) {
  TempDir dir;
  absl::StatusOr<Kernel> k = Solve(MustBuild(DoubleIntegratorJson(21)));
  ASSERT_TRUE(k.ok());
  const std::string path = dir.file("k.h5");
  ASSERT_TRUE(WriteKernel(*k, path).ok());
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  // Flip bytes inside the value array (it is the largest dataset; locate by content).
  const std::string raw(reinterpret_cast<const char*>(k->values.data()), 64);
  const size_t at = bytes.find(raw);
  ASSERT_NE(at, std::string::npos);
  std::string corrupt = bytes;
  corrupt[at + 10] ^= 0x5a;
  std::ofstream(dir.file("corrupt.h5"), std::ios::binary) << corrupt;
  absl::StatusOr<Kernel> c = ReadKernel(dir.file("corrupt.h5"));
  EXPECT_EQ(c.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_NE(c.status().message().find("checksum"), absl::string_view::npos) << c.status();

  std::ofstream(dir.file("short.h5"), std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  absl::StatusOr<Kernel> t = ReadKernel(dir.file("short.h5"));
  EXPECT_FALSE(t.ok());
  EXPECT_NE(t.status().message().find("short.h5"), absl::string_view::npos);

  EXPECT_NE(t.status().message().find("truncated"), absl::string_view::npos) << t.status();

  // Damage to HDF5's own structures (just after the 512-byte checksum header, where the
  // superblock is) is caught by the whole-file checksum before libhdf5 parses the file.
  std::string meta = bytes;
  meta[512 + 40] ^= 0x01;
  std::ofstream(dir.file("meta.h5"), std::ios::binary) << meta;
  absl::StatusOr<Kernel> m = ReadKernel(dir.file("meta.h5"));
  EXPECT_EQ(m.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_NE(m.status().message().find("file checksum mismatch"), absl::string_view::npos)
      << m.status();
  // A bare HDF5 file (the HDF5 part without the header, as kernel format 1 wrote them) is
  // refused by name rather than handed to libhdf5.
  std::ofstream(dir.file("bare.h5"), std::ios::binary) << bytes.substr(512);
  absl::StatusOr<Kernel> b = ReadKernel(dir.file("bare.h5"));
  EXPECT_EQ(b.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_NE(b.status().message().find("without Viab's checksum header"), absl::string_view::npos)
      << b.status();

  std::ofstream(dir.file("text.h5")) << "hello";
  EXPECT_EQ(ReadKernel(dir.file("text.h5")).status().code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(ReadKernel(dir.file("missing.h5")).status().code(), absl::StatusCode::kNotFound);
}

// Issue 26, defects 2 and 3: a kernel with a non-finite value is never written (nothing is
// left in the directory), and a spec over an HDF5 attribute's 64 KiB is stored as a dataset and
// read back whole.
TEST(KernelFileTest, NonFiniteValuesAreRefusedAndLongSpecsKept) {
  TempDir dir;
  absl::StatusOr<Kernel> k = Solve(MustBuild(DoubleIntegratorJson(21)));
  ASSERT_TRUE(k.ok());
  for (float bad :
       {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    Kernel broken = *k;
    broken.values[7] = bad;
    const absl::Status s = WriteKernel(broken, dir.file("bad.h5"));
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
    EXPECT_NE(s.message().find("value: node 7"), std::string::npos) << s;
  }
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 0);
  Kernel long_spec = *k;
  long_spec.spec_json = "{\"name\": \"" + std::string(100000, 'x') + "\"}";
  ASSERT_TRUE(WriteKernel(long_spec, dir.file("long.h5")).ok());
  absl::StatusOr<Kernel> back = ReadKernel(dir.file("long.h5"));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->spec_json, long_spec.spec_json);
  // A short one stays an attribute, as older files have it.
  ASSERT_TRUE(WriteKernel(*k, dir.file("short.h5")).ok());
  absl::StatusOr<Kernel> short_back = ReadKernel(dir.file("short.h5"));
  ASSERT_TRUE(short_back.ok()) << short_back.status();
  EXPECT_EQ(short_back->spec_json, k->spec_json);
}

TEST(KernelFileTest, WriteIntoMissingDirectoryFailsCleanly) {
  Kernel k = AffineKernel();
  const absl::Status s = WriteKernel(k, "/nonexistent-dir/k.h5");
  EXPECT_FALSE(s.ok());
}

TEST(FeedbackTest, DoubleIntegratorBrakesTowardsTheCentre) {
  Problem p = MustBuild(DoubleIntegratorJson(61));
  absl::StatusOr<Kernel> k = Solve(p);
  ASSERT_TRUE(k.ok());
  // Moving right fast near the right wall: brake (u = -a); the worst wind pushes on (+b).
  absl::StatusOr<FeedbackResult> r =
      ComputeFeedback(*k, *p.model, std::vector<double>{0.3, 0.7}, 0.05);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_DOUBLE_EQ(r->u[0], -1.0);
  EXPECT_DOUBLE_EQ(r->v[0], 0.5);
  EXPECT_LE(r->maxmin, r->minmax + 1e-12);
  // Custom candidates per query, Table-4 style {lower, current, upper}.
  CandidateSet mine({{-0.2, 0.0, 0.2}});
  absl::StatusOr<FeedbackResult> r2 =
      ComputeFeedback(*k, *p.model, std::vector<double>{-0.3, -0.7}, 0.05, &mine);
  ASSERT_TRUE(r2.ok());
  EXPECT_DOUBLE_EQ(r2->u[0], 0.2);
  EXPECT_FALSE(ComputeFeedback(*k, *p.model, std::vector<double>{0.1}, 0.05).ok());
  EXPECT_FALSE(ComputeFeedback(*k, *p.model, std::vector<double>{NAN, 0.0}, 0.05).ok());
  EXPECT_FALSE(ComputeFeedback(*k, *p.model, std::vector<double>{0.0, 0.0}, -1).ok());
}

TEST(SliceTest, ExtractsNodesAndNamesBadAxes) {
  Kernel k = AffineKernel();
  absl::StatusOr<Slice> s = ExtractSlice(k, "a", "c", {{"b", 4.0}});
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->x.size(), 5u);
  EXPECT_EQ(s->y.size(), 3u);
  EXPECT_NEAR(s->values[1 * 5 + 2], 0.5 * 1.0 - 0.4 + 2 * 0.5 - 1, 1e-6);
  EXPECT_FALSE(ExtractSlice(k, "a", "z", {}).ok());
  EXPECT_FALSE(ExtractSlice(k, "a", "c", {{"b", 99.0}}).ok());
  EXPECT_FALSE(ExtractSlice(k, "a", "a", {}).ok());
}

}  // namespace
}  // namespace viab
