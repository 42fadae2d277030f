// The 6-DOF plant under NDI control with perfect measurements (the paper's step responses,
// Figs. 6-7): the plant steps at its dt, the controller runs every period() on the plant's
// exact state and its commands are held in between. Also the adapter from the plant's outputs
// to the controller's measurement, which an estimator replaces later.
#ifndef VIAB_SIM_CONTROL_CLOSED_LOOP_H_
#define VIAB_SIM_CONTROL_CLOSED_LOOP_H_

#include "absl/status/statusor.h"
#include "sim/control/ndi.h"
#include "sim/sixdof/plant.h"

namespace viab::sim {

// The plant's exact outputs as a controller measurement.
NdiMeasurement PerfectMeasurement(const AircraftPlant& plant);

struct ClosedLoopOptions {
  PlantOptions plant;  // dt must divide the controller period
  NdiOptions ndi;
};

class ClosedLoop {
 public:
  // Plant trimmed at (h, V_K), level; controller reset on it.
  static absl::StatusOr<ClosedLoop> CreateTrimmed(const aircraft::Aircraft& aircraft, double h,
                                                  double v_k, aircraft::GainSchedule schedule,
                                                  const ClosedLoopOptions& options = {});

  // One plant step with the wind (V_W)_B; the controller runs first when a period starts.
  void Step(const NdiCommand& command, const Vec3& wind_b);

  // The command that holds the trim (trim alpha_K, zero beta_K and mu_K, trim delta_T).
  const NdiCommand& trim_command() const { return trim_command_; }
  const AircraftPlant& plant() const { return plant_; }
  const NdiController& controller() const { return controller_; }
  const SurfaceCommands& surface_commands() const { return held_; }

 private:
  ClosedLoop(AircraftPlant plant, NdiController controller, int steps_per_update)
      : plant_(std::move(plant)),
        controller_(std::move(controller)),
        steps_per_update_(steps_per_update) {}

  AircraftPlant plant_;
  NdiController controller_;
  int steps_per_update_;
  int step_ = 0;
  SurfaceCommands held_;
  NdiCommand trim_command_;
};

}  // namespace viab::sim

#endif  // VIAB_SIM_CONTROL_CLOSED_LOOP_H_
