#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "base/axis_value.h"
#include "base/file.h"
#include "base/status_macros.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace viab::base {
namespace {

namespace fs = std::filesystem;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

// A fresh, empty directory per test, so that "no temporary left" can list it.
class FileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           (std::string("viab_base_") + info->name() + "_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add);
    fs::remove_all(dir_);
  }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  std::vector<std::string> Entries() const {
    std::vector<std::string> out;
    for (const fs::directory_entry& e : fs::directory_iterator(dir_)) {
      out.push_back(e.path().filename().string());
    }
    std::sort(out.begin(), out.end());
    return out;
  }

  static std::string Slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }

  fs::path dir_;
};

TEST_F(FileTest, ReadFileOfAMissingFileNamesThePathAndTheReason) {
  const std::string path = Path("missing.json");
  absl::StatusOr<std::string> r = ReadFile(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(r.status().message(), HasSubstr(path + ": cannot open"));
  EXPECT_THAT(r.status().message(), HasSubstr("No such file or directory"));
}

TEST_F(FileTest, ReadFileReturnsTheBytesAsTheyAre) {
  const std::string bytes = std::string("a\0b\r\n\xff", 6) + std::string(200000, 'x');
  std::ofstream(Path("data"), std::ios::binary) << bytes;
  absl::StatusOr<std::string> r = ReadFile(Path("data"));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(*r, bytes);
  absl::StatusOr<std::string> dir = ReadFile(dir_.string());
  ASSERT_FALSE(dir.ok());
  EXPECT_THAT(dir.status().message(), HasSubstr(dir_.string() + ": cannot read"));
}

TEST_F(FileTest, WriteFileAtomicallyWritesOverwritesAndLeavesNoTemporary) {
  const std::string path = Path("out.txt");
  ASSERT_TRUE(WriteFileAtomically(path, "first\n").ok());
  EXPECT_EQ(Slurp(path), "first\n");
  ASSERT_TRUE(WriteFileAtomically(path, "second, longer\n").ok());
  EXPECT_EQ(Slurp(path), "second, longer\n");
  ASSERT_TRUE(WriteFileAtomically(path, "").ok());
  EXPECT_EQ(Slurp(path), "");
  EXPECT_THAT(Entries(), ElementsAre("out.txt"));
}

TEST_F(FileTest, WriteFileAtomicallyInARelativeDirectory) {
  const fs::path cwd = fs::current_path();
  fs::current_path(dir_);
  const absl::Status s = WriteFileAtomically("here.txt", "x");
  fs::current_path(cwd);
  ASSERT_TRUE(s.ok()) << s;
  EXPECT_EQ(Slurp(Path("here.txt")), "x");
  EXPECT_THAT(Entries(), ElementsAre("here.txt"));
}

TEST_F(FileTest, WriteFileAtomicallyIntoAMissingDirectoryNamesThePath) {
  const std::string path = Path("no/such/dir/out.txt");
  const absl::Status s = WriteFileAtomically(path, "x");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(s.message(), HasSubstr(path));
  EXPECT_THAT(s.message(), HasSubstr("No such file or directory"));
  EXPECT_TRUE(Entries().empty());
}

TEST_F(FileTest, AFailedWriteLeavesTheOldFileIntact) {
  const std::string path = Path("kept.txt");
  ASSERT_TRUE(WriteFileAtomically(path, "old").ok());
  fs::permissions(dir_, fs::perms::owner_read | fs::perms::owner_exec);
  // Root (and CAP_DAC_OVERRIDE) writes into a read-only directory anyway: nothing to test.
  if (std::ofstream(Path("probe"))) {
    fs::remove(Path("probe"));
    GTEST_SKIP() << "this user can write into a read-only directory (root?)";
  }
  const absl::Status s = WriteFileAtomically(path, "new");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), absl::StatusCode::kPermissionDenied);
  EXPECT_THAT(s.message(), HasSubstr(path));
  EXPECT_EQ(Slurp(path), "old");
  EXPECT_THAT(Entries(), ElementsAre("kept.txt"));
}

// The same as root: a file-size limit makes write(2) itself fail (EFBIG) half-way through.
TEST_F(FileTest, AWriteThatFailsHalfWayLeavesTheOldFileIntact) {
  const std::string path = Path("kept.txt");
  ASSERT_TRUE(WriteFileAtomically(path, "old").ok());
  struct rlimit saved;
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &saved), 0);
  struct rlimit small = saved;
  small.rlim_cur = 1000;
  void (*saved_handler)(int) = std::signal(SIGXFSZ, SIG_IGN);  // EFBIG instead of a core dump
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  const absl::Status s = WriteFileAtomically(path, std::string(5000, 'n'));
  setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, saved_handler);
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr(path));
  EXPECT_THAT(s.message(), HasSubstr("writing the temporary"));
  EXPECT_EQ(Slurp(path), "old");
  EXPECT_THAT(Entries(), ElementsAre("kept.txt"));
}

TEST_F(FileTest, AFailedRenameRemovesTheTemporaryAndKeepsTheTarget) {
  // A directory in the way: the rename fails after the temporary was written and synced.
  fs::create_directories(Path("target/inside"));
  const absl::Status s = WriteFileAtomically(Path("target"), "x");
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr(Path("target")));
  EXPECT_THAT(s.message(), HasSubstr("renaming"));
  EXPECT_THAT(Entries(), ElementsAre("target"));
  EXPECT_TRUE(fs::is_directory(Path("target/inside")));
}

