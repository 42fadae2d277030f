// viabctl: the command-line client of viabd. Human output by default, --json for scripts;
// an error prints its gRPC code and message and exits 1 (2 for a usage error found here).
//
//   viabctl [--server HOST:PORT] [--token T] [--json] COMMAND ...
//     health | kernels | info NAME | delete NAME
//     value NAME --at AXIS=V ... | feedback NAME --at AXIS=V ... [--tau S]
//     slice NAME --x AXIS --y AXIS [--at AXIS=V ...] --png OUT | download NAME -o FILE
//     solve SPEC.json [--name N] [--wait] | jobs | job ID | watch ID | cancel ID |
//     delete-job ID
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>

#include "CLI/CLI.hpp"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "base/axis_value.h"
#include "base/file.h"
#include "base/status_macros.h"
#include "client/viab_client.h"
#include "google/protobuf/util/json_util.h"
#include "plot/plot.h"

namespace viab::client {
namespace {

bool g_json = false;

int Fail(const absl::Status& s) {
  std::fprintf(stderr, "viabctl: error: %s: %s\n", absl::StatusCodeToString(s.code()).c_str(),
               std::string(s.message()).c_str());
  return s.code() == absl::StatusCode::kInvalidArgument && s.message().find("--") == 0 ? 2 : 1;
}

std::string ToJson(const google::protobuf::Message& m) {
  std::string out;
  google::protobuf::util::JsonPrintOptions o;
  o.add_whitespace = false;
  o.preserve_proto_field_names = true;
  o.always_print_primitive_fields = true;
  (void)google::protobuf::util::MessageToJsonString(m, &out, o);
  return out;
}

// --at's items by axis; an error names the flag as well as the item, so that Fail reads it as a
// usage error (exit 2).
absl::StatusOr<std::map<std::string, double>> ParseAt(const std::vector<std::string>& at) {
  absl::StatusOr<std::map<std::string, double>> m = base::ParseAxisValues(at);
  if (!m.ok()) return absl::InvalidArgumentError(absl::StrCat("--at ", m.status().message()));
  return m;
}

// The state from --at, every axis required (a typo must not pick a default).
absl::StatusOr<std::vector<double>> StateFromAt(const v1::KernelInfo& info,
                                                const std::vector<std::string>& at) {
  ASSIGN_OR_RETURN(auto m, ParseAt(at));
  std::vector<double> x;
  for (const v1::AxisInfo& a : info.axes()) {
    auto it = m.find(a.name());
    if (it == m.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat("--at: axis '", a.name(), "' [", a.unit(), "] not given"));
    }
    x.push_back(it->second);
    m.erase(it);
  }
  if (!m.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("--at: kernel '", info.name(), "' has no axis '", m.begin()->first, "'"));
  }
  return x;
}

const char* StateName(v1::JobState s) {
  switch (s) {
    case v1::QUEUED:
      return "QUEUED";
    case v1::RUNNING:
      return "RUNNING";
    case v1::SUCCEEDED:
      return "SUCCEEDED";
    case v1::FAILED:
      return "FAILED";
    case v1::CANCELLED:
      return "CANCELLED";
    default:
      return "?";
  }
}

std::string JobLine(const v1::Job& j) {
  const v1::JobProgress& p = j.progress();
  std::string line = absl::StrFormat("job %s  %-9s  %s  iteration %d  residual %.3e  kernel %.2f%%",
                                     j.id(), StateName(j.state()), j.name(), p.iteration(),
                                     p.residual(), 100 * p.kernel_fraction());
  if (j.state() == v1::RUNNING && p.eta_seconds() >= 0) {
    absl::StrAppend(&line, absl::StrFormat("  ETA %.0f s", p.eta_seconds()));
  }
  if (!j.error().empty()) absl::StrAppend(&line, "  (", j.error(), ")");
  return line;
}

