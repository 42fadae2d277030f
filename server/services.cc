#include "server/services.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>
#include <thread>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "base/echo.h"
#include "base/status_macros.h"
#include "server/log.h"
#include "server/sealed_file.h"
#include "solver/composite.h"
#include "solver/feedback.h"
#include "solver/problem.h"
#include "solver/rollout.h"
#include "solver/slice.h"

namespace viab::server {

namespace {

// Items between two looks at the call's cancellation flag in a batch loop.
constexpr int kCancelCheckEvery = 64;
// Candidate combinations (u times v) one feedback query may ask for.
constexpr int64_t kMaxCombinations = int64_t{1} << 20;
// Model evaluations one Feedback call may need in all (each query's at most
// kMaxFeedbackEvaluations, solver/feedback.h).
constexpr int64_t kMaxFeedbackCallEvaluations = int64_t{1} << 30;

grpc::Status Stopped(const Call& call) {
  if (call.DeadlinePassed()) {
    return grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED, "deadline exceeded");
  }
  return grpc::Status(grpc::StatusCode::CANCELLED, "call cancelled");
}

absl::Status CheckState(const v1::State& s, int dims, const std::string& field,
                        const std::string& kernel) {
  if (s.x_size() != dims) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ".x: kernel '", kernel, "' has ", dims, " states, got ", s.x_size()));
  }
  for (int j = 0; j < dims; ++j) {
    if (!std::isfinite(s.x(j))) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".x[", j, "]: must be finite, got ", s.x(j)));
    }
  }
  return absl::OkStatus();
}

// A query's candidate set, or nullopt for the kernel's own.
absl::StatusOr<std::optional<CandidateSet>> ReadCandidates(
    const google::protobuf::RepeatedPtrField<v1::CandidateValues>& given,
    const std::vector<Variable>& vars, const std::string& field) {
  if (given.empty()) return std::optional<CandidateSet>();
  if (given.size() != static_cast<int>(vars.size())) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": the model has ", vars.size(), " components, got ", given.size()));
  }
  std::vector<std::vector<double>> values;
  int64_t combos = 1;
  for (int j = 0; j < given.size(); ++j) {
    const v1::CandidateValues& c = given[j];
    const std::string f = absl::StrCat(field, "[", j, "]");
    if (!c.name().empty() && c.name() != vars[j].name) {
      return absl::InvalidArgumentError(absl::StrCat(
          f, ".name: component ", j, " is '", vars[j].name, "', got '", base::Echo(c.name()), "'"));
    }
    if (!c.unit().empty() && c.unit() != vars[j].unit) {
      return absl::InvalidArgumentError(absl::StrCat(f, ".unit: must be the model's unit '",
                                                     vars[j].unit, "', got '", base::Echo(c.unit()),
                                                     "'"));
    }
    if (c.values().empty()) return absl::InvalidArgumentError(absl::StrCat(f, ".values: empty"));
    for (int k = 0; k < c.values_size(); ++k) {
      if (!std::isfinite(c.values(k))) {
        return absl::InvalidArgumentError(
            absl::StrCat(f, ".values[", k, "]: must be finite, got ", c.values(k)));
      }
    }
    combos *= c.values_size();
    if (combos > kMaxCombinations) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ": more than ", kMaxCombinations, " combinations"));
    }
    values.emplace_back(c.values().begin(), c.values().end());
  }
  return std::optional<CandidateSet>(CandidateSet(std::move(values)));
}

void FillCandidates(const std::vector<Variable>& vars, const CandidateSet& set,
                    google::protobuf::RepeatedPtrField<v1::CandidateValues>* out) {
  for (int j = 0; j < set.components(); ++j) {
    v1::CandidateValues* c = out->Add();
    if (j < static_cast<int>(vars.size())) {
      c->set_name(vars[j].name);
      c->set_unit(vars[j].unit);
    }
    for (double v : set.values(j)) c->add_values(v);
  }
}

