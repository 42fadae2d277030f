// viab_plot_gains: draws the reference-model gain schedules (the paper's Figs. 1 and 3)
// over V_K for each altitude of the trim grid, and writes them as CSV.
//   viab_plot_gains OUT_DIR
#include <cstdio>
#include <string>

#include "absl/strings/str_format.h"
#include "plot/plot.h"
#include "sim/aircraft/gain_schedule.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: viab_plot_gains OUT_DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  viab::aircraft::Aircraft plane;
  absl::StatusOr<viab::aircraft::GainSchedule> schedule =
      viab::aircraft::GainSchedule::Build(plane);
  if (!schedule.ok()) {
    std::fprintf(stderr, "viab_plot_gains: %s\n", std::string(schedule.status().message()).c_str());
    return 1;
  }
  const auto& hs = schedule->altitudes();
  const auto& vs = schedule->speeds();
  struct Gain {
    const char* name;
    double viab::aircraft::ReferenceGains::*member;
  };
  const Gain attitude[] = {{"K_alpha", &viab::aircraft::ReferenceGains::k_alpha},
                           {"K_beta", &viab::aircraft::ReferenceGains::k_beta},
                           {"K_mu", &viab::aircraft::ReferenceGains::k_mu}};
  const Gain rotation[] = {{"K_p", &viab::aircraft::ReferenceGains::k_p},
                           {"K_q", &viab::aircraft::ReferenceGains::k_q},
                           {"K_r", &viab::aircraft::ReferenceGains::k_r}};
  auto panels_for = [&](const Gain* gains, const char* figure) {
    std::vector<viab::plot::Panel> panels;
    for (int g = 0; g < 3; ++g) {
      viab::plot::Panel panel;
      panel.title = absl::StrFormat("%s(h, V_K) (%s)", gains[g].name, figure);
      panel.x_label = "V_K [m/s]";
      panel.y_label = absl::StrFormat("%s [1/s]", gains[g].name);
      for (size_t i = 0; i < hs.size(); ++i) {
        viab::plot::Series s;
        s.label = absl::StrFormat("h = %.0f m", hs[i]);
        const double t = hs.size() > 1 ? static_cast<double>(i) / (hs.size() - 1) : 0;
        s.color = {0.1 + 0.8 * t, 0.2, 0.9 - 0.8 * t};
        for (double v = vs.front(); v <= vs.back() + 1e-9; v += (vs.back() - vs.front()) / 80) {
          s.x.push_back(v);
          s.y.push_back(schedule->At(hs[i], v).*(gains[g].member));
        }
        panel.series.push_back(std::move(s));
      }
      panels.push_back(std::move(panel));
    }
    return panels;
  };
  for (auto [gains, figure, file] :
       {std::tuple{attitude, "attitude loop, eq. 32, cf. Fig. 1", "gains_attitude.png"},
        std::tuple{rotation, "rotation loop, eq. 42, cf. Fig. 3", "gains_rotation.png"}}) {
    absl::Status s = viab::plot::WritePanelsPng(panels_for(gains, figure), dir + "/" + file);
    if (!s.ok()) {
      std::fprintf(stderr, "viab_plot_gains: %s\n", std::string(s.message()).c_str());
      return 1;
    }
    std::printf("written %s/%s\n", dir.c_str(), file);
  }
  absl::Status s = schedule->WriteCsv(dir + "/gains.csv");
  if (!s.ok()) {
    std::fprintf(stderr, "viab_plot_gains: %s\n", std::string(s.message()).c_str());
    return 1;
  }
  std::printf("written %s/gains.csv\n", dir.c_str());
  return 0;
}