void PrintInfo(const v1::KernelInfo& k) {
  std::printf("kernel     %s: %s (model %s)%s\n", k.name().c_str(), k.title().c_str(),
              k.model().c_str(), k.complete() ? "" : "  [CHECKPOINT: incomplete]");
  std::printf("grid       %llu nodes, file %llu bytes\n",
              static_cast<unsigned long long>(k.nodes()),
              static_cast<unsigned long long>(k.file_bytes()));
  for (const v1::AxisInfo& a : k.axes()) {
    std::printf("  %-12s [%g, %g] %s, %u nodes\n", a.name().c_str(), a.lower(), a.upper(),
                a.unit().c_str(), a.nodes());
  }
  for (auto [label, set] :
       {std::pair{"controls", &k.controls()}, std::pair{"disturbances", &k.disturbances()}}) {
    std::printf("%s\n", label);
    for (const v1::CandidateValues& c : *set) {
      std::string vals;
      for (double v : c.values()) {
        absl::StrAppend(&vals, vals.empty() ? "" : ", ");
        // NaN marks a hold candidate (solver/sets.h).
        absl::StrAppend(&vals, std::isnan(v) ? std::string("hold") : absl::StrCat(v));
      }
      std::printf("  %-12s {%s} %s\n", c.name().c_str(), vals.c_str(), c.unit().c_str());
    }
  }
  const v1::SolverStats& s = k.stats();
  std::printf("algorithm  %s, soundness %s%s%s\n",
              s.algorithm().empty() ? "upwind" : s.algorithm().c_str(),
              s.soundness().empty() ? "none" : s.soundness().c_str(),
              s.bounds().empty() ? "" : ", bounds ", s.bounds().c_str());
  if (!s.soundness_note().empty()) std::printf("           (%s)\n", s.soundness_note().c_str());
  std::printf("solver     %s, %s, %llu iterations, stopped: %s, residual %.3e\n",
              s.scheme().c_str(), s.time_step().c_str(),
              static_cast<unsigned long long>(s.iterations()), s.stop_reason().c_str(),
              s.residual());
  if (!s.acceleration().empty() && s.acceleration() != "none") {
    std::printf("accelerate %s: %llu jumps kept, %llu undone\n", s.acceleration().c_str(),
                static_cast<unsigned long long>(s.extrapolation_jumps()),
                static_cast<unsigned long long>(s.extrapolation_undone()));
  }
  std::printf("kernel     %.3f%% of the grid, V in [%.4g, %.4g], %.2f s wall\n",
              100 * s.kernel_fraction(), k.value_min(), k.value_max(), s.wall_seconds());
  if (k.parts_size() > 0) {
    std::printf("parts      %d, V the largest of their values\n", k.parts_size());
    for (int i = 0; i < k.parts_size(); ++i) {
      const v1::KernelPartInfo& p = k.parts(i);
      std::string axes;
      for (const v1::AxisInfo& a : p.axes()) {
        absl::StrAppend(
            &axes, axes.empty() ? "" : " x ",
            absl::StrFormat("%s [%g, %g] %u", a.name(), a.lower(), a.upper(), a.nodes()));
      }
      std::printf("  [%d] %s: model %s on %s = %llu nodes; %s, soundness %s, %.3f%% viable\n", i,
                  p.title().empty() ? "-" : p.title().c_str(), p.model().c_str(), axes.c_str(),
                  static_cast<unsigned long long>(p.nodes()), p.stats().algorithm().c_str(),
                  p.stats().soundness().c_str(), 100 * p.stats().kernel_fraction());
    }
  }
  if (k.has_verification()) {
    const v1::Verification& v = k.verification();
    // The starts actually flown per class (a class with no node has none), as viabsolve info.
    const bool cases = v.cases_size() > 0;
    std::printf("verify     %llu viable + %llu non-viable starts, %g s, tau %.4g s, seed %llu\n",
                static_cast<unsigned long long>(cases ? v.cases(0).viable_starts() : 0),
                static_cast<unsigned long long>(cases ? v.cases(0).nonviable_starts() : 0),
                v.horizon_s(), v.tau_s(), static_cast<unsigned long long>(v.seed()));
    for (const v1::VerifyCase& c : v.cases()) {
      std::printf("  %-10s %-11s leak %llu of %llu (upper95 %.3f%%), driven out %llu of %llu\n",
                  c.policy().c_str(), c.wind().c_str(), static_cast<unsigned long long>(c.leaks()),
                  static_cast<unsigned long long>(c.viable_starts()), 100 * c.leak_upper95(),
                  static_cast<unsigned long long>(c.tightness_driven_out()),
                  static_cast<unsigned long long>(c.nonviable_starts()));
    }
    if (!v.note().empty()) std::printf("  (%s)\n", v.note().c_str());
  }
}