// A kernel's axes and candidate sets, as GetKernel and Rollout describe them.
void FillLayout(const Kernel& k, google::protobuf::RepeatedPtrField<v1::AxisInfo>* axes,
                google::protobuf::RepeatedPtrField<v1::CandidateValues>* controls,
                google::protobuf::RepeatedPtrField<v1::CandidateValues>* disturbances) {
  for (const GridAxis& a : k.grid.axes()) {
    v1::AxisInfo* ai = axes->Add();
    ai->set_name(a.name);
    ai->set_unit(a.unit);
    ai->set_lower(a.lower);
    ai->set_upper(a.upper);
    ai->set_nodes(a.nodes);
    ai->set_boundary(BoundaryToProto(a.boundary));
  }
  FillCandidates(k.control_variables, k.controls, controls);
  FillCandidates(k.disturbance_variables, k.disturbances, disturbances);
}

absl::Status CheckBatch(int size, int max_batch, const char* field) {
  if (size == 0) return absl::InvalidArgumentError(absl::StrCat(field, ": empty batch"));
  if (size > max_batch) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": batch of ", size, " is over the limit of ", max_batch));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::shared_ptr<const LoadedKernel>> Lookup(const KernelStore& store,
                                                           const std::string& name,
                                                           const char* field) {
  if (name.empty()) return absl::InvalidArgumentError(absl::StrCat(field, ": required"));
  return store.Get(name);
}

}  // namespace

grpc::Status ToGrpc(const absl::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(static_cast<int>(status.code())),
                      std::string(status.message()));
}

Authorizer::Result Authorizer::Check(const Call& call) const {
  if (token_.empty()) return {grpc::Status::OK, "not_required"};
  const std::optional<std::string> authorization = call.Authorization();
  if (!authorization) {
    return {grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                         "this call needs 'authorization: Bearer TOKEN' metadata"),
            "missing"};
  }
  std::string given = *authorization;
  // The auth scheme is case-insensitive (RFC 7235, 2.1): "bearer" and "BEARER" are "Bearer".
  constexpr absl::string_view kScheme = "Bearer ";
  if (given.size() >= kScheme.size() &&
      absl::EqualsIgnoreCase(absl::string_view(given).substr(0, kScheme.size()), kScheme)) {
    given.replace(0, kScheme.size(), kScheme.data(), kScheme.size());
  }
  const std::string expected = absl::StrCat(kScheme, token_);
  // Constant-time comparison: the time taken must not tell how much of the token matched.
  unsigned char diff = given.size() == expected.size() ? 0 : 1;
  for (size_t i = 0; i < given.size() && i < expected.size(); ++i) diff |= given[i] ^ expected[i];
  if (diff != 0) {
    return {grpc::Status(grpc::StatusCode::UNAUTHENTICATED, "invalid bearer token"), "invalid"};
  }
  return {grpc::Status::OK, "valid"};
}

void Audit(const Call& call, absl::string_view method, const Authorizer::Result& auth,
           absl::string_view kernel, absl::string_view job, const grpc::Status& outcome) {
  const std::string peer = call.Peer();
  const std::string code =
      absl::StatusCodeToString(static_cast<absl::StatusCode>(outcome.error_code()));
  const absl::string_view short_method = method.substr(method.rfind('/') + 1);
  std::string target;
  if (!kernel.empty()) absl::StrAppend(&target, " kernel ", kernel);
  if (!job.empty()) absl::StrAppend(&target, " job ", job);
  Log(outcome.ok() ? LogLevel::kInfo : LogLevel::kWarn, "audit",
      absl::StrCat(short_method, target, " from ", peer, " (token ", auth.token, "): ", code),
      {{"method", method},
       {"peer", peer},
       {"token", auth.token},
       {"kernel", kernel},
       {"job", job},
       {"code", code},
       {"error", outcome.error_message()}});
}

// KernelService.

namespace {

// A solve's account as the API's SolverStats (a kernel's, or a composite's part's).
void FillStats(const SolveStats& st, v1::SolverStats* s) {
  s->set_scheme(SchemeName(st.scheme));
  s->set_time_step(TimeStepName(st.time_step));
  s->set_description(st.description);
  s->set_stop_reason(StopReasonName(st.stop_reason));
  s->set_threads(st.threads);
  s->set_iterations(st.iterations);
  s->set_setup_seconds(st.setup_seconds);
  s->set_wall_seconds(st.wall_seconds);
  s->set_delta_min_s(st.delta_min);
  s->set_delta_max_s(st.delta_max);
  s->set_horizon_s(st.horizon);
  s->set_tolerance(st.tolerance);
  s->set_residual(st.residual);
  s->set_kernel_nodes(st.kernel_nodes);
  s->set_kernel_fraction(st.kernel_fraction);
  s->set_acceleration(AccelerationName(st.acceleration));
  s->set_extrapolation_jumps(st.extrapolation_jumps);
  s->set_extrapolation_undone(st.extrapolation_undone);
  s->set_algorithm(AlgorithmName(st.algorithm));
  s->set_soundness(SoundnessName(st.soundness));
  s->set_soundness_note(st.soundness_note);
  s->set_bounds(st.bounds);
}

}  // namespace

