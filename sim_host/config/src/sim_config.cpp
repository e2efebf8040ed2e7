// SPDX-License-Identifier: BSD-3-Clause
#include "svsim/config/sim_config.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>
#include <type_traits>

namespace svsim {
namespace {

namespace cfgk = svfc::config;
using cfgk::format_number;
using Key = cfgk::Key<SimConfig>;

const cfgk::VehicleField* vehicle_field(std::string_view name) {
  for (const cfgk::VehicleField& f : cfgk::vehicle_fields()) {
    if (name == f.name) return &f;
  }
  return nullptr;
}

cfgk::Registry<SimConfig> build_registry() {
  using svfc::model::VehicleParams;
  cfgk::Registry<SimConfig> r;
  r.add_all(cfgk::firmware_registry(), [](SimConfig& c) -> cfgk::FirmwareConfig& { return c.firmware; });
  // Model mismatch: the plant's own vehicle values and factors.
  for (const cfgk::VehicleField& f : cfgk::vehicle_fields()) {
    const std::string name = f.name;
    r.add({"plant.vehicle." + name, std::string("plant's own ") + f.help + " (default: vehicle." + name + ")",
           [name, range = f.range](SimConfig& c, std::string_view v) {
             double x = 0.0;
             std::string why = cfgk::parse_number(v, range, x);
             if (why.empty()) c.plant_vehicle_set[name] = x;
             return why;
           },
           [&f, name](const SimConfig& c) {
             const auto it = c.plant_vehicle_set.find(name);
             VehicleParams p = c.firmware.controller.vehicle;
             return format_number(it != c.plant_vehicle_set.end() ? it->second : cfgk::field_of(p, f));
           }});
  }
  std::vector<std::string> scaled{"inertia"};
  for (const cfgk::VehicleField& f : cfgk::vehicle_fields()) scaled.emplace_back(f.name);
  for (const std::string& name : scaled) {
    r.add({"plant.scale." + name,
           name == "inertia" ? std::string("factor on the plant's Jx, Jy and Jz") : "factor on the plant's " + name,
           [name](SimConfig& c, std::string_view v) {
             double x = 0.0;
             std::string why = cfgk::parse_number(v, cfgk::positive(), x);
             if (why.empty()) c.plant_vehicle_scale[name] = x;
             return why;
           },
           [name](const SimConfig& c) {
             const auto it = c.plant_vehicle_scale.find(name);
             return format_number(it != c.plant_vehicle_scale.end() ? it->second : 1.0);
           }});
  }
  // Plant switches.
  r.add(cfgk::choice_key<SimConfig, Dynamics>("model.dynamics",
                                              "full translational dynamics or attitude-only (v = w = 0)",
                                              [](SimConfig & c) -> auto& { return c.plant.dynamics; },
                                              {{"full", Dynamics::full}, {"attitude-only", Dynamics::attitude_only}}));
  r.add(cfgk::choice_key<SimConfig, DisturbanceProfile>("disturbance.profile", "Mf: none, Sec. 4.2 reading A or B",
                                                        [](SimConfig & c) -> auto& { return c.plant.disturbance; },
                                                        {{"none", DisturbanceProfile::none},
                                                         {"reading-a", DisturbanceProfile::reading_a},
                                                         {"reading-b", DisturbanceProfile::reading_b}}));
  r.add(cfgk::choice_key<SimConfig, DisturbanceUnits>(
      "disturbance.units", "Mf as angular acceleration (eq. 18) or torque (divided by J)",
      [](SimConfig & c) -> auto& { return c.plant.disturbance_units; },
      {{"acceleration", DisturbanceUnits::acceleration}, {"torque", DisturbanceUnits::torque}}));
  const auto num = [&r](std::string key, std::string help, auto member, cfgk::Range range) {
    r.add(cfgk::number_key<SimConfig>(std::move(key), std::move(help), member, range));
  };
  num(
      "plant.dt_s", "RK4 sub-step", [](SimConfig& c) -> double& { return c.plant.substep_s; }, cfgk::positive());
  num(
      "plant.rate_limit_rad_s", "divergence envelope for |p|,|q|,|r|",
      [](SimConfig& c) -> double& { return c.plant.rate_limit_rad_s; }, cfgk::positive());
  num(
      "plant.speed_limit_m_s", "divergence envelope for |v|,|w|",
      [](SimConfig& c) -> double& { return c.plant.speed_limit_m_s; }, cfgk::positive());
  // The simulated actuators.
  r.add(cfgk::choice_key<SimConfig, ActuatorModel>("actuator.model", "ideal (the paper) or servo (limits and lag)",
                                                   [](SimConfig & c) -> auto& { return c.actuators.model; },
                                                   {{"ideal", ActuatorModel::ideal}, {"servo", ActuatorModel::servo}}));
  num(
      "actuator.cavitator.travel_rad", "servo travel limit",
      [](SimConfig& c) -> double& { return c.actuators.cavitator.travel_rad; }, cfgk::positive());
  num(
      "actuator.cavitator.slew_rad_s", "servo slew-rate limit",
      [](SimConfig& c) -> double& { return c.actuators.cavitator.slew_rad_s; }, cfgk::positive());
  num(
      "actuator.cavitator.lag_s", "servo first-order time constant",
      [](SimConfig& c) -> double& { return c.actuators.cavitator.lag_s; }, cfgk::positive());
  num(
      "actuator.fin.travel_rad", "servo travel limit (each fin)",
      [](SimConfig& c) -> double& { return c.actuators.fin.travel_rad; }, cfgk::positive());
  num(
      "actuator.fin.slew_rad_s", "servo slew-rate limit (each fin)",
      [](SimConfig& c) -> double& { return c.actuators.fin.slew_rad_s; }, cfgk::positive());
  num(
      "actuator.fin.lag_s", "servo first-order time constant (each fin)",
      [](SimConfig& c) -> double& { return c.actuators.fin.lag_s; }, cfgk::positive());
  num(
      "actuator.feedback_ms",
      "each actuator node's position report (ACT_FB) period, rounded to whole control periods; 0: none",
      [](SimConfig& c) -> double& { return c.actuators.feedback_ms; }, cfgk::non_negative());
  // The emulated sensor's errors.
  const auto sensor3 = [&r](const char* name, const char* help, std::array<double, 3> SensorConfig::*f,
                            cfgk::Range range) {
    r.add(cfgk::array_key<SimConfig, 3>(
        std::string("sensor.") + name, help, [f](SimConfig& c) -> std::array<double, 3>& { return c.sensor.*f; },
        range));
  };
  const auto sensor2 = [&r](const char* name, const char* help, std::array<double, 2> SensorConfig::*f,
                            cfgk::Range range) {
    r.add(cfgk::array_key<SimConfig, 2>(
        std::string("sensor.") + name, help, [f](SimConfig& c) -> std::array<double, 2>& { return c.sensor.*f; },
        range));
  };
  sensor3("noise_attitude_rad", "attitude noise, standard deviation per axis", &SensorConfig::noise_attitude_rad,
          cfgk::non_negative());
  sensor3("bias_attitude_rad", "attitude bias per axis", &SensorConfig::bias_attitude_rad, cfgk::any_finite());
  sensor3("noise_rate_rad_s", "body-rate noise, standard deviation", &SensorConfig::noise_rate_rad_s,
          cfgk::non_negative());
  sensor3("bias_rate_rad_s", "body-rate bias", &SensorConfig::bias_rate_rad_s, cfgk::any_finite());
  sensor2("noise_velocity_m_s", "body-velocity (v, w) noise, standard deviation", &SensorConfig::noise_velocity_m_s,
          cfgk::non_negative());
  sensor2("bias_velocity_m_s", "body-velocity (v, w) bias", &SensorConfig::bias_velocity_m_s, cfgk::any_finite());
  // The sensor suite in the IMU noise model's terms: a preset, and any of its values overridden by key.
  r.add(cfgk::choice_key<SimConfig, SensorPreset>(
      "sensor.preset", "the sensor suite: ideal (exact), tactical (FOG IMU + aided INS), mems (docs/sensing.md)",
      [](SimConfig & c) -> auto& { return c.sensor.preset; },
      {{"ideal", SensorPreset::ideal}, {"tactical", SensorPreset::tactical}, {"mems", SensorPreset::mems}}));
  const auto model_array = [&r](const char* name, const char* help, auto field, cfgk::Range range) {
    using Array = std::remove_reference_t<decltype(SensorModel{}.*field)>;
    constexpr std::size_t n = std::tuple_size_v<Array>;
    r.add({std::string("sensor.") + name, std::string(help) + " (default: the preset's)",
           [field, range](SimConfig& c, std::string_view v) {
             double x[n];
             std::string why = cfgk::parse_numbers(v, range, n, true, x);
             if (why.empty()) {
               for (std::size_t i = 0; i < n; ++i) (c.sensor.overrides.*field)[i] = x[i];
             }
             return why;
           },
           [field](const SimConfig& c) {
             const SensorModel m = c.sensor.model();
             std::string out;
             for (std::size_t i = 0; i < n; ++i) {
               if (i != 0) out += ',';
               out += format_number((m.*field)[i]);
             }
             return out;
           }});
  };
  const auto model_number = [&r](const char* name, const char* help, double SensorModel::*field, cfgk::Range range) {
    r.add({std::string("sensor.") + name, std::string(help) + " (default: the preset's)",
           [field, range](SimConfig& c, std::string_view v) {
             double x = 0.0;
             std::string why = cfgk::parse_number(v, range, x);
             if (why.empty()) c.sensor.overrides.*field = x;
             return why;
           },
           [field](const SimConfig& c) { return format_number(c.sensor.model().*field); }});
  };
  model_array("gyro.noise_density_rad_s_rthz", "gyro white rate noise density (angle random walk), rad/s/sqrt(Hz)",
              &SensorModel::gyro_noise_density_rad_s_rthz, cfgk::non_negative());
  model_array("gyro.bias_random_walk_rad_s2_rthz", "gyro bias random walk (rate random walk), rad/s^2/sqrt(Hz)",
              &SensorModel::gyro_bias_random_walk_rad_s2_rthz, cfgk::non_negative());
  model_array("gyro.turn_on_bias_rad_s", "gyro turn-on bias, 1 sigma, drawn once per run",
              &SensorModel::gyro_turn_on_bias_rad_s, cfgk::non_negative());
  model_array("ins.attitude_gm_sigma_rad", "INS attitude error: Gauss-Markov standard deviation",
              &SensorModel::ins_attitude_gm_sigma_rad, cfgk::non_negative());
  model_number("ins.attitude_gm_tau_s", "INS attitude error: Gauss-Markov correlation time (0: white)",
               &SensorModel::ins_attitude_gm_tau_s, cfgk::non_negative());
  model_array("ins.attitude_white_rad", "INS attitude white noise, 1 sigma per sample",
              &SensorModel::ins_attitude_white_rad, cfgk::non_negative());
  model_array("dvl.noise_m_s", "DVL body-velocity (v, w) white noise, 1 sigma per sample", &SensorModel::dvl_noise_m_s,
              cfgk::non_negative());
  model_array("dvl.turn_on_bias_m_s", "DVL velocity bias, 1 sigma, drawn once per run",
              &SensorModel::dvl_turn_on_bias_m_s, cfgk::non_negative());
  model_number("lsb_attitude_rad", "sensor output quantisation of the Euler angles (0: none)",
               &SensorModel::lsb_attitude_rad, cfgk::non_negative());
  model_number("lsb_rate_rad_s", "sensor output quantisation of the body rates (0: none)",
               &SensorModel::lsb_rate_rad_s, cfgk::non_negative());
  model_number("lsb_velocity_m_s", "sensor output quantisation of v and w (0: none)", &SensorModel::lsb_velocity_m_s,
               cfgk::non_negative());
  model_number("latency_s", "sensor latency, whole and fractional samples (at most 60 periods)",
               &SensorModel::latency_s, {0.0, 0.06, true, true});
  model_number("jitter_s", "sampling-instant jitter, uniform in +-jitter_s", &SensorModel::jitter_s,
               {0.0, 0.01, true, true});
  r.add(cfgk::flag_key<SimConfig>(
      "sensor.declare", "tell the firmware the sensor model's white noise (its sensing.* keys, where all are 0)",
      [](SimConfig & c) -> auto& { return c.sensor_declare; }));
  r.add({"sensor.seed", "seed of the sensor noise (a campaign sets it per run)",
         [](SimConfig& c, std::string_view v) {
           double x = 0.0;
           std::string why = cfgk::parse_number(v, {0.0, 1.8446744073709552e19, true}, x);
           if (why.empty() && x != std::floor(x)) why = "must be a whole number";
           if (why.empty()) c.sensor.seed = static_cast<std::uint64_t>(std::stoull(cfgk::Registry<int>::trim(v)));
           return why;
         },
         [](const SimConfig& c) { return std::to_string(c.sensor.seed); }});
  return r;
}

const cfgk::Registry<SimConfig>& registry() {
  static const cfgk::Registry<SimConfig> r = build_registry();
  return r;
}

const std::string kUnknown = "unknown key (svsim keys lists them all)";

[[noreturn]] void raise(const cfgk::Error& e) { throw ConfigError(e.message()); }

/// The plant's vehicle: the controller's model, then plant.vehicle.X, then plant.scale.X.
svfc::model::VehicleParams plant_vehicle(const SimConfig& c) {
  svfc::model::VehicleParams p = c.firmware.controller.vehicle;
  for (const auto& [name, value] : c.plant_vehicle_set) cfgk::field_of(p, *vehicle_field(name)) = value;
  for (const auto& [name, factor] : c.plant_vehicle_scale) {
    if (name == "inertia") {
      p.jx_kg_m2 *= factor;
      p.jy_kg_m2 *= factor;
      p.jz_kg_m2 *= factor;
    } else {
      cfgk::field_of(p, *vehicle_field(name)) *= factor;
    }
  }
  return p;
}

}  // namespace

/// A firmware sensing noise set by key is the firmware's own declaration from then on (finalize()).
void note_own_sensing(SimConfig& cfg, std::string_view key) {
  if (key.substr(0, 8) == "sensing." && key.find("_noise_") != std::string_view::npos) cfg.sensing_from_sensor = false;
}

void apply_setting(SimConfig& cfg, std::string_view key, std::string_view value) {
  if (std::optional<cfgk::Error> e = registry().apply(cfg, key, value, kUnknown)) raise(*e);
  note_own_sensing(cfg, cfgk::Registry<int>::trim(key));
}

void apply_assignment(SimConfig& cfg, std::string_view assignment) {
  if (std::optional<cfgk::Error> e = registry().apply_assignment(cfg, assignment, kUnknown)) raise(*e);
  note_own_sensing(cfg, cfgk::Registry<int>::trim(assignment.substr(0, assignment.find('='))));
}

void apply_file(SimConfig& cfg, const std::string& path) {
  if (std::optional<cfgk::Error> e = registry().apply_file(cfg, path, kUnknown)) raise(*e);
}

void finalize(SimConfig& cfg) {
  if (std::optional<cfgk::Error> e = cfgk::check(cfg.firmware)) raise(*e);
  if (std::optional<cfgk::Error> e = cfgk::load_reference_table(cfg.firmware)) raise(*e);
  cfg.plant.vehicle = plant_vehicle(cfg);
  if (!cfg.plant_vehicle_set.empty() || !cfg.plant_vehicle_scale.empty()) {
    // The plant's own vehicle must be a valid vehicle too; its problems are named by the plant's keys.
    cfgk::FirmwareConfig as_model = cfg.firmware;
    as_model.controller.vehicle = cfg.plant.vehicle;
    if (std::optional<cfgk::Error> e = cfgk::check(as_model)) {
      throw ConfigError("the plant's vehicle (after plant.vehicle.* and plant.scale.*): " + e->message());
    }
  }
  const double dt = cfg.firmware.controller.dt_s;
  cfg.sensor.sample_period_s = dt;
  // The firmware is told the sensor's datasheet noise unless its own sensing.* keys say otherwise.
  svfc::core::SensingConfig& fs = cfg.firmware.controller.sensing;
  const auto positive = [](double x) { return x > 0.0; };
  const bool own = !cfg.sensing_from_sensor &&
                   (fs.velocity_noise_m_s > 0.0 || std::any_of(fs.rate_noise_rad_s.begin(), fs.rate_noise_rad_s.end(), positive) ||
                    std::any_of(fs.attitude_noise_rad.begin(), fs.attitude_noise_rad.end(), positive));
  if (!own) {
    const DeclaredNoise d = cfg.sensor_declare ? declared_noise(cfg.sensor) : DeclaredNoise{};
    fs.rate_noise_rad_s = d.rate_rad_s;
    fs.attitude_noise_rad = d.attitude_rad;
    fs.velocity_noise_m_s = d.velocity_m_s;
    cfg.sensing_from_sensor = cfg.sensor_declare;
  }
  if (cfg.plant.substep_s > dt) throw ConfigError("key 'plant.dt_s': must not exceed controller.dt_s");
  const double ratio = dt / cfg.plant.substep_s;
  if (ratio > 1e6) {
    throw ConfigError(
        "key 'plant.dt_s': more than 10^6 RK4 sub-steps per control step (controller.dt_s / plant.dt_s = " +
        format_number(ratio) + ")");
  }
  if (std::abs(ratio - std::round(ratio)) > 1e-6 * ratio) {
    throw ConfigError("key 'plant.dt_s': controller.dt_s (" + format_number(dt) +
                      ") must be a whole multiple of plant.dt_s (" + format_number(cfg.plant.substep_s) + ")");
  }
}

std::vector<ConfigKey> list_keys() {
  const SimConfig defaults{};
  std::vector<ConfigKey> out;
  for (const Key& k : registry().keys()) {
    out.push_back({k.name, k.help, k.get(defaults), cfgk::firmware_registry().find(k.name) != nullptr});
  }
  return out;
}

std::string get_setting(const SimConfig& cfg, std::string_view key) {
  const std::optional<std::string> v = registry().get(cfg, key);
  if (!v) raise({std::string(key), kUnknown, {}});
  return *v;
}

std::vector<std::string> firmware_assignments(const SimConfig& cfg) {
  std::vector<std::string> out;
  for (const cfgk::Key<cfgk::FirmwareConfig>& k : cfgk::firmware_registry().keys()) {
    if (k.name == "model.inertia") continue;  // the inertia set travels as the vehicle.j* values themselves
    out.push_back(k.name + "=" + k.get(cfg.firmware));
  }
  return out;
}

}  // namespace svsim