// One line, redrawn in place on a terminal; one plain line per update otherwise (a log).
class JobProgressView {
 public:
  JobProgressView() : tty_(isatty(fileno(stderr))) {}
  void Update(const v1::Job& j) {
    const v1::JobProgress& p = j.progress();
    if (tty_) {
      const double f = p.fraction_done() >= 0 ? p.fraction_done() : 0;
      const int width = 30, filled = static_cast<int>(std::lround(f * width));
      std::string bar(filled, '#');
      bar.resize(width, '-');
      std::fprintf(stderr, "\r[%s] %-9s it %llu  res %.2e  kernel %.2f%%  ETA %s   ", bar.c_str(),
                   StateName(j.state()), static_cast<unsigned long long>(p.iteration()),
                   p.residual(), 100 * p.kernel_fraction(),
                   p.eta_seconds() >= 0 ? absl::StrFormat("%.0f s", p.eta_seconds()).c_str() : "?");
      std::fflush(stderr);
      dirty_ = true;
    } else {
      // The final state is the caller's one line on stdout.
      if (j.state() == v1::SUCCEEDED || j.state() == v1::FAILED || j.state() == v1::CANCELLED) {
        return;
      }
      auto now = std::chrono::steady_clock::now();
      if (now - last_ < std::chrono::seconds(1) && j.state() == last_state_) return;
      last_ = now;
      last_state_ = j.state();
      std::fprintf(stderr, "%s\n", JobLine(j).c_str());
    }
  }
  void Finish() {
    if (dirty_) std::fprintf(stderr, "\n");
  }

 private:
  bool tty_;
  bool dirty_ = false;
  std::chrono::steady_clock::time_point last_{};
  v1::JobState last_state_ = v1::JOB_STATE_UNSPECIFIED;
};

// A failed watch is an error (exit 1 through Fail); a job that ends other than SUCCEEDED is a
// normal answer that still exits 1, so that a script's `solve --wait` can test the outcome.
absl::StatusOr<int> WatchUntilDone(ViabClient& c, const std::string& id) {
  JobProgressView view;
  absl::StatusOr<v1::Job> last = c.WatchJob(id, [&](const v1::Job& j) {
    if (g_json) {
      std::printf("%s\n", ToJson(j).c_str());
      std::fflush(stdout);
    } else {
      view.Update(j);
    }
  });
  // The progress line ends before anything else is printed, the error included.
  view.Finish();
  RETURN_IF_ERROR(last.status());
  if (!g_json) std::printf("%s\n", JobLine(*last).c_str());
  return last->state() == v1::SUCCEEDED ? 0 : 1;
}

// Every flag's target. A run parses one subcommand, so subcommands that take the same thing
// (a kernel name, a job id, --at) share one field.
struct CliOptions {
  ClientOptions client;
  std::string name, x_axis, y_axis, out, id, spec_path, job_name;
  std::vector<std::string> at;
  double tau = 0.1;
  bool wait = false;
  // feedback's policy flags (FeedbackQueryFromFlags).
  std::string rule = "plain";
  double lookahead = 0, screen_tolerance = 0, tie_tolerance = 0;
  std::vector<double> nominal, extra_disturbance;
  bool overriding = false;
  bool least_energy_change = false, lookahead_extra_only = false;
  // rollout's flight.
  double horizon = 10, max_step = 0, mean_hold = 0;
  std::string wind = "adversary";
  uint64_t vertex = 0, seed = 1;
};

// The subcommands, kept to ask which one was parsed.
struct Subcommands {
  CLI::App *health, *kernels, *info, *del, *value, *feedback, *slice, *download, *solve, *jobs,
      *job, *watch, *cancel, *delete_job, *rollout;
};

// The flags before the subcommand: how to reach the server, and the output form.
void DeclareGlobalFlags(CLI::App& app, CliOptions& o) {
  app.require_subcommand(1);
  // A global flag may also follow the subcommand ("viabctl kernels --json").
  app.fallthrough();
  app.add_option("--server", o.client.target, "viabd address")->capture_default_str();
  app.add_option("--token", o.client.token, "bearer token (submit, cancel, delete)")
      ->envname("VIAB_TOKEN");
  app.add_flag("--tls", o.client.tls, "use TLS");
  app.add_option("--tls-ca", o.client.tls_ca_file, "CA certificate to trust (PEM)");
  app.add_option("--timeout", o.client.timeout_seconds, "seconds per call (0: none)")
      ->capture_default_str();
  app.add_flag("--json", g_json, "machine-readable output");
}