grpc::Status KernelServiceImpl::ListKernels(const Call&, const v1::ListKernelsRequest*,
                                            v1::ListKernelsResponse* response) {
  for (const auto& k : store_->List()) {
    v1::KernelSummary* s = response->add_kernels();
    s->set_name(k->name);
    s->set_model(k->kernel.model);
    s->set_dims(k->kernel.grid.dims());
    s->set_nodes(k->kernel.grid.size());
    s->set_kernel_fraction(k->kernel.stats.kernel_fraction);
    s->set_file_bytes(k->file_bytes);
    for (const GridAxis& a : k->kernel.grid.axes()) s->add_shape(a.nodes);
    s->set_algorithm(AlgorithmName(k->kernel.stats.algorithm));
    s->set_soundness(SoundnessName(k->kernel.stats.soundness));
    s->set_loaded_unix(k->loaded_unix);
    s->set_load_seconds(k->load_seconds);
  }
  return grpc::Status::OK;
}

grpc::Status KernelServiceImpl::GetKernel(const Call&, const v1::GetKernelRequest* request,
                                          v1::KernelInfo* info) {
  absl::StatusOr<std::shared_ptr<const LoadedKernel>> lk = Lookup(*store_, request->name(), "name");
  if (!lk.ok()) return ToGrpc(lk.status());
  const LoadedKernel& l = **lk;
  const Kernel& k = l.kernel;
  info->set_name(l.name);
  info->set_title(k.name);
  info->set_model(k.model);
  for (const auto& [name, value] : k.parameters) (*info->mutable_parameters())[name] = value;
  FillLayout(k, info->mutable_axes(), info->mutable_controls(), info->mutable_disturbances());
  info->set_spec_json(k.spec_json);
  FillStats(k.stats, info->mutable_stats());
  if (k.composite != nullptr) {
    for (const KernelPart& part : k.composite->parts) {
      const Kernel& pk = part.kernel;
      v1::KernelPartInfo* pi = info->add_parts();
      pi->set_title(pk.name);
      pi->set_model(pk.model);
      for (const auto& [name, value] : pk.parameters) (*pi->mutable_parameters())[name] = value;
      FillLayout(pk, pi->mutable_axes(), pi->mutable_controls(), pi->mutable_disturbances());
      pi->set_nodes(pk.grid.size());
      FillStats(pk.stats, pi->mutable_stats());
    }
  }
  info->set_complete(k.complete);
  info->set_nodes(k.grid.size());
  info->set_file_bytes(l.file_bytes);
  info->set_value_min(l.value_min);
  info->set_value_max(l.value_max);
  if (const Verification& v = k.stats.verification; v.present) {
    v1::Verification* out = info->mutable_verification();
    out->set_samples(static_cast<uint64_t>(v.samples));
    out->set_horizon_s(v.horizon);
    out->set_seed(v.seed);
    out->set_tau_s(v.tau);
    out->set_max_step_s(v.max_step);
    out->set_wall_seconds(v.wall_seconds);
    out->set_threads(static_cast<uint32_t>(v.threads));
    out->set_note(v.note);
    for (const VerifyCase& c : v.cases) {
      v1::VerifyCase* o = out->add_cases();
      o->set_policy(c.policy);
      o->set_wind(c.wind);
      o->set_viable_starts(static_cast<uint64_t>(c.viable_starts));
      o->set_leaks(static_cast<uint64_t>(c.leaks));
      o->set_leak_upper95(c.leak_upper95);
      o->set_first_leak_s(c.first_leak_s);
      o->set_nonviable_starts(static_cast<uint64_t>(c.nonviable_starts));
      o->set_tightness_driven_out(static_cast<uint64_t>(c.driven_out));
    }
  }
  return grpc::Status::OK;
}