TEST_F(FileTest, CommitFileAtomicallyRenamesATemporaryOverTheTarget) {
  std::ofstream(Path(".k.h5.tmp")) << "new";
  std::ofstream(Path("k.h5")) << "old";
  ASSERT_TRUE(CommitFileAtomically(Path(".k.h5.tmp"), Path("k.h5")).ok());
  EXPECT_EQ(Slurp(Path("k.h5")), "new");
  EXPECT_THAT(Entries(), ElementsAre("k.h5"));
}

TEST_F(FileTest, AFailedCommitRemovesTheTemporaryAndNamesTheTarget) {
  std::ofstream(Path(".k.tmp")) << "new";
  const std::string target = Path("gone/k.h5");
  const absl::Status s = CommitFileAtomically(Path(".k.tmp"), target);
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr(target));
  EXPECT_TRUE(Entries().empty());

  const absl::Status missing = CommitFileAtomically(Path(".none.tmp"), Path("k.h5"));
  ASSERT_FALSE(missing.ok());
  EXPECT_THAT(missing.message(), HasSubstr(Path("k.h5")));
  EXPECT_THAT(missing.message(), HasSubstr("fsync of the temporary"));
}

// --- status macros ---------------------------------------------------------------------

absl::Status Check(bool ok) { return ok ? absl::OkStatus() : absl::DataLossError("bad"); }
absl::StatusOr<int> Number(bool ok, int n) {
  if (!ok) return absl::NotFoundError("no number");
  return n;
}

absl::Status TwoChecks(bool first, bool second, int* reached) {
  RETURN_IF_ERROR(Check(first));
  *reached = 1;
  RETURN_IF_ERROR(Check(second));
  *reached = 2;
  return absl::OkStatus();
}

absl::StatusOr<int> Sum(bool first, bool second) {
  ASSIGN_OR_RETURN(int a, Number(first, 2));
  ASSIGN_OR_RETURN(const int b, Number(second, 3));  // a second use in the same scope
  int c = 0;
  ASSIGN_OR_RETURN(c, Number(true, 4));  // an existing variable
  return a + b + c;
}

TEST(StatusMacros, ReturnIfErrorReturnsTheFirstError) {
  int reached = 0;
  EXPECT_TRUE(TwoChecks(true, true, &reached).ok());
  EXPECT_EQ(reached, 2);
  reached = 0;
  const absl::Status s = TwoChecks(true, false, &reached);
  EXPECT_EQ(s.code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(reached, 1);
  reached = 0;
  EXPECT_FALSE(TwoChecks(false, true, &reached).ok());
  EXPECT_EQ(reached, 0);
}

TEST(StatusMacros, AssignOrReturnAssignsOrReturnsTheStatus) {
  absl::StatusOr<int> ok = Sum(true, true);
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(*ok, 9);
  absl::StatusOr<int> bad = Sum(true, false);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(bad.status().message(), "no number");
}

// --- AXIS=VALUE --------------------------------------------------------------------------

TEST(AxisValue, AcceptsANameAndAFiniteNumber) {
  absl::StatusOr<std::pair<std::string, double>> h = ParseAxisValue("h=10015");
  ASSERT_TRUE(h.ok()) << h.status();
  EXPECT_EQ(h->first, "h");
  EXPECT_EQ(h->second, 10015);
  absl::StatusOr<std::pair<std::string, double>> v = ParseAxisValue("V_K=1e2");
  ASSERT_TRUE(v.ok()) << v.status();
  EXPECT_EQ(v->first, "V_K");
  EXPECT_EQ(v->second, 100);
  absl::StatusOr<std::pair<std::string, double>> neg = ParseAxisValue("gamma_K=-0.25");
  ASSERT_TRUE(neg.ok()) << neg.status();
  EXPECT_EQ(neg->second, -0.25);
}

TEST(AxisValue, RejectsMalformedItemsNamingThem) {
  for (const char* item : {"h", "=3", "h=abc", "h=1=2", "h=nan", "h=inf", "h=", ""}) {
    absl::StatusOr<std::pair<std::string, double>> r = ParseAxisValue(item);
    ASSERT_FALSE(r.ok()) << item;
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << item;
    EXPECT_THAT(r.status().message(), HasSubstr(std::string("'") + item + "'"));
    EXPECT_THAT(r.status().message(), HasSubstr("expected AXIS=VALUE"));
  }
  EXPECT_THAT(ParseAxisValue("=3").status().message(), HasSubstr("axis name is empty"));
  EXPECT_THAT(ParseAxisValue("h=nan").status().message(), HasSubstr("finite number"));
}

TEST(AxisValue, AListIsAMapByAxis) {
  absl::StatusOr<std::map<std::string, double>> m = ParseAxisValues({"y=2", "x=1"});
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(*m, (std::map<std::string, double>{{"x", 1}, {"y", 2}}));
  absl::StatusOr<std::map<std::string, double>> none = ParseAxisValues({});
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
}

TEST(AxisValue, AListNamesItsBadItem) {
  absl::StatusOr<std::map<std::string, double>> bad = ParseAxisValues({"x=1", "y=abc", "z"});
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(bad.status().message(), HasSubstr("'y=abc'"));
  absl::StatusOr<std::map<std::string, double>> twice = ParseAxisValues({"x=1", "x=2"});
  ASSERT_FALSE(twice.ok());
  EXPECT_THAT(twice.status().message(), HasSubstr("'x=2'"));
  EXPECT_THAT(twice.status().message(), HasSubstr("axis 'x' given twice"));
}

}  // namespace
}  // namespace viab::base