// feedback takes value's state, then --tau and the policy flags that FeedbackQueryFromFlags
// reads.
void DeclareFeedbackFlags(CLI::App& feedback, CliOptions& o) {
  feedback.add_option("name", o.name)->required();
  feedback.add_option("--at", o.at, "AXIS=VALUE, every axis, in its unit")->required();
  feedback.add_option("--tau", o.tau, "extrapolation step, s")->capture_default_str();
  feedback
      .add_option("--rule", o.rule,
                  "plain (eqs. 12/13) | lookahead (ties by a look-ahead) | safety-filter | "
                  "certified (INNER kernels: INNER's strategy)")
      ->capture_default_str();
  feedback.add_option("--lookahead", o.lookahead, "look-ahead, s (lookahead, safety-filter)");
  feedback.add_option("--screen-tolerance", o.screen_tolerance,
                      "V units: candidates this close to eq. (12)'s min-max are ranked");
  feedback.add_option("--tie-tolerance", o.tie_tolerance, "V units: look-ahead ties");
  feedback.add_option(
      "--nominal", o.nominal,
      "safety-filter: the nominal command; lookahead: the tie-break's target (one value per "
      "control, in its unit)");
  feedback.add_option("--overriding", o.overriding,
                      "safety-filter: the previous answer overrode (the hysteresis)");
  feedback.add_option("--extra-disturbance", o.extra_disturbance,
                      "one disturbance more for eq. (12), one value per component");
  feedback.add_flag("--least-energy-change", o.least_energy_change,
                    "lookahead: what the look-ahead leaves tied goes to the least change of the "
                    "model's energy");
  feedback.add_flag("--lookahead-extra-only", o.lookahead_extra_only,
                    "lookahead, safety-filter: rank under --extra-disturbance alone");
}

// A subcommand whose one positional argument (a kernel name or a job id) is required.
CLI::App* AddSubcommandOn(CLI::App& app, const char* name, const char* help, const char* what,
                          std::string& value) {
  CLI::App* sub = app.add_subcommand(name, help);
  sub->add_option(what, value)->required();
  return sub;
}

// The whole command line; the declaration order is the order --help lists them in.
Subcommands DeclareCli(CLI::App& app, CliOptions& o) {
  DeclareGlobalFlags(app, o);
  Subcommands cmd;
  cmd.health = app.add_subcommand("health", "is the server serving?");
  cmd.kernels = app.add_subcommand("kernels", "list the kernels");
  cmd.info = AddSubcommandOn(app, "info", "a kernel's metadata", "name", o.name);
  cmd.del = AddSubcommandOn(app, "delete", "delete a kernel (token)", "name", o.name);
  cmd.value = AddSubcommandOn(app, "value", "V at one state", "name", o.name);
  cmd.value->add_option("--at", o.at, "AXIS=VALUE, every axis, in its unit")->required();
  cmd.feedback = app.add_subcommand("feedback", "u*, v* of eqs. (12)/(13) at one state");
  DeclareFeedbackFlags(*cmd.feedback, o);
  cmd.slice = AddSubcommandOn(app, "slice", "a 2-D slice as PNG", "name", o.name);
  cmd.slice->add_option("--x", o.x_axis)->required();
  cmd.slice->add_option("--y", o.y_axis)->required();
  cmd.slice->add_option("--at", o.at, "AXIS=VALUE for a fixed axis (default: its middle)");
  cmd.slice->add_option("--png", o.out, "PNG file")->required();
  cmd.download = AddSubcommandOn(app, "download", "fetch the kernel file", "name", o.name);
  cmd.download->add_option("-o,--output", o.out, "file to write")->required();
  cmd.rollout = app.add_subcommand(
      "rollout", "fly the kernel's model from a state under a policy against a wind");
  DeclareFeedbackFlags(*cmd.rollout, o);
  cmd.rollout->add_option("--horizon", o.horizon, "seconds flown")->capture_default_str();
  cmd.rollout
      ->add_option("--wind", o.wind,
                   "adversary (eq. 13) | vertex (--vertex held) | random (Exp holds) | none")
      ->capture_default_str();
  cmd.rollout->add_option("--vertex", o.vertex, "vertex: the disturbance candidate combination");
  cmd.rollout->add_option("--seed", o.seed, "random: the seed")->capture_default_str();
  cmd.rollout->add_option("--mean-hold", o.mean_hold, "random: mean hold, s (0: 1 s)");
  cmd.rollout->add_option("--max-step", o.max_step, "RK4 step at most, s (0: 0.01 s)");
  cmd.solve = app.add_subcommand("solve", "submit a problem spec (token)");
  cmd.solve->add_option("spec", o.spec_path, "problem spec (JSON)")->required();
  cmd.solve->add_option("--name", o.job_name, "kernel name in the store (default job-ID)");
  cmd.solve->add_flag("--wait", o.wait, "follow the job until it ends");
  cmd.jobs = app.add_subcommand("jobs", "list the jobs");
  cmd.job = AddSubcommandOn(app, "job", "one job", "id", o.id);
  cmd.watch = AddSubcommandOn(app, "watch", "follow a job until it ends", "id", o.id);
  cmd.cancel = AddSubcommandOn(app, "cancel", "cancel a job (token)", "id", o.id);
  cmd.delete_job = AddSubcommandOn(app, "delete-job",
                                   "remove a finished job from the job table (token; its kernel "
                                   "stays)",
                                   "id", o.id);
  return cmd;
}

