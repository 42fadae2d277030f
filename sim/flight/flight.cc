#include "sim/flight/flight.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "base/file.h"
#include "sim/aircraft/trim.h"
#include "sim/control/autopilot.h"
#include "sim/control/closed_loop.h"
#include "sim/estimation/ekf.h"
#include "sim/estimation/wind_estimator.h"
#include "sim/sixdof/plant.h"
#include "sim/wind/dryden.h"

namespace viab::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

int StepsPer(double period, double dt, const char* what, absl::Status* error) {
  const double ratio = period / dt;
  const int steps = static_cast<int>(std::lround(ratio));
  if (steps < 1 || std::abs(ratio - steps) > 1e-6 * ratio) {
    *error = absl::InvalidArgumentError(absl::StrCat(
        what, " (", period, " s) must be a whole multiple of the plant step ", dt, " s"));
  }
  return std::max(steps, 1);
}

TruthSample Truth(const AircraftPlant& plant) {
  TruthSample t;
  t.time = plant.time();
  t.position_o = plant.position_o();
  t.q_ob = plant.attitude();
  t.velocity_o = t.q_ob * plant.velocity_b();
  t.omega_b = plant.omega_b();
  t.specific_force_b = plant.specific_force_b();
  t.airspeed_b = plant.airspeed_b();
  t.altitude = plant.altitude();
  return t;
}

Vec3 AirspeedFromAirData(const AirDataMeasurement& a) {
  return a.airspeed * Vec3(std::cos(a.alpha) * std::cos(a.beta), std::sin(a.beta),
                           std::sin(a.alpha) * std::cos(a.beta));
}

}  // namespace

absl::StatusOr<WindCase> ParseWindCase(absl::string_view text) {
  WindCase w;
  if (text == "none") return w;
  if (text == "optimal") {
    w.kind = WindCase::kOptimal;
    return w;
  }
  if (absl::StartsWith(text, "dryden:")) {
    w.kind = WindCase::kDryden;
    if (!absl::SimpleAtod(text.substr(7), &w.amplitude) || !std::isfinite(w.amplitude) ||
        w.amplitude < 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "wind '", text, "': dryden:AMPLITUDE needs an amplitude >= 0 in m/s, e.g. dryden:3"));
    }
    return w;
  }
  return absl::InvalidArgumentError(
      absl::StrCat("wind '", text, "': expected none, optimal or dryden:AMPLITUDE (m/s)"));
}

std::string WindCaseName(const WindCase& w) {
  switch (w.kind) {
    case WindCase::kNone:
      return "none";
    case WindCase::kOptimal:
      return "optimal";
    case WindCase::kDryden:
      return absl::StrFormat("dryden:%g", w.amplitude);
  }
  return "?";
}

absl::StatusOr<BestTrim> FindBestTrim(KernelOracle& kernel, const aircraft::Aircraft& aircraft,
                                      int nodes_per_axis) {
  if (absl::Status s = CheckReducedAircraftAxes(kernel); !s.ok()) return s;
  std::optional<BestTrim> best;
  const int n = std::max(nodes_per_axis, 2);
  for (int i = 0; i < n; ++i) {
    const double h = kernel.lower()[0] + (kernel.upper()[0] - kernel.lower()[0]) * i / (n - 1);
    for (int j = 0; j < n; ++j) {
      const double v = kernel.lower()[1] + (kernel.upper()[1] - kernel.lower()[1]) * j / (n - 1);
      const aircraft::TrimPoint trim = aircraft::TrimLongitudinal(aircraft, h, v, 0.0);
      if (!trim.status.ok()) continue;
      aircraft::ReducedState x;
      x.h = h;
      x.v_k = v;
      x.alpha_k = trim.alpha;
      x.delta_t = trim.delta_t;
      const std::array<double, 7> c = KernelCoordinates(x);
      absl::StatusOr<double> value = kernel.Value(c);
      if (!value.ok()) return value.status();
      if (!best || *value < best->value) best = BestTrim{h, v, *value};
    }
  }
  if (!best) {
    return absl::NotFoundError(
        absl::StrCat(kernel.Describe(), ": no trimmed level flight inside the (h, V_K) box"));
  }
  return *best;
}

