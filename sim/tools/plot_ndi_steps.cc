// viab_plot_ndi_steps: the paper's Figs. 6 and 7 for our 6-DOF plant and NDI controller. Step
// commands in alpha_K and mu_K (beta_K held at 0) from the trim at 9980 m / 186 m/s, plant
// dt 1e-4 s, controller 100 Hz, perfect measurements; for each state the command, the
// modified reference model and the plant, without and with the hedge.
//   viab_plot_ndi_steps OUT_DIR    writes OUT_DIR/ndi_step_small.png, ndi_step_large.png
// and prints the largest |x - x_RM| of each run.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "absl/strings/str_format.h"
#include "plot/plot.h"
#include "sim/control/closed_loop.h"

namespace {

using viab::aircraft::kDegToRad;
using viab::aircraft::kRadToDeg;

constexpr double kH = 9980.0;
constexpr double kV = 186.0;
constexpr double kStepTime = 1.0;   // s
constexpr double kDuration = 15.0;  // s

struct Run {
  std::vector<double> t;
  std::vector<double> cmd[3], rm[3], plant[3];
  double max_error[3] = {0, 0, 0};
  double max_aileron = 0, max_elevator_change = 0;
};

absl::StatusOr<Run> Simulate(const viab::aircraft::GainSchedule& schedule, double d_alpha,
                             double d_mu, bool hedging) {
  viab::sim::ClosedLoopOptions options;
  options.plant.dt = 1e-4;
  options.ndi.hedging = hedging;
  absl::StatusOr<viab::sim::ClosedLoop> loop =
      viab::sim::ClosedLoop::CreateTrimmed(viab::aircraft::Aircraft{}, kH, kV, schedule, options);
  if (!loop.ok()) return loop.status();
  Run run;
  const int steps = static_cast<int>(std::lround(kDuration / options.plant.dt));
  const int every = static_cast<int>(std::lround(0.01 / options.plant.dt));
  const double eta0 = loop->plant().surfaces().elevator;
  for (int k = 0; k <= steps; ++k) {
    const double t = k * options.plant.dt;
    viab::sim::NdiCommand c = loop->trim_command();
    if (t >= kStepTime) {
      c.alpha_k += d_alpha;
      c.mu_k += d_mu;
    }
    loop->Step(c, viab::sim::Vec3::Zero());
    const viab::aircraft::ReducedState x = loop->plant().ReducedView();
    const viab::sim::Vec3 rm = loop->controller().signals().attitude_rm;
    const double cmd[3] = {c.alpha_k, c.beta_k, c.mu_k};
    const double state[3] = {x.alpha_k, x.beta_k, x.mu_k};
    for (int i = 0; i < 3; ++i) {
      run.max_error[i] = std::max(run.max_error[i], std::abs(state[i] - rm(i)));
    }
    run.max_aileron = std::max(run.max_aileron, std::abs(loop->plant().surfaces().aileron));
    run.max_elevator_change =
        std::max(run.max_elevator_change, std::abs(loop->plant().surfaces().elevator - eta0));
    if (k % every == 0) {
      run.t.push_back(loop->plant().time());
      for (int i = 0; i < 3; ++i) {
        run.cmd[i].push_back(cmd[i] * kRadToDeg);
        run.rm[i].push_back(rm(i) * kRadToDeg);
        run.plant[i].push_back(state[i] * kRadToDeg);
      }
    }
  }
  return run;
}

std::vector<viab::plot::Panel> Panels(const Run& bare, const Run& hedged, const char* title) {
  const char* names[3] = {"alpha_K", "beta_K", "mu_K"};
  std::vector<viab::plot::Panel> panels;
  for (int i = 0; i < 3; ++i) {
    for (const Run* run : {&bare, &hedged}) {
      viab::plot::Panel p;
      p.title = absl::StrFormat("%s, %s: %s (max |%s - RM| = %.3f deg)", title,
                                run == &bare ? "without hedging" : "with hedging", names[i],
                                names[i], run->max_error[i] * kRadToDeg);
      p.x_label = "t [s]";
      p.y_label = absl::StrFormat("%s [deg]", names[i]);
      viab::plot::Series c{run->t, run->cmd[i], "command", {0.5, 0.5, 0.5}, 1.5, true};
      viab::plot::Series rm{run->t,          run->rm[i], "modified reference model",
                            {0.1, 0.3, 0.9}, 2.0,        true};
      viab::plot::Series x{run->t, run->plant[i], "6-DOF plant", {0.85, 0.1, 0.1}, 1.5, false};
      p.series = {c, rm, x};
      panels.push_back(std::move(p));
    }
  }
  return panels;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: viab_plot_ndi_steps OUT_DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  absl::StatusOr<viab::aircraft::GainSchedule> schedule =
      viab::aircraft::GainSchedule::Build(viab::aircraft::Aircraft{});
  if (!schedule.ok()) {
    std::fprintf(stderr, "viab_plot_ndi_steps: %s\n",
                 std::string(schedule.status().message()).c_str());
    return 1;
  }
  struct Case {
    const char* file;
    const char* title;
    double d_alpha_deg, d_mu_deg;
  };
  for (const Case& c :
       {Case{"ndi_step_small.png", "small step (alpha +0.5, mu +0.3 deg)", 0.5, 0.3},
        Case{"ndi_step_large.png", "large step (alpha +2, mu +10 deg)", 2.0, 10.0}}) {
    absl::StatusOr<Run> bare =
        Simulate(*schedule, c.d_alpha_deg * kDegToRad, c.d_mu_deg * kDegToRad, false);
    absl::StatusOr<Run> hedged =
        Simulate(*schedule, c.d_alpha_deg * kDegToRad, c.d_mu_deg * kDegToRad, true);
    if (!bare.ok() || !hedged.ok()) {
      std::fprintf(stderr, "viab_plot_ndi_steps: %s\n",
                   std::string((bare.ok() ? hedged.status() : bare.status()).message()).c_str());
      return 1;
    }
    for (const Run* run : {&*bare, &*hedged}) {
      std::printf(
          "%-40s %-16s max |x - x_RM| alpha %.4f beta %.4f mu %.4f deg; max |xi| %.2f deg, "
          "max |eta - eta_trim| %.2f deg\n",
          c.title, run == &*bare ? "without hedging" : "with hedging",
          run->max_error[0] * kRadToDeg, run->max_error[1] * kRadToDeg,
          run->max_error[2] * kRadToDeg, run->max_aileron * kRadToDeg,
          run->max_elevator_change * kRadToDeg);
    }
    const std::string path = dir + "/" + c.file;
    absl::Status s = viab::plot::WritePanelsPng(Panels(*bare, *hedged, c.title), path, 1000, 230);
    if (!s.ok()) {
      std::fprintf(stderr, "viab_plot_ndi_steps: %s\n", std::string(s.message()).c_str());
      return 1;
    }
    std::printf("wrote %s\n", path.c_str());
  }
  return 0;
}
