// viab_client: a thin typed client of viabd (viab.v1.KernelService, viab.v1.SolveService,
// grpc.health.v1) for viabctl, the simulator and any other program. Every call returns
// absl::Status / absl::StatusOr carrying the server's gRPC code and message unchanged (the
// codes are the same numbers), so a caller can tell NOT_FOUND from INVALID_ARGUMENT. Knows
// nothing of the simulator; plain std types for the hot calls (Value, Feedback), the API's
// own messages for metadata and jobs. A ViabClient is thread-safe (gRPC stubs are).
#ifndef VIAB_CLIENT_VIAB_CLIENT_H_
#define VIAB_CLIENT_VIAB_CLIENT_H_

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "viab/v1/kernel_service.pb.h"
#include "viab/v1/problem.pb.h"
#include "viab/v1/solve_service.pb.h"

namespace viab::client {

struct ClientOptions {
  std::string target = "127.0.0.1:50051";
  // Sent as "authorization: Bearer TOKEN" on every call when not empty.
  std::string token;
  // TLS: a CA certificate (PEM) to trust; empty with tls: the system roots.
  bool tls = false;
  std::string tls_ca_file;
  // Deadline of each unary call, s (0: none). Streams (watch, download) have none.
  double timeout_seconds = 10;
};

// One feedback query (eqs. 12/13): the state in the kernel's axes' units and order, the
// extrapolation step tau (s), and candidate values per control / disturbance component
// (empty: the kernel's own).
struct FeedbackQuery {
  std::vector<double> x;
  double tau = 0.1;
  std::vector<std::vector<double>> controls;
  std::vector<std::vector<double>> disturbances;
  // How ties are decided and the safety filter (unset: plain eqs. 12/13).
  std::optional<v1::FeedbackPolicy> policy = std::nullopt;
};

struct FeedbackAnswer {
  std::vector<double> u, v;  // u*(x), v*(x)
  double value = 0;          // L^h[V](x)
  double minmax = 0;         // attained by u
  double maxmin = 0;         // attained by v
  double lookahead_max = 0;  // worst value along the chosen command's look-ahead
  int tied_controls = 0;     // candidates within the screen tolerance of eq. (12)'s min-max
  bool overriding = false;   // safety filter: the kernel's command is in force
};

absl::Status FromGrpc(int code, const std::string& message);

// A FeedbackStream: one open bidirectional stream to one kernel, one response per request in
// order, for a simulator's fixed-rate loop (no per-call setup). Not thread-safe: one per loop.
// A query the server refuses (a bad state, an unknown kernel) returns the server's code and
// message, and the stream stays open for the next one.
class FeedbackStream {
 public:
  virtual ~FeedbackStream() = default;
  virtual absl::StatusOr<std::vector<FeedbackAnswer>> Query(
      const std::vector<FeedbackQuery>& queries) = 0;
  // Half-closes and returns the stream's final status.
  virtual absl::Status Close() = 0;
};

class ViabClient {
 public:
  static absl::StatusOr<std::unique_ptr<ViabClient>> Connect(const ClientOptions& options);
  virtual ~ViabClient() = default;

  virtual const ClientOptions& options() const = 0;

  // "SERVING", "NOT_SERVING", ... of a service ("" for the server as a whole).
  virtual absl::StatusOr<std::string> Health(const std::string& service = "") = 0;

  virtual absl::StatusOr<std::vector<v1::KernelSummary>> ListKernels() = 0;
  virtual absl::StatusOr<v1::KernelInfo> GetKernel(const std::string& name) = 0;
  virtual absl::Status DeleteKernel(const std::string& name) = 0;

  // V at each state (one vector per state, the kernel's axes in order).
  virtual absl::StatusOr<std::vector<double>> Value(
      const std::string& kernel, const std::vector<std::vector<double>>& states) = 0;
  virtual absl::StatusOr<std::vector<FeedbackAnswer>> Feedback(
      const std::string& kernel, const std::vector<FeedbackQuery>& queries) = 0;
  virtual absl::StatusOr<std::unique_ptr<FeedbackStream>> OpenFeedbackStream(
      const std::string& kernel) = 0;
  // at: fixed axes by name (others at their middle node).
  virtual absl::StatusOr<v1::SliceResponse> GetSlice(const std::string& kernel,
                                                     const std::string& x_axis,
                                                     const std::string& y_axis,
                                                     const std::map<std::string, double>& at) = 0;
  // Flies the kernel's model from request.start() (KernelService/Rollout; its limits are in
  // kernel_service.proto).
  virtual absl::StatusOr<v1::RolloutResponse> Rollout(const v1::RolloutRequest& request) = 0;
  // Writes the kernel file to `path` (atomically: a temporary file, then rename); returns the
  // bytes written. on_chunk(received, total) after every chunk.
  virtual absl::StatusOr<uint64_t> Download(
      const std::string& kernel, const std::string& path,
      const std::function<void(uint64_t, uint64_t)>& on_chunk = nullptr) = 0;

  virtual absl::StatusOr<v1::Job> SubmitSolve(const v1::ProblemSpec& spec,
                                              const std::string& name = "") = 0;
  virtual absl::StatusOr<v1::Job> GetJob(const std::string& id) = 0;
  // Every job, page after page (ListJobs answers at most a page a call).
  virtual absl::StatusOr<std::vector<v1::Job>> ListJobs() = 0;
  virtual absl::StatusOr<v1::Job> CancelJob(const std::string& id) = 0;
  // Removes a finished job (its kernel stays); FAILED_PRECONDITION while it runs.
  virtual absl::Status DeleteJob(const std::string& id) = 0;
  // Streams the job's progress to on_update until it ends; returns its final snapshot.
  virtual absl::StatusOr<v1::Job> WatchJob(
      const std::string& id, const std::function<void(const v1::Job&)>& on_update) = 0;
};

}  // namespace viab::client

#endif  // VIAB_CLIENT_VIAB_CLIENT_H_