namespace {
// Rollout's bounds on one call's work (kernel_service.proto, RolloutRequest).
constexpr double kMaxRolloutHorizon = 3600;  // s
constexpr double kMaxRolloutDecisions = 20000;
constexpr int64_t kMaxRolloutSteps = 200000;
}  // namespace

grpc::Status KernelServiceImpl::Rollout(const Call& call, const v1::RolloutRequest* request,
                                        v1::RolloutResponse* response) {
  absl::StatusOr<std::shared_ptr<const LoadedKernel>> lk =
      Lookup(*store_, request->kernel(), "kernel");
  if (!lk.ok()) return ToGrpc(lk.status());
  const LoadedKernel& l = **lk;
  const Kernel& k = l.kernel;
  const int dims = k.grid.dims();
  if (absl::Status s = CheckState(request->start(), dims, "start", request->kernel()); !s.ok()) {
    return ToGrpc(s);
  }
  auto invalid = [](const std::string& m) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, m);
  };
  const double horizon = request->horizon_s();
  if (!(horizon > 0) || !(horizon <= kMaxRolloutHorizon)) {
    return invalid(
        absl::StrCat("horizon_s: must be in (0, ", kMaxRolloutHorizon, "] s, got ", horizon));
  }
  RolloutOptions o;
  if (request->has_policy()) {
    absl::StatusOr<FeedbackPolicy> p = FeedbackPolicyFromProto(request->policy());
    if (!p.ok()) return ToGrpc(p.status());
    o.policy = *std::move(p);
  }
  o.horizon = horizon;
  o.tau = request->tau_s();
  const double tau = DecisionInterval(k, o.policy, o.tau);
  if (!(tau > 0) || !std::isfinite(tau)) {
    return invalid(absl::StrCat("tau_s: must be a finite number > 0 (s), got ", tau));
  }
  if (horizon / tau > kMaxRolloutDecisions) {
    return invalid(absl::StrCat("horizon_s / tau_s: ", horizon / tau, " decisions, at most ",
                                kMaxRolloutDecisions));
  }
  const double max_step = request->max_step_s() == 0 ? 0.01 : request->max_step_s();
  if (!(max_step > 0) || !std::isfinite(max_step)) {
    return invalid(absl::StrCat("max_step_s: must be > 0 (s), got ", request->max_step_s()));
  }
  o.max_step = max_step;
  o.max_steps = kMaxRolloutSteps;
  switch (request->wind()) {
    case v1::WIND_STRATEGY_UNSPECIFIED:
    case v1::WIND_ADVERSARY:
      o.wind.kind = WindKind::kAdversary;
      break;
    case v1::WIND_HELD_VERTEX:
      o.wind.kind = WindKind::kHeldVertex;
      break;
    case v1::WIND_RANDOM_VERTICES:
      o.wind.kind = WindKind::kRandomVertices;
      break;
    case v1::WIND_NONE:
      o.wind.kind = WindKind::kNone;
      break;
    default:
      return invalid(absl::StrCat("wind: unknown value ", static_cast<int>(request->wind())));
  }
  if (o.wind.kind == WindKind::kHeldVertex &&
      request->vertex() >= static_cast<uint64_t>(k.disturbances.size())) {
    return invalid(
        absl::StrCat("vertex: must be below ", k.disturbances.size(), ", got ", request->vertex()));
  }
  o.wind.vertex = static_cast<int64_t>(request->vertex());
  o.wind.seed = request->seed();
  o.wind.mean_hold = request->mean_hold_s() == 0 ? 1.0 : request->mean_hold_s();
  o.cancelled = [&call] { return call.IsCancelled(); };
  absl::StatusOr<viab::Rollout> r = Fly(k, *l.model, request->start().x(), o);
  if (!r.ok()) {
    if (r.status().code() == absl::StatusCode::kCancelled) return Stopped(call);
    return ToGrpc(r.status());
  }
  response->set_kernel(l.name);
  FillLayout(k, response->mutable_axes(), response->mutable_controls(),
             response->mutable_disturbances());
  response->set_tau_s(r->tau);
  response->set_horizon_s(horizon);
  for (const RolloutSample& x : r->samples) {
    v1::RolloutSample* out = response->add_samples();
    out->set_time_s(x.time);
    out->mutable_state()->Add(x.state.begin(), x.state.end());
    out->mutable_command()->Add(x.command.begin(), x.command.end());
    out->mutable_wind()->Add(x.wind.begin(), x.wind.end());
    out->set_value(x.value);
  }
  response->set_left_box(r->exit.left);
  if (r->exit.left) {
    response->set_exit_axis(k.grid.axis(r->exit.axis).name);
    response->set_exit_side(r->exit.upper ? "upper" : "lower");
    response->set_exit_time_s(r->exit.time);
  }
  response->set_decisions(static_cast<uint64_t>(r->decisions));
  response->set_rk4_steps(static_cast<uint64_t>(r->steps));
  return grpc::Status::OK;
}