absl::StatusOr<FlightResult> Fly(const FlightConfig& config, KernelOracle& kernel,
                                 const std::function<void(double)>& progress) {
  const auto wall_start = std::chrono::steady_clock::now();
  if (!(config.duration > 0) || !std::isfinite(config.duration)) {
    return absl::InvalidArgumentError(
        absl::StrCat("duration: must be > 0 s, got ", config.duration));
  }
  if (!(config.plant_dt > 0) || !(config.plant_dt <= 0.01)) {
    return absl::InvalidArgumentError(
        absl::StrCat("plant_dt: must be in (0, 0.01] s, got ", config.plant_dt));
  }
  absl::StatusOr<ViabilityController> viability = ViabilityController::Create(
      config.viability, std::shared_ptr<KernelOracle>(&kernel, [](KernelOracle*) {}));
  if (!viability.ok()) return viability.status();

  const aircraft::Aircraft aircraft;
  FlightResult result;
  result.config = config;
  result.kernel = kernel.Describe();
  double h0 = config.initial_h, v0 = config.initial_v_k;
  if (std::isnan(h0) || std::isnan(v0)) {
    absl::StatusOr<BestTrim> best = FindBestTrim(kernel, aircraft);
    if (!best.ok()) return best.status();
    if (std::isnan(h0)) h0 = best->h;
    if (std::isnan(v0)) v0 = best->v_k;
  }
  PlantOptions plant_options;
  plant_options.dt = config.plant_dt;
  absl::StatusOr<AircraftPlant> plant =
      AircraftPlant::CreateTrimmed(aircraft, h0, v0, 0.0, plant_options);
  if (!plant.ok()) return plant.status();
  absl::StatusOr<NdiController> ndi = NdiController::Create(aircraft, config.ndi);
  if (!ndi.ok()) return ndi.status();

  absl::Status timing;
  const int ndi_every = StepsPer(ndi->period(), config.plant_dt, "NDI period", &timing);
  const int viability_every =
      StepsPer(config.viability.period, config.plant_dt, "viability period (delta_c)", &timing);
  const int record_every =
      StepsPer(config.record_period, config.plant_dt, "record_period", &timing);
  if (!timing.ok()) return timing;

  SensorConfig sensor_config = config.sensors;
  sensor_config.seed = config.seed;
  absl::StatusOr<SensorSuite> sensors = SensorSuite::Create(sensor_config);
  if (!sensors.ok()) return sensors.status();
  const TruthSample truth0 = Truth(*plant);
  EkfInitialState init;
  init.position_o = truth0.position_o;
  init.velocity_o = truth0.velocity_o;
  init.q_ob = truth0.q_ob;
  absl::StatusOr<Ekf> ekf = Ekf::Create(EkfConfigForSensors(sensor_config), init, {});
  if (!ekf.ok()) return ekf.status();

  std::optional<DrydenTurbulence> dryden;
  if (config.wind.kind == WindCase::kDryden) {
    DrydenConfig dc;
    dc.airspeed = v0;
    dc.altitude = h0;
    dc.sigma = config.wind.amplitude / 3.0;
    dc.dt = config.plant_dt;
    dc.seed = config.seed ^ 0x9e3779b97f4a7c15ULL;  // independent of the sensor noise
    absl::StatusOr<DrydenTurbulence> d = DrydenTurbulence::Create(dc);
    if (!d.ok()) return d.status();
    dryden = *std::move(d);
  }

  const bool estimate_wind = config.wind_estimation && !config.perfect_measurements;
  absl::StatusOr<WindEstimator> wind_estimator =
      WindEstimator::Create(WindEstimatorConfigForSensors(sensor_config));
  if (!wind_estimator.ok()) return wind_estimator.status();
  const aircraft::TrimPoint trim = aircraft::TrimLongitudinal(aircraft, h0, v0, 0.0);
  AutopilotConfig autopilot_config;
  autopilot_config.h_ref = h0;
  autopilot_config.v_ref = v0;
  autopilot_config.chi_ref = 0.0;
  autopilot_config.alpha_0 = trim.alpha;
  autopilot_config.delta_t_0 = trim.delta_t;
  const ViabilityControllerConfig& vc = config.viability;
  autopilot_config.alpha_min = vc.alpha_lower * kDeg;
  autopilot_config.alpha_max = vc.alpha_upper * kDeg;
  autopilot_config.max_mu = std::min(-vc.mu_lower, vc.mu_upper) * kDeg;
  autopilot_config.delta_t_min = vc.delta_t_lower / 100.0;
  autopilot_config.delta_t_max = vc.delta_t_upper / 100.0;
  Autopilot autopilot(autopilot_config);
  const double filter_gain =
      config.specific_force_filter > 0
          ? -std::expm1(-1.0 / (sensor_config.imu_rate * config.specific_force_filter))
          : 1.0;

  NdiMeasurement measurement = PerfectMeasurement(*plant);
  ndi->Reset(measurement, plant->surfaces());
  SurfaceCommands held = plant->initial_command();
  ViabilityDecision decision;
  aircraft::ReducedState estimate = plant->ReducedView();
  Vec3 wind = Vec3::Zero();
  Vec3 airspeed_b = plant->airspeed_b();
  Vec3 specific_force_b = plant->specific_force_b();
  Vec3 wind_estimate_b = Vec3::Zero();
  double vane_beta = 0.0;
  int64_t switches = 0, overrides = 0, error_samples = 0;
  double alpha_sq = 0, mu_sq = 0, wind_sq = 0;

  const int64_t steps = std::llround(config.duration / config.plant_dt);
  FlightSummary& sum = result.summary;
  sum.initial_h = h0;
  sum.initial_v_k = v0;
  sum.max_value = -std::numeric_limits<double>::infinity();
  result.samples.reserve(static_cast<size_t>(steps / record_every + 2));
  int next_progress = 1;
  for (int64_t k = 0; k <= steps; ++k) {
    if (!config.perfect_measurements) {
      const SensorOutput& out = sensors->Sample(Truth(*plant));
      if (out.imu_new) {
        absl::Status s = ekf->Predict(out.imu);
        if (!s.ok()) return s;
        // Eq. (40) differentiates nothing, but a gust's force kicks pass straight into the
        // path rates it computes: a low-pass keeps them to the band the loops can follow.
        specific_force_b +=
            filter_gain * (out.imu.accel - ekf->Estimate().accel_bias - specific_force_b);
      }
      if (out.gps_new) {
        absl::StatusOr<EkfUpdateResult> r = ekf->UpdateGps(out.gps);
        if (!r.ok()) return r.status();
      }
      if (out.baro_new) {
        absl::StatusOr<EkfUpdateResult> r = ekf->UpdateBaro(out.baro);
        if (!r.ok()) return r.status();
      }
      if (out.air_data_new) {
        airspeed_b = AirspeedFromAirData(out.air_data);
        vane_beta = out.air_data.beta;
        if (estimate_wind) {
          absl::Status s = wind_estimator->Update(out.air_data, ekf->Estimate());
          if (!s.ok()) return s;
        }
      }
    }
    const bool viability_due = k % viability_every == 0;
    const bool ndi_due = k % ndi_every == 0;
    if (viability_due || ndi_due) {
      if (config.perfect_measurements) {
        measurement = PerfectMeasurement(*plant);
      } else {
        const NavigationEstimate nav = ekf->Estimate();
        // delta_T: the engine control's own report, not estimated.
        measurement.x = aircraft::ReducedStateOf(nav.altitude, nav.velocity_o,
                                                 nav.q_ob.toRotationMatrix(), plant->delta_t());
        if (config.sideslip_from_vane) measurement.x.beta_k = vane_beta;
        measurement.omega_b = nav.omega_b;
        measurement.airspeed_b = airspeed_b;
        measurement.specific_force_b = specific_force_b;
        measurement.alpha_dot = 0.0;  // the alpha_dot terms are small; not estimated
      }
      estimate = measurement.x;
    }
    if (viability_due) {
      aircraft::ReducedState query = estimate;
      if (config.attitude_from_reference_model) {
        query.alpha_k = ndi->signals().attitude_rm[0];
        query.mu_k = ndi->signals().attitude_rm[2];
      }
      DecisionInputs inputs;
      if (estimate_wind && wind_estimator->initialised()) {
        wind_estimate_b = ekf->Estimate().q_ob.conjugate() * wind_estimator->wind_o();
        inputs.wind_estimate_b = wind_estimate_b;
      }
      const AutopilotCommand nominal = autopilot.Update(estimate, config.viability.period);
      if (config.viability.mode == ControllerMode::kSafetyFilter) {
        inputs.nominal = ControlCommand{nominal.alpha_k_c, nominal.mu_k_c, nominal.delta_t_c};
      }
      const ViabilityDecision previous = decision;
      absl::StatusOr<ViabilityDecision> d = viability->Decide(query, inputs);
      if (!d.ok()) {
        return absl::Status(
            d.status().code(),
            absl::StrFormat("t = %.2f s: feedback: %s", k * config.plant_dt, d.status().message()));
      }
      decision = *d;
      if (sum.feedback_queries > 0 &&
          (std::abs(decision.alpha_k_c - previous.alpha_k_c) > 0.5 * kDeg ||
           std::abs(decision.mu_k_c - previous.mu_k_c) > 0.5 * kDeg ||
           std::abs(decision.delta_t_c - previous.delta_t_c) > 0.01)) {
        ++switches;
      }
      if (decision.overriding) ++overrides;
      ++sum.feedback_queries;
    }
    if (ndi_due) {
      const NdiCommand command{decision.alpha_k_c, decision.beta_k_c, decision.mu_k_c,
                               decision.delta_t_c};
      const NdiOutput out = ndi->Update(measurement, command, plant->surfaces());
      held = {out.surfaces.aileron, out.surfaces.elevator, out.surfaces.rudder, out.delta_t};
    }
    switch (config.wind.kind) {
      case WindCase::kNone:
        break;
      case WindCase::kOptimal:
        wind = decision.worst_wind_b;
        break;
      case WindCase::kDryden:
        wind = dryden->Step();
        break;
    }
    if (k % record_every == 0) {
      FlightSample s;
      s.time = k * config.plant_dt;
      s.truth = plant->ReducedView();
      s.estimate = estimate;
      s.decision = decision;
      s.wind_b = wind;
      s.wind_estimate_b = wind_estimate_b;
      s.surfaces = plant->surfaces();
      absl::StatusOr<double> v = kernel.Value(KernelCoordinates(s.truth));
      if (!v.ok()) return v.status();
      s.value = *v;
      if (k == 0) sum.initial_value = s.value;
      if (s.value > sum.max_value) {
        sum.max_value = s.value;
        sum.time_of_max_value = s.time;
      }
      if (s.value > 0) {
        sum.left_kernel = true;
        sum.time_outside += config.record_period;
      }
      sum.max_alpha_error =
          std::max(sum.max_alpha_error, std::abs(estimate.alpha_k - s.truth.alpha_k));
      sum.max_mu_error = std::max(sum.max_mu_error, std::abs(estimate.mu_k - s.truth.mu_k));
      sum.max_h_error = std::max(sum.max_h_error, std::abs(estimate.h - s.truth.h));
      sum.max_v_error = std::max(sum.max_v_error, std::abs(estimate.v_k - s.truth.v_k));
      alpha_sq += std::pow(estimate.alpha_k - s.truth.alpha_k, 2);
      mu_sq += std::pow(estimate.mu_k - s.truth.mu_k, 2);
      wind_sq += (wind_estimate_b - wind).squaredNorm();
      ++error_samples;
      result.samples.push_back(s);
    }
    if (k == steps) break;
    plant->Step(held, wind);
    ++sum.plant_steps;
    if (progress && plant->time() >= next_progress) {
      progress(plant->time());
      ++next_progress;
    }
  }
  if (error_samples > 0) {
    sum.rms_alpha_error = std::sqrt(alpha_sq / error_samples);
    sum.rms_mu_error = std::sqrt(mu_sq / error_samples);
    sum.rms_wind_error = std::sqrt(wind_sq / error_samples);
  }
  sum.switches_per_second = switches / config.duration;
  sum.override_fraction =
      sum.feedback_queries > 0 ? static_cast<double>(overrides) / sum.feedback_queries : 0.0;
  sum.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return result;
}

