// viabctl: the command-line client of viabd. Human output by default, --json for scripts;
// an error prints its gRPC code and message and exits 1 (2 for a usage error found here).
//
//   viabctl [--server HOST:PORT] [--token T] [--json] COMMAND ...
//     health | kernels | info NAME | delete NAME
//     value NAME --at AXIS=V ... | feedback NAME --at AXIS=V ... [--tau S]
//     slice NAME --x AXIS --y AXIS [--at AXIS=V ...] --png OUT | download NAME -o FILE
//     solve SPEC.json [--name N] [--wait] | jobs | job ID | watch ID | cancel ID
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

int WatchUntilDone(ViabClient& c, const std::string& id) {
  JobProgressView view;
  absl::StatusOr<v1::Job> last = c.WatchJob(id, [&](const v1::Job& j) {
    if (g_json) {
      std::printf("%s\n", ToJson(j).c_str());
      std::fflush(stdout);
    } else {
      view.Update(j);
    }
  });
  view.Finish();
  if (!last.ok()) return Fail(last.status());
  if (!g_json) std::printf("%s\n", JobLine(*last).c_str());
  return last->state() == v1::SUCCEEDED ? 0 : 1;
}

}  // namespace
}  // namespace viab::client

int main(int argc, char** argv) {
  using namespace viab::client;  // NOLINT: a main() of this namespace's tool
  CLI::App app{"viabctl: the client of viabd, the viability kernel service"};
  app.require_subcommand(1);
  app.fallthrough();
  ClientOptions o;
  app.add_option("--server", o.target, "viabd address")->capture_default_str();
  app.add_option("--token", o.token, "bearer token (submit, cancel, delete)")
      ->envname("VIAB_TOKEN");
  app.add_flag("--tls", o.tls, "use TLS");
  app.add_option("--tls-ca", o.tls_ca_file, "CA certificate to trust (PEM)");
  app.add_option("--timeout", o.timeout_seconds, "seconds per call (0: none)")
      ->capture_default_str();
  app.add_flag("--json", g_json, "machine-readable output");

  std::string name, x_axis, y_axis, out, id, spec_path, job_name;
  std::vector<std::string> at;
  double tau = 0.1;
  bool wait = false;
  CLI::App* health = app.add_subcommand("health", "is the server serving?");
  CLI::App* kernels = app.add_subcommand("kernels", "list the kernels");
  CLI::App* info = app.add_subcommand("info", "a kernel's metadata");
  info->add_option("name", name)->required();
  CLI::App* del = app.add_subcommand("delete", "delete a kernel (token)");
  del->add_option("name", name)->required();
  CLI::App* value = app.add_subcommand("value", "V at one state");
  value->add_option("name", name)->required();
  value->add_option("--at", at, "AXIS=VALUE, every axis, in its unit")->required();
  CLI::App* feedback = app.add_subcommand("feedback", "u*, v* of eqs. (12)/(13) at one state");
  feedback->add_option("name", name)->required();
  feedback->add_option("--at", at, "AXIS=VALUE, every axis, in its unit")->required();
  feedback->add_option("--tau", tau, "extrapolation step, s")->capture_default_str();
  std::string rule = "plain";
  viab::v1::FeedbackPolicy policy;
  double lookahead = 0, screen_tolerance = 0, tie_tolerance = 0;
  std::vector<double> nominal, extra_disturbance;
  bool overriding = false;
  feedback
      ->add_option("--rule", rule,
                   "plain (eqs. 12/13) | lookahead (ties by a look-ahead) | safety-filter")
      ->capture_default_str();
  feedback->add_option("--lookahead", lookahead, "look-ahead, s (lookahead, safety-filter)");
  feedback->add_option("--screen-tolerance", screen_tolerance,
                       "V units: candidates this close to eq. (12)'s min-max are ranked");
  feedback->add_option("--tie-tolerance", tie_tolerance, "V units: look-ahead ties");
  feedback->add_option("--nominal", nominal,
                       "safety-filter: the nominal command, one value per control, in its unit");
  feedback->add_option("--overriding", overriding,
                       "safety-filter: the previous answer overrode (the hysteresis)");
  feedback->add_option("--extra-disturbance", extra_disturbance,
                       "one disturbance more for eq. (12), one value per component");
  CLI::App* slice = app.add_subcommand("slice", "a 2-D slice as PNG");
  slice->add_option("name", name)->required();
  slice->add_option("--x", x_axis)->required();
  slice->add_option("--y", y_axis)->required();
  slice->add_option("--at", at, "AXIS=VALUE for a fixed axis (default: its middle)");
  slice->add_option("--png", out, "PNG file")->required();
  CLI::App* download = app.add_subcommand("download", "fetch the kernel file");
  download->add_option("name", name)->required();
  download->add_option("-o,--output", out, "file to write")->required();
  CLI::App* solve = app.add_subcommand("solve", "submit a problem spec (token)");
  solve->add_option("spec", spec_path, "problem spec (JSON)")->required();
  solve->add_option("--name", job_name, "kernel name in the store (default job-ID)");
  solve->add_flag("--wait", wait, "follow the job until it ends");
  CLI::App* jobs = app.add_subcommand("jobs", "list the jobs");
  CLI::App* job = app.add_subcommand("job", "one job");
  job->add_option("id", id)->required();
  CLI::App* watch = app.add_subcommand("watch", "follow a job until it ends");
  watch->add_option("id", id)->required();
  CLI::App* cancel = app.add_subcommand("cancel", "cancel a job (token)");
  cancel->add_option("id", id)->required();
  CLI11_PARSE(app, argc, argv);

  absl::StatusOr<std::unique_ptr<ViabClient>> client = ViabClient::Connect(o);
  if (!client.ok()) return Fail(client.status());
  ViabClient& c = **client;

  if (health->parsed()) {
    absl::StatusOr<std::string> s = c.Health();
    if (!s.ok()) return Fail(s.status());
    std::printf(g_json ? "{\"status\": \"%s\"}\n" : "%s\n", s->c_str());
    return *s == "SERVING" ? 0 : 1;
  }
  if (kernels->parsed()) {
    auto list = c.ListKernels();
    if (!list.ok()) return Fail(list.status());
    if (g_json) {
      viab::v1::ListKernelsResponse r;
      for (auto& k : *list) *r.add_kernels() = k;
      std::printf("%s\n", ToJson(r).c_str());
    } else {
      for (const auto& k : *list) {
        std::printf("%-24s %-18s %uD %10llu nodes  kernel %6.2f%%  %llu bytes\n", k.name().c_str(),
                    k.model().c_str(), k.dims(), static_cast<unsigned long long>(k.nodes()),
                    100 * k.kernel_fraction(), static_cast<unsigned long long>(k.file_bytes()));
      }
    }
    return 0;
  }
  if (info->parsed()) {
    auto k = c.GetKernel(name);
    if (!k.ok()) return Fail(k.status());
    if (g_json) {
      std::printf("%s\n", ToJson(*k).c_str());
    } else {
      PrintInfo(*k);
    }
    return 0;
  }
  if (del->parsed()) {
    absl::Status s = c.DeleteKernel(name);
    if (!s.ok()) return Fail(s);
    std::printf(g_json ? "{\"deleted\": \"%s\"}\n" : "deleted %s\n", name.c_str());
    return 0;
  }
  if (value->parsed() || feedback->parsed()) {
    auto k = c.GetKernel(name);
    if (!k.ok()) return Fail(k.status());
    auto x = StateFromAt(*k, at);
    if (!x.ok()) return Fail(x.status());
    if (value->parsed()) {
      auto v = c.Value(name, {*x});
      if (!v.ok()) return Fail(v.status());
      if (g_json) {
        std::printf("{\"value\": %.17g, \"inside\": %s}\n", (*v)[0],
                    (*v)[0] <= 0 ? "true" : "false");
      } else {
        std::printf("V = %.6g (%s the kernel)\n", (*v)[0], (*v)[0] <= 0 ? "inside" : "outside");
      }
      return 0;
    }
    FeedbackQuery q;
    q.x = *x;
    q.tau = tau;
    std::string rule_name = rule;
    for (char& ch : rule_name) ch = ch == '-' ? '_' : static_cast<char>(std::toupper(ch));
    viab::v1::FeedbackRule parsed_rule;
    if (!viab::v1::FeedbackRule_Parse(rule_name, &parsed_rule) ||
        parsed_rule == viab::v1::FEEDBACK_RULE_UNSPECIFIED) {
      return Fail(absl::InvalidArgumentError(
          absl::StrCat("--rule '", rule, "': expected plain, lookahead or safety-filter")));
    }
    if (parsed_rule != viab::v1::PLAIN || !nominal.empty() || !extra_disturbance.empty()) {
      policy.set_rule(parsed_rule);
      policy.set_lookahead_s(lookahead);
      policy.set_screen_tolerance(screen_tolerance);
      policy.set_tie_tolerance(tie_tolerance);
      policy.mutable_nominal()->Add(nominal.begin(), nominal.end());
      policy.set_overriding(overriding);
      policy.mutable_extra_disturbance()->Add(extra_disturbance.begin(), extra_disturbance.end());
      q.policy = policy;
    }
    auto r = c.Feedback(name, {q});
    if (!r.ok()) return Fail(r.status());
    const FeedbackAnswer& a = (*r)[0];
    auto list = [](const std::vector<double>& v) {
      std::string s;
      for (double d : v) absl::StrAppend(&s, s.empty() ? "" : ", ", absl::StrFormat("%.17g", d));
      return s;
    };
    if (g_json) {
      std::printf(
          "{\"u\": [%s], \"v\": [%s], \"value\": %.17g, \"minmax\": %.17g, \"maxmin\": %.17g, "
          "\"lookahead_max\": %.17g, \"tied_controls\": %d, \"overriding\": %s}\n",
          list(a.u).c_str(), list(a.v).c_str(), a.value, a.minmax, a.maxmin, a.lookahead_max,
          a.tied_controls, a.overriding ? "true" : "false");
    } else {
      std::printf("V = %.6g\n", a.value);
      for (int i = 0; i < std::min<int>(k->controls_size(), a.u.size()); ++i) {
        std::printf("u* %-10s = %g %s\n", k->controls(i).name().c_str(), a.u[i],
                    k->controls(i).unit().c_str());
      }
      for (int i = 0; i < std::min<int>(k->disturbances_size(), a.v.size()); ++i) {
        std::printf("v* %-10s = %g %s\n", k->disturbances(i).name().c_str(), a.v[i],
                    k->disturbances(i).unit().c_str());
      }
      std::printf("min max = %.6g, max min = %.6g (tau %g s)\n", a.minmax, a.maxmin, tau);
      if (q.policy) {
        std::printf("rule %s: worst V along the look-ahead %.6g, %d candidates ranked%s\n",
                    rule.c_str(), a.lookahead_max, a.tied_controls,
                    parsed_rule == viab::v1::SAFETY_FILTER
                        ? (a.overriding ? ", overriding the nominal" : ", the nominal flies")
                        : "");
      }
    }
    return 0;
  }
  if (slice->parsed()) {
    auto m = ParseAt(at);
    if (!m.ok()) return Fail(m.status());
    auto k = c.GetKernel(name);
    if (!k.ok()) return Fail(k.status());
    auto s = c.GetSlice(name, x_axis, y_axis, *m);
    if (!s.ok()) return Fail(s.status());
    viab::plot::Heatmap map;
    map.x.assign(s->x().begin(), s->x().end());
    map.y.assign(s->y().begin(), s->y().end());
    map.values.assign(s->values().begin(), s->values().end());
    std::string where;
    for (int i = 0; i < k->axes_size(); ++i) {
      const auto& a = k->axes(i);
      if (a.name() == s->x_axis())
        map.x_label = absl::StrCat(a.name(), " [", a.unit(), "]");
      else if (a.name() == s->y_axis())
        map.y_label = absl::StrCat(a.name(), " [", a.unit(), "]");
      else if (i < s->fixed_size())
        absl::StrAppend(&where, where.empty() ? "" : ", ", a.name(), " = ",
                        absl::StrFormat("%.4g", s->fixed(i)), " ", a.unit());
    }
    map.title = absl::StrCat(name, ": V (kernel: V <= 0)", where.empty() ? "" : " at ", where);
    absl::Status w = viab::plot::WriteHeatmapPng(map, out);
    if (!w.ok()) return Fail(w);
    std::printf(g_json ? "{\"written\": \"%s\"}\n" : "written %s\n", out.c_str());
    return 0;
  }
  if (download->parsed()) {
    auto n = c.Download(name, out);
    if (!n.ok()) return Fail(n.status());
    std::printf(g_json ? "{\"written\": \"%s\", \"bytes\": %llu}\n" : "written %s (%llu bytes)\n",
                out.c_str(), static_cast<unsigned long long>(*n));
    return 0;
  }
  if (solve->parsed()) {
    absl::StatusOr<std::string> text = viab::base::ReadFile(spec_path);
    if (!text.ok()) {
      return Fail(absl::InvalidArgumentError(absl::StrCat("--spec ", text.status().message())));
    }
    viab::v1::ProblemSpec spec;
    google::protobuf::util::JsonParseOptions po;
    po.ignore_unknown_fields = false;
    auto st = google::protobuf::util::JsonStringToMessage(*text, &spec, po);
    if (!st.ok()) {
      return Fail(
          absl::InvalidArgumentError(absl::StrCat(spec_path, ": ", st.message().as_string())));
    }
    auto j = c.SubmitSolve(spec, job_name);
    if (!j.ok()) return Fail(j.status());
    if (g_json) {
      std::printf("%s\n", ToJson(*j).c_str());
    } else {
      std::printf("submitted job %s (kernel %s)\n", j->id().c_str(), j->name().c_str());
    }
    std::fflush(stdout);
    if (wait) return WatchUntilDone(c, j->id());
    return 0;
  }
  if (jobs->parsed()) {
    auto list = c.ListJobs();
    if (!list.ok()) return Fail(list.status());
    if (g_json) {
      viab::v1::ListJobsResponse r;
      for (auto& j : *list) *r.add_jobs() = j;
      std::printf("%s\n", ToJson(r).c_str());
    } else {
      for (const auto& j : *list) std::printf("%s\n", JobLine(j).c_str());
    }
    return 0;
  }
  if (job->parsed() || cancel->parsed()) {
    auto j = job->parsed() ? c.GetJob(id) : c.CancelJob(id);
    if (!j.ok()) return Fail(j.status());
    std::printf("%s\n", g_json ? ToJson(*j).c_str() : JobLine(*j).c_str());
    return 0;
  }
  if (watch->parsed()) return WatchUntilDone(c, id);
  return 2;
}