// Exit 1 when the server answers but is not SERVING: a probe's answer, not an error.
absl::StatusOr<int> RunHealth(ViabClient& c) {
  ASSIGN_OR_RETURN(std::string s, c.Health());
  std::printf(g_json ? "{\"status\": \"%s\"}\n" : "%s\n", s.c_str());
  return s == "SERVING" ? 0 : 1;
}

// kernels, info and delete: the store.
absl::StatusOr<int> RunKernelCommand(ViabClient& c, const Subcommands& cmd, const CliOptions& o) {
  if (cmd.kernels->parsed()) {
    ASSIGN_OR_RETURN(auto list, c.ListKernels());
    if (g_json) {
      // The server's own response message, so that the JSON is the API's.
      v1::ListKernelsResponse r;
      for (auto& k : list) *r.add_kernels() = k;
      std::printf("%s\n", ToJson(r).c_str());
    } else {
      for (const auto& k : list) {
        std::printf("%-24s %-18s %uD %10llu nodes  kernel %6.2f%%  %llu bytes\n", k.name().c_str(),
                    k.model().c_str(), k.dims(), static_cast<unsigned long long>(k.nodes()),
                    100 * k.kernel_fraction(), static_cast<unsigned long long>(k.file_bytes()));
      }
    }
    return 0;
  }
  if (cmd.info->parsed()) {
    ASSIGN_OR_RETURN(v1::KernelInfo k, c.GetKernel(o.name));
    if (g_json) {
      std::printf("%s\n", ToJson(k).c_str());
    } else {
      PrintInfo(k);
    }
    return 0;
  }
  RETURN_IF_ERROR(c.DeleteKernel(o.name));
  std::printf(g_json ? "{\"deleted\": \"%s\"}\n" : "deleted %s\n", o.name.c_str());
  return 0;
}

// The query of eqs. (12)/(13) at x. A policy goes with it only when a flag asks for more than
// the plain rule; --lookahead and the tolerances alone leave the plain query as it was.
absl::StatusOr<FeedbackQuery> FeedbackQueryFromFlags(const CliOptions& o,
                                                     const std::vector<double>& x) {
  FeedbackQuery q;
  q.x = x;
  q.tau = o.tau;
  // "safety-filter" names the enum value SAFETY_FILTER.
  std::string rule_name = o.rule;
  for (char& ch : rule_name) ch = ch == '-' ? '_' : static_cast<char>(std::toupper(ch));
  v1::FeedbackRule parsed_rule;
  if (!v1::FeedbackRule_Parse(rule_name, &parsed_rule) ||
      parsed_rule == v1::FEEDBACK_RULE_UNSPECIFIED) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--rule '", o.rule, "': expected plain, lookahead, safety-filter or certified"));
  }
  if (parsed_rule != v1::PLAIN || !o.nominal.empty() || !o.extra_disturbance.empty()) {
    v1::FeedbackPolicy policy;
    policy.set_rule(parsed_rule);
    policy.set_lookahead_s(o.lookahead);
    policy.set_screen_tolerance(o.screen_tolerance);
    policy.set_tie_tolerance(o.tie_tolerance);
    policy.mutable_nominal()->Add(o.nominal.begin(), o.nominal.end());
    policy.set_overriding(o.overriding);
    policy.mutable_extra_disturbance()->Add(o.extra_disturbance.begin(), o.extra_disturbance.end());
    policy.set_least_energy_change(o.least_energy_change);
    policy.set_lookahead_extra_only(o.lookahead_extra_only);
    q.policy = policy;
  }
  return q;
}