absl::Status WriteTrajectoryCsv(const FlightResult& result, const std::string& path) {
  std::string csv = absl::StrFormat(
      "# viabsim trajectory: wind %s, kernel %s, seed %llu\n"
      "t_s,h_m,V_K_mps,gamma_K_deg,chi_K_deg,alpha_K_deg,beta_K_deg,mu_K_deg,delta_T_pct,"
      "est_h_m,est_V_K_mps,est_gamma_K_deg,est_chi_K_deg,est_alpha_K_deg,est_mu_K_deg,"
      "alpha_K_c_deg,mu_K_c_deg,delta_T_c_pct,u_W_mps,v_W_mps,w_W_mps,value,est_u_W_mps,"
      "est_v_W_mps,est_w_W_mps,overriding,lookahead_max,tied_controls,aileron_deg,elevator_deg,"
      "rudder_deg\n",
      WindCaseName(result.config.wind), result.kernel,
      static_cast<unsigned long long>(result.config.seed));
  for (const FlightSample& s : result.samples) {
    const aircraft::ReducedState& x = s.truth;
    const aircraft::ReducedState& e = s.estimate;
    absl::StrAppendFormat(
        &csv,
        "%.4f,%.3f,%.4f,%.5f,%.5f,%.5f,%.5f,%.5f,%.4f,%.3f,%.4f,%.5f,%.5f,%.5f,%.5f,"
        "%.4f,%.4f,%.3f,%.4f,%.4f,%.4f,%.6g,%.4f,%.4f,%.4f,%d,%.6g,%d,%.3f,%.3f,%.3f\n",
        s.time, x.h, x.v_k, x.gamma_k / kDeg, x.chi_k / kDeg, x.alpha_k / kDeg, x.beta_k / kDeg,
        x.mu_k / kDeg, 100 * x.delta_t, e.h, e.v_k, e.gamma_k / kDeg, e.chi_k / kDeg,
        e.alpha_k / kDeg, e.mu_k / kDeg, s.decision.alpha_k_c / kDeg, s.decision.mu_k_c / kDeg,
        100 * s.decision.delta_t_c, s.wind_b.x(), s.wind_b.y(), s.wind_b.z(), s.value,
        s.wind_estimate_b.x(), s.wind_estimate_b.y(), s.wind_estimate_b.z(),
        s.decision.overriding ? 1 : 0, s.decision.lookahead_max, s.decision.tied_controls,
        s.surfaces.aileron / kDeg, s.surfaces.elevator / kDeg, s.surfaces.rudder / kDeg);
  }
  return base::WriteFileAtomically(path, csv);
}

}  // namespace viab::sim
