// The paper's Figs. 8-14 for one or several flights drawn together (one line per wind case):
// wind (8), value along the path (9), h and V_K (10), gamma_K and chi_K (11), alpha_K and
// beta_K (12), mu_K and delta_T (13), the commands (14). Figs. 15/16 are Figs. 8/9 of a
// 12 m/s Dryden flight drawn on its own.
#ifndef VIAB_SIM_FLIGHT_FLIGHT_PLOTS_H_
#define VIAB_SIM_FLIGHT_FLIGHT_PLOTS_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "sim/flight/flight.h"

namespace viab::sim {

// Writes PREFIX_wind.png, PREFIX_value.png, PREFIX_h_V.png, PREFIX_gamma_chi.png,
// PREFIX_alpha_beta.png, PREFIX_mu_deltaT.png, PREFIX_commands.png into dir; returns the paths.
absl::StatusOr<std::vector<std::string>> WriteFlightPlots(const std::vector<FlightResult>& runs,
                                                          const std::string& dir,
                                                          const std::string& prefix);

}  // namespace viab::sim

#endif  // VIAB_SIM_FLIGHT_FLIGHT_PLOTS_H_