// The answer, each control and disturbance by the kernel's name and unit for it.
void PrintFeedback(const v1::KernelInfo& k, const CliOptions& o, const FeedbackQuery& q,
                   const FeedbackAnswer& a) {
  if (g_json) {
    auto list = [](const std::vector<double>& v) {
      std::string s;
      for (double d : v) absl::StrAppend(&s, s.empty() ? "" : ", ", absl::StrFormat("%.17g", d));
      return s;
    };
    std::printf(
        "{\"u\": [%s], \"v\": [%s], \"value\": %.17g, \"minmax\": %.17g, \"maxmin\": %.17g, "
        "\"lookahead_max\": %.17g, \"tied_controls\": %d, \"overriding\": %s}\n",
        list(a.u).c_str(), list(a.v).c_str(), a.value, a.minmax, a.maxmin, a.lookahead_max,
        a.tied_controls, a.overriding ? "true" : "false");
    return;
  }
  std::printf("V = %.6g\n", a.value);
  for (int i = 0; i < std::min<int>(k.controls_size(), a.u.size()); ++i) {
    std::printf("u* %-10s = %g %s\n", k.controls(i).name().c_str(), a.u[i],
                k.controls(i).unit().c_str());
  }
  for (int i = 0; i < std::min<int>(k.disturbances_size(), a.v.size()); ++i) {
    std::printf("v* %-10s = %g %s\n", k.disturbances(i).name().c_str(), a.v[i],
                k.disturbances(i).unit().c_str());
  }
  std::printf("min max = %.6g, max min = %.6g (tau %g s)\n", a.minmax, a.maxmin, o.tau);
  if (q.policy) {
    std::printf("rule %s: worst V along the look-ahead %.6g, %d candidates ranked%s\n",
                o.rule.c_str(), a.lookahead_max, a.tied_controls,
                q.policy->rule() == v1::SAFETY_FILTER
                    ? (a.overriding ? ", overriding the nominal" : ", the nominal flies")
                    : "");
  }
}

// value and feedback: both need the kernel's axes to read --at into a state, before anything
// else is checked.
absl::StatusOr<int> RunStateQuery(ViabClient& c, const Subcommands& cmd, const CliOptions& o) {
  ASSIGN_OR_RETURN(v1::KernelInfo k, c.GetKernel(o.name));
  ASSIGN_OR_RETURN(std::vector<double> x, StateFromAt(k, o.at));
  if (cmd.value->parsed()) {
    ASSIGN_OR_RETURN(std::vector<double> v, c.Value(o.name, {x}));
    if (g_json) {
      std::printf("{\"value\": %.17g, \"inside\": %s}\n", v[0], v[0] <= 0 ? "true" : "false");
    } else {
      std::printf("V = %.6g (%s the kernel)\n", v[0], v[0] <= 0 ? "inside" : "outside");
    }
    return 0;
  }
  ASSIGN_OR_RETURN(FeedbackQuery q, FeedbackQueryFromFlags(o, x));
  ASSIGN_OR_RETURN(std::vector<FeedbackAnswer> r, c.Feedback(o.name, {q}));
  PrintFeedback(k, o, q, r[0]);
  return 0;
}