grpc::Status KernelServiceImpl::DeleteKernel(const Call& call,
                                             const v1::DeleteKernelRequest* request,
                                             v1::DeleteKernelResponse*) {
  const Authorizer::Result auth = auth_->Check(call);
  grpc::Status result = auth.status;
  if (result.ok()) {
    result = request->name().empty()
                 ? grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "name: required")
                 : ToGrpc(store_->Delete(request->name()));
  }
  Audit(call, "viab.v1.KernelService/DeleteKernel", auth, request->name(), "", result);
  return result;
}

grpc::Status KernelServiceImpl::Value(const Call& call, const v1::ValueRequest* request,
                                      v1::ValueResponse* response) {
  absl::StatusOr<std::shared_ptr<const LoadedKernel>> lk =
      Lookup(*store_, request->kernel(), "kernel");
  if (!lk.ok()) return ToGrpc(lk.status());
  if (absl::Status s = CheckBatch(request->states_size(), max_batch_, "states"); !s.ok()) {
    return ToGrpc(s);
  }
  const Kernel& k = (*lk)->kernel;
  const int dims = k.grid.dims();
  // Validate the whole batch first: a bad state fails the call before any work.
  for (int i = 0; i < request->states_size(); ++i) {
    absl::Status s =
        CheckState(request->states(i), dims, absl::StrCat("states[", i, "]"), request->kernel());
    if (!s.ok()) return ToGrpc(s);
  }
  response->mutable_values()->Reserve(request->states_size());
  for (int i = 0; i < request->states_size(); ++i) {
    if (i % kCancelCheckEvery == kCancelCheckEvery - 1 && call.IsCancelled()) {
      return Stopped(call);
    }
    response->add_values(k.Value(request->states(i).x()));
  }
  return grpc::Status::OK;
}

