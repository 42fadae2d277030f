#include "sim/flight/flight_plots.h"

#include <cmath>
#include <functional>

#include "absl/strings/str_cat.h"
#include "plot/plot.h"

namespace viab::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

using Getter = std::function<double(const FlightSample&)>;

plot::Color RunColor(size_t i) {
  static const plot::Color kColors[] = {{0.10, 0.35, 0.75}, {0.85, 0.33, 0.10}, {0.20, 0.60, 0.20},
                                        {0.55, 0.25, 0.65}, {0.40, 0.40, 0.40}, {0.80, 0.60, 0.00}};
  return kColors[i % (sizeof kColors / sizeof kColors[0])];
}

plot::Panel MakePanel(const std::vector<FlightResult>& runs, const std::string& title,
                      const std::string& y_label, const Getter& get,
                      std::vector<double> reference_lines = {}) {
  plot::Panel p;
  p.title = title;
  p.x_label = "t [s]";
  p.y_label = y_label;
  p.reference_lines = std::move(reference_lines);
  for (size_t r = 0; r < runs.size(); ++r) {
    plot::Series s;
    s.label = WindCaseName(runs[r].config.wind);
    s.color = RunColor(r);
    for (const FlightSample& x : runs[r].samples) {
      s.x.push_back(x.time);
      s.y.push_back(get(x));
    }
    p.series.push_back(std::move(s));
  }
  return p;
}

}  // namespace

absl::StatusOr<std::vector<std::string>> WriteFlightPlots(const std::vector<FlightResult>& runs,
                                                          const std::string& dir,
                                                          const std::string& prefix) {
  if (runs.empty()) return absl::InvalidArgumentError("WriteFlightPlots: no flights");
  struct Figure {
    std::string name;
    std::vector<plot::Panel> panels;
  };
  // Table 1's box as reference lines where the kernel's box is the paper's.
  const std::vector<Figure> figures = {
      {"wind",
       {MakePanel(runs, "wind (u_W)_B (Fig. 8)", "u_W [m/s]",
                  [](const FlightSample& s) { return s.wind_b.x(); }),
        MakePanel(runs, "wind (v_W)_B", "v_W [m/s]",
                  [](const FlightSample& s) { return s.wind_b.y(); }),
        MakePanel(runs, "wind (w_W)_B", "w_W [m/s]",
                  [](const FlightSample& s) { return s.wind_b.z(); })}},
      {"value",
       {MakePanel(runs,
                  "value function along the trajectory (Fig. 9): inside the kernel while <= 0", "V",
                  [](const FlightSample& s) { return s.value; }, {0.0})}},
      {"h_V",
       {MakePanel(runs, "altitude (Fig. 10)", "h [m]",
                  [](const FlightSample& s) { return s.truth.h; }, {9955, 10045}),
        MakePanel(runs, "kinematic velocity", "V_K [m/s]",
                  [](const FlightSample& s) { return s.truth.v_k; })}},
      {"gamma_chi",
       {MakePanel(runs, "flight-path angle (Fig. 11)", "gamma_K [deg]",
                  [](const FlightSample& s) { return s.truth.gamma_k / kDeg; }),
        MakePanel(runs, "course angle", "chi_K [deg]",
                  [](const FlightSample& s) { return s.truth.chi_k / kDeg; }, {-1.5, 1.5})}},
      {"alpha_beta",
       {MakePanel(runs, "kinematic angle of attack (Fig. 12)", "alpha_K [deg]",
                  [](const FlightSample& s) { return s.truth.alpha_k / kDeg; }),
        MakePanel(runs, "kinematic sideslip", "beta_K [deg]",
                  [](const FlightSample& s) { return s.truth.beta_k / kDeg; })}},
      {"mu_deltaT",
       {MakePanel(runs, "kinematic bank angle (Fig. 13)", "mu_K [deg]",
                  [](const FlightSample& s) { return s.truth.mu_k / kDeg; }),
        MakePanel(runs, "thrust lever state", "delta_T [%]",
                  [](const FlightSample& s) { return 100 * s.truth.delta_t; })}},
      {"commands",
       {MakePanel(runs, "commands of eq. (12) (Fig. 14)", "alpha_K,c [deg]",
                  [](const FlightSample& s) { return s.decision.alpha_k_c / kDeg; }),
        MakePanel(runs, "", "mu_K,c [deg]",
                  [](const FlightSample& s) { return s.decision.mu_k_c / kDeg; }),
        MakePanel(runs, "", "delta_T,c [%]",
                  [](const FlightSample& s) { return 100 * s.decision.delta_t_c; })}},
  };
  std::vector<std::string> written;
  for (const Figure& fig : figures) {
    const std::string path = absl::StrCat(dir, "/", prefix, "_", fig.name, ".png");
    absl::Status s = plot::WritePanelsPng(fig.panels, path, 1000, 260);
    if (!s.ok()) return s;
    written.push_back(path);
  }
  return written;
}

}  // namespace viab::sim