// rollout: the flight as a table, one row per decision (time, state, command, wind, V), each
// column named by the kernel's axis, control or disturbance and its unit.
absl::StatusOr<int> RunRollout(ViabClient& c, const CliOptions& o) {
  ASSIGN_OR_RETURN(v1::KernelInfo k, c.GetKernel(o.name));
  ASSIGN_OR_RETURN(std::vector<double> x, StateFromAt(k, o.at));
  ASSIGN_OR_RETURN(FeedbackQuery q, FeedbackQueryFromFlags(o, x));
  v1::RolloutRequest request;
  request.set_kernel(o.name);
  request.mutable_start()->mutable_x()->Add(x.begin(), x.end());
  request.set_horizon_s(o.horizon);
  request.set_tau_s(o.tau);
  if (q.policy) *request.mutable_policy() = *q.policy;
  const std::map<std::string, v1::WindStrategy> winds = {{"adversary", v1::WIND_ADVERSARY},
                                                         {"vertex", v1::WIND_HELD_VERTEX},
                                                         {"random", v1::WIND_RANDOM_VERTICES},
                                                         {"none", v1::WIND_NONE}};
  auto wind = winds.find(o.wind);
  if (wind == winds.end()) {
    return absl::InvalidArgumentError(
        absl::StrCat("--wind '", o.wind, "': expected adversary, vertex, random or none"));
  }
  request.set_wind(wind->second);
  request.set_vertex(o.vertex);
  request.set_seed(o.seed);
  request.set_mean_hold_s(o.mean_hold);
  request.set_max_step_s(o.max_step);
  ASSIGN_OR_RETURN(v1::RolloutResponse r, c.Rollout(request));
  if (g_json) {
    std::printf("%s\n", ToJson(r).c_str());
    return 0;
  }
  std::string header = "t [s]";
  for (const v1::AxisInfo& a : r.axes())
    absl::StrAppend(&header, "\t", a.name(), " [", a.unit(), "]");
  for (const v1::CandidateValues& u : r.controls()) {
    absl::StrAppend(&header, "\t", u.name(), " [", u.unit(), "]");
  }
  for (const v1::CandidateValues& v : r.disturbances()) {
    absl::StrAppend(&header, "\t", v.name(), " [", v.unit(), "]");
  }
  std::printf("%s\tV\n", header.c_str());
  for (const v1::RolloutSample& s : r.samples()) {
    std::string line = absl::StrFormat("%.4f", s.time_s());
    for (double v : s.state()) absl::StrAppend(&line, absl::StrFormat("\t%.6g", v));
    for (double v : s.command()) absl::StrAppend(&line, absl::StrFormat("\t%.6g", v));
    for (double v : s.wind()) absl::StrAppend(&line, absl::StrFormat("\t%.6g", v));
    std::printf("%s\t%.6g\n", line.c_str(), s.value());
  }
  if (r.left_box()) {
    std::printf("left the box through %s %s at %.3f s (%llu decisions of %.4g s)\n",
                r.exit_axis().c_str(), r.exit_side().c_str(), r.exit_time_s(),
                static_cast<unsigned long long>(r.decisions()), r.tau_s());
  } else {
    std::printf("inside the box for %g s (%llu decisions of %.4g s)\n", r.horizon_s(),
                static_cast<unsigned long long>(r.decisions()), r.tau_s());
  }
  return 0;
}

// The slice as a heatmap: axes labelled with their units, and the fixed axes' values in the
// title, since a PNG alone does not say where the slice was cut.
plot::Heatmap SliceHeatmap(const std::string& name, const v1::KernelInfo& k,
                           const v1::SliceResponse& s) {
  plot::SliceAxis x_axis, y_axis;
  std::vector<plot::SliceAxis> fixed;
  for (int i = 0; i < k.axes_size(); ++i) {
    const auto& a = k.axes(i);
    if (a.name() == s.x_axis()) {
      x_axis = {a.name(), a.unit()};
    } else if (a.name() == s.y_axis()) {
      y_axis = {a.name(), a.unit()};
    } else if (i < s.fixed_size()) {
      fixed.push_back({a.name(), a.unit(), s.fixed(i)});
    }
  }
  return plot::KernelSliceHeatmap(name, {s.x().begin(), s.x().end()}, {s.y().begin(), s.y().end()},
                                  {s.values().begin(), s.values().end()}, x_axis, y_axis, fixed);
}

// --at's items are parsed before the first call, so that a malformed one is a usage error
// (exit 2) whatever the server holds.
absl::StatusOr<int> RunSlice(ViabClient& c, const CliOptions& o) {
  ASSIGN_OR_RETURN(auto at, ParseAt(o.at));
  ASSIGN_OR_RETURN(v1::KernelInfo k, c.GetKernel(o.name));
  ASSIGN_OR_RETURN(v1::SliceResponse s, c.GetSlice(o.name, o.x_axis, o.y_axis, at));
  RETURN_IF_ERROR(plot::WriteHeatmapPng(SliceHeatmap(o.name, k, s), o.out));
  std::printf(g_json ? "{\"written\": \"%s\"}\n" : "written %s\n", o.out.c_str());
  return 0;
}

absl::StatusOr<int> RunDownload(ViabClient& c, const CliOptions& o) {
  ASSIGN_OR_RETURN(uint64_t n, c.Download(o.name, o.out));
  std::printf(g_json ? "{\"written\": \"%s\", \"bytes\": %llu}\n" : "written %s (%llu bytes)\n",
              o.out.c_str(), static_cast<unsigned long long>(n));
  return 0;
}