absl::Status KernelServiceImpl::DoFeedback(const Call& call, const v1::FeedbackRequest& request,
                                           v1::FeedbackResponse* response) const {
  ASSIGN_OR_RETURN(std::shared_ptr<const LoadedKernel> lk,
                   Lookup(*store_, request.kernel(), "kernel"));
  if (absl::Status s = CheckBatch(request.queries_size(), max_batch_, "queries"); !s.ok()) {
    return s;
  }
  const LoadedKernel& l = *lk;
  const int dims = l.kernel.grid.dims();
  response->set_tag(request.tag());
  // The whole batch is read and checked first (a bad query fails the call before any work),
  // and its work is bounded: per query by ComputeFeedback, per call here.
  struct Query {
    std::optional<CandidateSet> u, v;
    std::optional<FeedbackPolicy> policy;
  };
  std::vector<Query> queries(static_cast<size_t>(request.queries_size()));
  int64_t work = 0;
  for (int i = 0; i < request.queries_size(); ++i) {
    const v1::FeedbackQuery& q = request.queries(i);
    Query& parsed = queries[static_cast<size_t>(i)];
    const std::string field = absl::StrCat("queries[", i, "]");
    if (absl::Status s = CheckState(q.state(), dims, field + ".state", request.kernel()); !s.ok()) {
      return s;
    }
    if (!(q.tau() > 0) || !std::isfinite(q.tau())) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".tau: must be a finite number > 0 (s), got ", q.tau()));
    }
    ASSIGN_OR_RETURN(parsed.u,
                     ReadCandidates(q.controls(), l.model->controls(), field + ".controls"));
    ASSIGN_OR_RETURN(parsed.v, ReadCandidates(q.disturbances(), l.model->disturbances(),
                                              field + ".disturbances"));
    if (q.has_policy()) {
      absl::StatusOr<FeedbackPolicy> p = FeedbackPolicyFromProto(q.policy());
      if (!p.ok()) {
        return absl::Status(p.status().code(), absl::StrCat(field, ".", p.status().message()));
      }
      parsed.policy = *std::move(p);
    }
    static const FeedbackPolicy kPlain;
    work += std::min(kMaxFeedbackEvaluations,
                     FeedbackWork(parsed.u ? *parsed.u : l.kernel.controls,
                                  parsed.v ? *parsed.v : l.kernel.disturbances,
                                  parsed.policy ? *parsed.policy : kPlain, q.tau()));
    if (work > kMaxFeedbackCallEvaluations) {
      return absl::InvalidArgumentError(
          absl::StrCat("queries: the first ", i + 1, " queries need ", work,
                       " model evaluations, over the limit of ", kMaxFeedbackCallEvaluations,
                       " for one call (split the batch, or shorten policy.lookahead_s)"));
    }
  }
  // The call's cancellation and deadline, polled inside each decision: a client that gave up
  // must not keep a core busy.
  const FeedbackStop stop = [&call] { return call.IsCancelled() || call.DeadlinePassed(); };
  for (int i = 0; i < request.queries_size(); ++i) {
    if (stop()) return absl::CancelledError("call cancelled");
    const v1::FeedbackQuery& q = request.queries(i);
    const Query& parsed = queries[static_cast<size_t>(i)];
    const std::string field = absl::StrCat("queries[", i, "]");
    absl::StatusOr<FeedbackResult> r = ComputeFeedback(
        l.kernel, *l.model, q.state().x(), q.tau(), parsed.u ? &*parsed.u : nullptr,
        parsed.v ? &*parsed.v : nullptr, parsed.policy ? &*parsed.policy : nullptr, stop);
    if (!r.ok()) {
      return absl::Status(r.status().code(), absl::StrCat(field, ".", r.status().message()));
    }
    v1::FeedbackResult* out = response->add_results();
    out->mutable_u()->Add(r->u.begin(), r->u.end());
    out->mutable_v()->Add(r->v.begin(), r->v.end());
    out->set_value(r->value);
    out->set_minmax(r->minmax);
    out->set_maxmin(r->maxmin);
    out->set_lookahead_max(r->lookahead_max);
    out->set_tied_controls(static_cast<uint32_t>(r->tied_controls));
    out->set_overriding(r->overriding);
  }
  return absl::OkStatus();
}

grpc::Status KernelServiceImpl::Feedback(const Call& call, const v1::FeedbackRequest* request,
                                         v1::FeedbackResponse* response) {
  absl::Status s = DoFeedback(call, *request, response);
  if (s.code() == absl::StatusCode::kCancelled) return Stopped(call);
  return ToGrpc(s);
}

grpc::Status KernelServiceImpl::FeedbackStream(
    const Call& call, const std::function<bool(v1::FeedbackRequest*)>& read,
    const Writer<v1::FeedbackResponse>& write) {
  v1::FeedbackRequest request;
  while (read(&request)) {
    v1::FeedbackResponse response;
    absl::Status s = DoFeedback(call, request, &response);
    if (s.code() == absl::StatusCode::kCancelled) return Stopped(call);
    if (!s.ok()) {
      // A bad request is answered, not fatal: a simulator's loop keeps its stream (a NaN
      // state in one step must not cost it the next), the responses stay one to one with the
      // requests, and the tag in the answer and the message says which one failed.
      response.Clear();
      response.set_tag(request.tag());
      response.mutable_error()->set_code(static_cast<int>(s.code()));
      response.mutable_error()->set_message(
          absl::StrCat("request tag ", request.tag(), ": ", s.message()));
    }
    if (!write(response)) break;
  }
  if (call.IsCancelled()) return Stopped(call);
  return grpc::Status::OK;
}

