#include "sim/control/closed_loop.h"

#include <cmath>
#include <string>
#include <utility>

#include "absl/status/status.h"
#include "base/status_macros.h"

namespace viab::sim {

NdiMeasurement PerfectMeasurement(const AircraftPlant& plant) {
  NdiMeasurement m;
  m.x = plant.ReducedView();
  m.omega_b = plant.omega_b();
  m.airspeed_b = plant.airspeed_b();
  m.specific_force_b = plant.specific_force_b();
  m.alpha_dot = plant.alpha_dot();
  return m;
}

absl::StatusOr<ClosedLoop> ClosedLoop::CreateTrimmed(const aircraft::Aircraft& aircraft, double h,
                                                     double v_k, aircraft::GainSchedule schedule,
                                                     const ClosedLoopOptions& options) {
  ASSIGN_OR_RETURN(AircraftPlant plant,
                   AircraftPlant::CreateTrimmed(aircraft, h, v_k, 0.0, options.plant));
  ASSIGN_OR_RETURN(NdiController controller,
                   NdiController::Create(aircraft, std::move(schedule), options.ndi));
  const double ratio = controller.period() / plant.dt();
  const int steps = static_cast<int>(std::lround(ratio));
  if (steps < 1 || std::abs(ratio - steps) > 1e-6 * ratio) {
    return absl::InvalidArgumentError("ClosedLoop: the plant dt " + std::to_string(plant.dt()) +
                                      " s must divide the controller period " +
                                      std::to_string(controller.period()) + " s");
  }
  controller.Reset(PerfectMeasurement(plant), plant.surfaces());
  ClosedLoop loop(std::move(plant), std::move(controller), steps);
  loop.held_ = loop.plant_.initial_command();
  const aircraft::ReducedState x = loop.plant_.ReducedView();
  loop.trim_command_ = {x.alpha_k, 0.0, 0.0, x.delta_t};
  return loop;
}

void ClosedLoop::Step(const NdiCommand& command, const Vec3& wind_b) {
  if (step_ % steps_per_update_ == 0) {
    const NdiOutput out =
        controller_.Update(PerfectMeasurement(plant_), command, plant_.surfaces());
    held_ = {out.surfaces.aileron, out.surfaces.elevator, out.surfaces.rudder, out.delta_t};
  }
  ++step_;
  plant_.Step(held_, wind_b);
}

}  // namespace viab::sim