// Unknown fields are refused, so that a misspelt field fails the submission here instead of
// being dropped from the spec the server solves.
absl::StatusOr<v1::ProblemSpec> ReadSpec(const std::string& path) {
  absl::StatusOr<std::string> text = base::ReadFile(path);
  if (!text.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("--spec ", text.status().message()));
  }
  v1::ProblemSpec spec;
  google::protobuf::util::JsonParseOptions po;
  po.ignore_unknown_fields = false;
  auto st = google::protobuf::util::JsonStringToMessage(*text, &spec, po);
  if (!st.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", st.message().as_string()));
  }
  return spec;
}

// solve, jobs, job, watch, cancel and delete-job: the jobs.
absl::StatusOr<int> RunJobCommand(ViabClient& c, const Subcommands& cmd, const CliOptions& o) {
  if (cmd.solve->parsed()) {
    ASSIGN_OR_RETURN(v1::ProblemSpec spec, ReadSpec(o.spec_path));
    ASSIGN_OR_RETURN(v1::Job j, c.SubmitSolve(spec, o.job_name));
    if (g_json) {
      std::printf("%s\n", ToJson(j).c_str());
    } else {
      std::printf("submitted job %s (kernel %s)\n", j.id().c_str(), j.name().c_str());
    }
    // The job id reaches a reader of the pipe before the watch, which may take hours.
    std::fflush(stdout);
    if (o.wait) return WatchUntilDone(c, j.id());
    return 0;
  }
  if (cmd.jobs->parsed()) {
    ASSIGN_OR_RETURN(auto list, c.ListJobs());
    if (g_json) {
      v1::ListJobsResponse r;
      for (auto& j : list) *r.add_jobs() = j;
      std::printf("%s\n", ToJson(r).c_str());
    } else {
      for (const auto& j : list) std::printf("%s\n", JobLine(j).c_str());
    }
    return 0;
  }
  if (cmd.watch->parsed()) return WatchUntilDone(c, o.id);
  if (cmd.delete_job->parsed()) {
    RETURN_IF_ERROR(c.DeleteJob(o.id));
    std::printf(g_json ? "{\"deleted_job\": \"%s\"}\n" : "deleted job %s\n", o.id.c_str());
    return 0;
  }
  ASSIGN_OR_RETURN(v1::Job j, cmd.job->parsed() ? c.GetJob(o.id) : c.CancelJob(o.id));
  std::printf("%s\n", g_json ? ToJson(j).c_str() : JobLine(j).c_str());
  return 0;
}

// The exit code of the one parsed subcommand; an error is Fail's to print.
absl::StatusOr<int> RunCommand(const Subcommands& cmd, const CliOptions& o) {
  ASSIGN_OR_RETURN(std::unique_ptr<ViabClient> client, ViabClient::Connect(o.client));
  ViabClient& c = *client;
  if (cmd.health->parsed()) return RunHealth(c);
  if (cmd.kernels->parsed() || cmd.info->parsed() || cmd.del->parsed()) {
    return RunKernelCommand(c, cmd, o);
  }
  if (cmd.value->parsed() || cmd.feedback->parsed()) return RunStateQuery(c, cmd, o);
  if (cmd.slice->parsed()) return RunSlice(c, o);
  if (cmd.rollout->parsed()) return RunRollout(c, o);
  if (cmd.download->parsed()) return RunDownload(c, o);
  if (cmd.solve->parsed() || cmd.jobs->parsed() || cmd.job->parsed() || cmd.watch->parsed() ||
      cmd.cancel->parsed() || cmd.delete_job->parsed()) {
    return RunJobCommand(c, cmd, o);
  }
  // Unreachable while require_subcommand(1) holds: a usage error, as CLI11 would report it.
  return 2;
}

}  // namespace
}  // namespace viab::client

int main(int argc, char** argv) {
  using namespace viab::client;  // NOLINT: a main() of this namespace's tool
  CLI::App app{"viabctl: the client of viabd, the viability kernel service"};
  CliOptions o;
  const Subcommands cmd = DeclareCli(app, o);
  CLI11_PARSE(app, argc, argv);
  absl::StatusOr<int> code = RunCommand(cmd, o);
  return code.ok() ? *code : Fail(code.status());
}