grpc::Status KernelServiceImpl::GetSlice(const Call&, const v1::GetSliceRequest* request,
                                         v1::SliceResponse* response) {
  absl::StatusOr<std::shared_ptr<const LoadedKernel>> lk =
      Lookup(*store_, request->kernel(), "kernel");
  if (!lk.ok()) return ToGrpc(lk.status());
  std::map<std::string, double> fixed;
  for (const auto& [name, value] : request->at()) {
    if (!std::isfinite(value)) {
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                          absl::StrCat("at[", base::Echo(name), "]: must be finite"));
    }
    fixed[name] = value;
  }
  absl::StatusOr<Slice> slice =
      ExtractSlice((*lk)->kernel, request->x_axis(), request->y_axis(), fixed);
  if (!slice.ok()) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, std::string(slice.status().message()));
  }
  const Grid& g = (*lk)->kernel.grid;
  response->set_x_axis(g.axis(slice->x_axis).name);
  response->set_y_axis(g.axis(slice->y_axis).name);
  response->mutable_x()->Add(slice->x.begin(), slice->x.end());
  response->mutable_y()->Add(slice->y.begin(), slice->y.end());
  response->mutable_values()->Add(slice->values.begin(), slice->values.end());
  response->mutable_fixed()->Add(slice->fixed.begin(), slice->fixed.end());
  return grpc::Status::OK;
}

grpc::Status KernelServiceImpl::Download(const Call& call, const v1::DownloadRequest* request,
                                         const Writer<v1::DownloadChunk>& write) {
  absl::StatusOr<std::shared_ptr<const LoadedKernel>> lk =
      Lookup(*store_, request->kernel(), "kernel");
  if (!lk.ok()) return ToGrpc(lk.status());
  uint32_t chunk = request->chunk_bytes() == 0 ? (1u << 20) : request->chunk_bytes();
  if (chunk > (4u << 20)) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                        absl::StrCat("chunk_bytes: at most ", 4u << 20, ", got ", chunk));
  }
  // The open file keeps its content even if the kernel is replaced (rename) or deleted
  // (unlink) meanwhile, so a download is always one consistent file. Its bytes are checked
  // against the file's own checksum before the first one is sent and again on the way (the
  // last chunk waits for it): a file damaged on disk after it was loaded is DATA_LOSS, never
  // a download that only fails when opened.
  absl::StatusOr<SealedFile> file = SealedFile::Open((*lk)->path);
  if (!file.ok()) {
    return ToGrpc(absl::Status(file.status().code(),
                               absl::StrCat("kernel '", request->kernel(),
                                            "': ", store_->Redact(file.status().message()))));
  }
  const auto stop = [&call] { return call.IsCancelled(); };
  absl::Status s = file->Verify(stop);
  if (s.ok()) {
    const uint64_t total = file->size();
    s = file->Send(
        chunk,
        [&](uint64_t offset, const std::string& data) {
          v1::DownloadChunk c;
          c.set_offset(offset);
          c.set_data(data);
          c.set_total_bytes(total);
          return write(c);
        },
        stop);
  }
  if (s.code() == absl::StatusCode::kCancelled) return Stopped(call);
  return ToGrpc(absl::Status(s.code(), store_->Redact(s.message())));
}

// SolveService.

grpc::Status SolveServiceImpl::SubmitSolve(const Call& call, const v1::SubmitSolveRequest* request,
                                           v1::Job* job) {
  const Authorizer::Result auth = auth_->Check(call);
  grpc::Status result = auth.status;
  if (result.ok() && !request->has_spec()) {
    result = grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "spec: required");
  }
  if (result.ok()) {
    absl::StatusOr<v1::Job> j = manager_->Submit(request->spec(), request->name());
    if (j.ok()) {
      *job = *std::move(j);
    } else {
      result = ToGrpc(j.status());
    }
  }
  Audit(call, "viab.v1.SolveService/SubmitSolve", auth, result.ok() ? job->name() : request->name(),
        result.ok() ? job->id() : "", result);
  return result;
}

grpc::Status SolveServiceImpl::GetJob(const Call&, const v1::GetJobRequest* request, v1::Job* job) {
  absl::StatusOr<v1::Job> j = manager_->Get(request->id());
  if (!j.ok()) return ToGrpc(j.status());
  *job = *std::move(j);
  return grpc::Status::OK;
}

