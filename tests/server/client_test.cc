// viab_client on its own terms: its options, its error mapping, its deadlines against a port
// where nothing answers, and its Download's atomicity and stream ends against a real viabd on
// loopback.
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>

#include "client/viab_client.h"
#include "gtest/gtest.h"
#include "solver/kernel_io.h"
#include "solver/solver.h"
#include "tests/server/server_process.h"
#include "tests/solver/test_specs.h"

namespace viab::client {
namespace {

namespace fs = std::filesystem;

TEST(ViabClientTest, OptionsAreCheckedBeforeAnyCall) {
  ClientOptions none;
  none.target = "";
  absl::StatusOr<std::unique_ptr<ViabClient>> c = ViabClient::Connect(none);
  EXPECT_EQ(c.status().code(), absl::StatusCode::kInvalidArgument);
  ClientOptions tls;
  tls.target = "127.0.0.1:1";
  tls.tls = true;
  tls.tls_ca_file = "/nonexistent/ca.pem";
  c = ViabClient::Connect(tls);
  EXPECT_EQ(c.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(c.status().message().find("/nonexistent/ca.pem"), std::string::npos) << c.status();
}

TEST(ViabClientTest, GrpcCodesMapOneToOne) {
  EXPECT_TRUE(FromGrpc(0, "ignored").ok());
  for (int code = 1; code <= 16; ++code) {
    const absl::Status s = FromGrpc(code, "why");
    EXPECT_EQ(static_cast<int>(s.code()), code);
    EXPECT_EQ(s.message(), "why");
  }
}

// A listening socket that never accepts: a unary call must end by its deadline, not hang.
TEST(ViabClientTest, AUnaryCallEndsAtItsDeadline) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
  ASSERT_EQ(listen(fd, 1), 0);
  socklen_t len = sizeof(a);
  ASSERT_EQ(getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len), 0);
  ClientOptions o;
  o.target = "127.0.0.1:" + std::to_string(ntohs(a.sin_port));
  o.timeout_seconds = 0.3;
  absl::StatusOr<std::unique_ptr<ViabClient>> c = ViabClient::Connect(o);
  ASSERT_TRUE(c.ok()) << c.status();
  absl::StatusOr<std::vector<v1::KernelSummary>> r = (*c)->ListKernels();
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(r.status().code() == absl::StatusCode::kDeadlineExceeded ||
              r.status().code() == absl::StatusCode::kUnavailable)
      << r.status();
  close(fd);
}

class ViabClientServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    store_ = viab::testing::TempDir("client");
    const Problem p = viab::testing::MustBuild(viab::testing::DoubleIntegratorJson(41));
    absl::StatusOr<Kernel> k = Solve(p);
    ASSERT_TRUE(k.ok()) << k.status();
    k->name = "di";
    ASSERT_TRUE(WriteKernel(*k, store_ + "/di.h5").ok());
    server_ = std::make_unique<viab::testing::ServerProcess>(store_, std::vector<std::string>{});
    ASSERT_TRUE(server_->Start()) << server_->Log();
    ClientOptions o;
    o.target = server_->target();
    absl::StatusOr<std::unique_ptr<ViabClient>> c = ViabClient::Connect(o);
    ASSERT_TRUE(c.ok()) << c.status();
    client_ = *std::move(c);
  }
  void TearDown() override {
    client_.reset();
    server_.reset();
    fs::remove_all(store_);
  }
  std::string store_;
  std::unique_ptr<viab::testing::ServerProcess> server_;
  std::unique_ptr<ViabClient> client_;
};

// Download writes the whole file or nothing: the bytes equal the store's file, progress ends
// at the total, and an unknown kernel leaves neither the target nor a temporary behind.
TEST_F(ViabClientServerTest, DownloadIsWholeOrNothing) {
  const std::string out = store_ + "/../client-download.h5";
  uint64_t last_received = 0, total = 0;
  absl::StatusOr<uint64_t> bytes =
      client_->Download("di", out, [&](uint64_t received, uint64_t of) {
        EXPECT_GE(received, last_received);
        last_received = received;
        total = of;
      });
  ASSERT_TRUE(bytes.ok()) << bytes.status();
  EXPECT_EQ(*bytes, fs::file_size(store_ + "/di.h5"));
  EXPECT_EQ(last_received, total);
  EXPECT_EQ(viab::testing::ReadFile(out), viab::testing::ReadFile(store_ + "/di.h5"));
  fs::remove(out);

  const std::string missing = store_ + "/../client-missing.h5";
  absl::StatusOr<uint64_t> none = client_->Download("nope", missing);
  EXPECT_EQ(none.status().code(), absl::StatusCode::kNotFound);
  EXPECT_FALSE(fs::exists(missing));
  for (const auto& e : fs::directory_iterator(fs::path(missing).parent_path())) {
    EXPECT_EQ(e.path().filename().string().find("client-missing"), std::string::npos)
        << "left behind: " << e.path();
  }
}

// A stream answers in order until closed, a bad message gets its error and the stream goes on,
// and a closed stream refuses further queries.
TEST_F(ViabClientServerTest, FeedbackStreamLifecycle) {
  absl::StatusOr<std::unique_ptr<FeedbackStream>> s = client_->OpenFeedbackStream("di");
  ASSERT_TRUE(s.ok()) << s.status();
  for (int i = 0; i < 5; ++i) {
    absl::StatusOr<std::vector<FeedbackAnswer>> r = (*s)->Query({{{0.1 * i, 0.0}, 0.05, {}, {}}});
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_EQ(r->size(), 1u);
    EXPECT_EQ((*r)[0].u.size(), 1u);
  }
  EXPECT_TRUE((*s)->Close().ok());
  EXPECT_EQ((*s)->Query({{{0.0, 0.0}, 0.05, {}, {}}}).status().code(),
            absl::StatusCode::kFailedPrecondition);
  absl::StatusOr<std::unique_ptr<FeedbackStream>> unknown = client_->OpenFeedbackStream("nope");
  ASSERT_TRUE(unknown.ok()) << unknown.status();
  // The name is checked with each message: every one is NOT_FOUND, and the stream stays open
  // (a bad message is answered with its error, not the end of the stream).
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ((*unknown)->Query({{{0.0, 0.0}, 0.05, {}, {}}}).status().code(),
              absl::StatusCode::kNotFound);
  }
  EXPECT_TRUE((*unknown)->Close().ok());
}

}  // namespace
}  // namespace viab::client
