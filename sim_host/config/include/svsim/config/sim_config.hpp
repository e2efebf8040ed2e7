// SPDX-License-Identifier: BSD-3-Clause
// Everything a simulator run can be configured with, as named keys: the firmware's own keys (the registry
// of firmware/app/linux, reached through SimConfig::firmware; svfc gets exactly these in host-in-the-loop
// runs) composed with the simulator's (plant, simulated actuators, disturbance). Defaults in the structs,
// overrides from a TOML file and from `--set KEY=VALUE`. A bad key or value throws ConfigError naming the
// key and the reason (the simulator's edge may throw; the firmware's registry never does).
//
// Model mismatch: `vehicle.*` configures the controller's model of the vehicle and, by default, the plant
// too; `plant.vehicle.X` gives the plant its own value of X and `plant.scale.X` multiplies the plant's X
// (after any plant.vehicle.X), so controller and plant can disagree by key or by factor.
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "svfc/app/config.hpp"
#include "svsim/nodes/nodes.hpp"
#include "svsim/plant/actuators.hpp"
#include "svsim/plant/plant.hpp"

namespace svsim {

struct SimConfig {
  svfc::config::FirmwareConfig firmware{};          ///< The firmware's configuration (controller, its vehicle model).
  PlantConfig plant{};                              ///< plant.vehicle is derived by finalize(): see the header comment.
  ActuatorConfig actuators{};                       ///< The simulated actuators (the plant's truth).
  SensorConfig sensor{};                            ///< The emulated sensor suite (preset, model, plain noise).
  bool sensor_declare = true;  ///< sensor.declare: the firmware's sensing.* from the sensor model (finalize()).
  /// The firmware's sensing.* noise came from the sensor model (finalize() re-derives it after a change of the
  /// model); false once any of them is set by key.
  bool sensing_from_sensor = false;
  std::map<std::string, double> plant_vehicle_set;  ///< plant.vehicle.X, by field name.
  std::map<std::string, double> plant_vehicle_scale;  ///< plant.scale.X, by field name ("inertia": all three J).
};

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ConfigKey {
  std::string key;
  std::string help;
  std::string default_value;
  bool firmware;  ///< One of the firmware's own keys (svfc accepts it).
};

/// Set one key from its textual value. Throws ConfigError("key 'K': reason").
void apply_setting(SimConfig& cfg, std::string_view key, std::string_view value);

/// Apply "KEY=VALUE".
void apply_assignment(SimConfig& cfg, std::string_view assignment);

/// Apply every key of a TOML file (tables give the dotted prefix). Throws ConfigError naming file, line and key.
void apply_file(SimConfig& cfg, const std::string& path);

/// Cross-key checks and derived values (the plant's vehicle from the model, the overrides and the scales).
/// Throws ConfigError naming the key.
void finalize(SimConfig& cfg);

/// Every key with its help text and default, in a stable order (the firmware's first).
[[nodiscard]] std::vector<ConfigKey> list_keys();

/// The value of a key in cfg, formatted as it would be written.
[[nodiscard]] std::string get_setting(const SimConfig& cfg, std::string_view key);

/// KEY=VALUE for every firmware key: what svfc must be given to run the same controller.
[[nodiscard]] std::vector<std::string> firmware_assignments(const SimConfig& cfg);

}  // namespace svsim