grpc::Status SolveServiceImpl::WatchJob(const Call& call, const v1::GetJobRequest* request,
                                        const Writer<v1::Job>& write) {
  uint64_t version = ~uint64_t{0};  // matches no job version: the first wait returns at once
  for (;;) {
    const uint64_t before = version;
    // Short waits, so that a cancelled call, a passed deadline or a drain is seen promptly.
    absl::StatusOr<v1::Job> job = manager_->WaitForChange(
        request->id(), &version, std::chrono::steady_clock::now() + std::chrono::milliseconds(250));
    if (!job.ok()) return ToGrpc(job.status());
    if (call.IsCancelled()) return Stopped(call);
    if (version != before || IsFinal(job->state())) {
      if (!write(*job)) return Stopped(call);
      if (IsFinal(job->state())) return grpc::Status::OK;
    }
    if (stopping_->load()) {
      return grpc::Status(grpc::StatusCode::UNAVAILABLE,
                          "the server is shutting down; the job resumes when it restarts");
    }
  }
}

grpc::Status SolveServiceImpl::CancelJob(const Call& call, const v1::CancelJobRequest* request,
                                         v1::Job* job) {
  const Authorizer::Result auth = auth_->Check(call);
  grpc::Status result = auth.status;
  if (result.ok()) {
    absl::StatusOr<v1::Job> j = manager_->Cancel(request->id());
    if (j.ok()) {
      *job = *std::move(j);
    } else {
      result = ToGrpc(j.status());
    }
  }
  Audit(call, "viab.v1.SolveService/CancelJob", auth, result.ok() ? job->name() : "", request->id(),
        result);
  return result;
}

grpc::Status SolveServiceImpl::ListJobs(const Call&, const v1::ListJobsRequest* request,
                                        v1::ListJobsResponse* response) {
  absl::StatusOr<v1::ListJobsResponse> page =
      manager_->ListPage(request->page_size(), request->page_token());
  if (!page.ok()) return ToGrpc(page.status());
  *response = *std::move(page);
  return grpc::Status::OK;
}

grpc::Status SolveServiceImpl::DeleteJob(const Call& call, const v1::DeleteJobRequest* request,
                                         v1::DeleteJobResponse*) {
  const Authorizer::Result auth = auth_->Check(call);
  grpc::Status result = auth.status;
  if (result.ok()) {
    result = request->id().empty()
                 ? grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "id: required")
                 : ToGrpc(manager_->Delete(request->id()));
  }
  Audit(call, "viab.v1.SolveService/DeleteJob", auth, "", base::Echo(request->id()), result);
  return result;
}

// Health.

namespace {
using grpc::health::v1::HealthCheckResponse;

bool KnownService(const std::string& s) {
  return s.empty() || s == "viab.v1.KernelService" || s == "viab.v1.SolveService";
}
}  // namespace

grpc::Status HealthServiceImpl::Check(const Call&,
                                      const grpc::health::v1::HealthCheckRequest* request,
                                      HealthCheckResponse* response) {
  if (!KnownService(request->service())) {
    return grpc::Status(grpc::StatusCode::NOT_FOUND,
                        absl::StrCat("service '", base::Echo(request->service()), "': unknown"));
  }
  response->set_status(stopping_->load() ? HealthCheckResponse::NOT_SERVING
                                         : HealthCheckResponse::SERVING);
  return grpc::Status::OK;
}

grpc::Status HealthServiceImpl::Watch(const Call& call,
                                      const grpc::health::v1::HealthCheckRequest* request,
                                      const Writer<HealthCheckResponse>& write) {
  HealthCheckResponse::ServingStatus last = HealthCheckResponse::UNKNOWN;
  while (!call.IsCancelled()) {
    HealthCheckResponse::ServingStatus now = !KnownService(request->service())
                                                 ? HealthCheckResponse::SERVICE_UNKNOWN
                                             : stopping_->load() ? HealthCheckResponse::NOT_SERVING
                                                                 : HealthCheckResponse::SERVING;
    if (now != last) {
      HealthCheckResponse r;
      r.set_status(now);
      if (!write(r)) break;
      last = now;
    }
    if (now == HealthCheckResponse::NOT_SERVING) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return grpc::Status::OK;
}

}  // namespace viab::server
