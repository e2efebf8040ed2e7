#include "svsim/app/commands.hpp"

#include <CLI/CLI.hpp>

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "svsim/config/sim_config.hpp"
#include "svsim/runners/open_loop.hpp"

namespace svsim {
namespace {

/// Options every simulating subcommand shares: config file, --set, and the model switches as flags.
struct ModelOptions {
  std::string config_file;
  std::vector<std::string> sets;
  std::string inertia, immersion_sign, dynamics, disturbance, disturbance_units, actuator;
  double plant_dt = 0.0;
};

void add_model_options(CLI::App& app, ModelOptions& m) {
  app.add_option("--config", m.config_file, "TOML file of configuration keys (see `svsim keys`)")->check(CLI::ExistingFile);
  app.add_option("--set", m.sets, "Override one key, KEY=VALUE (repeatable; applied after --config)");
  app.add_option("--inertia", m.inertia, "Inertia set: swapped (default) | as-printed");
  app.add_option("--immersion-sign", m.immersion_sign, "Immersion angle alpha_nt + (plus|minus|zero) Rc_dot/V");
  app.add_option("--dynamics", m.dynamics, "full (default) | attitude-only");
  app.add_option("--disturbance", m.disturbance, "Mf profile: none | reading-a | reading-b");
  app.add_option("--disturbance-units", m.disturbance_units, "acceleration (default) | torque");
  app.add_option("--actuator", m.actuator, "Actuator model: ideal (default) | servo");
  app.add_option("--plant-dt", m.plant_dt, "RK4 sub-step in s (default 1e-4)");
}

/// Build the configuration: defaults, then scenario defaults, then the file, then flags, then --set.
SimConfig build_config(const ModelOptions& m, const std::vector<std::pair<std::string, std::string>>& extra) {
  SimConfig cfg{};
  if (!m.config_file.empty()) apply_file(cfg, m.config_file);
  const std::pair<const char*, const std::string*> named[] = {
      {"model.inertia", &m.inertia},         {"model.immersion_sign", &m.immersion_sign},
      {"model.dynamics", &m.dynamics},       {"disturbance.profile", &m.disturbance},
      {"disturbance.units", &m.disturbance_units}, {"actuator.model", &m.actuator}};
  for (const auto& [key, value] : named) {
    if (!value->empty()) apply_setting(cfg, key, *value);
  }
  if (m.plant_dt != 0.0) apply_setting(cfg, "plant.dt_s", std::to_string(m.plant_dt));
  for (const auto& [key, value] : extra) apply_setting(cfg, key, value);
  for (const std::string& s : m.sets) apply_assignment(cfg, s);
  finalize(cfg);
  return cfg;
}

Vec3 parse_triple(const std::string& text, const char* what) {
  std::stringstream ss(text);
  Vec3 v;
  char c1 = 0, c2 = 0;
  if (!(ss >> v.x() >> c1 >> v.y() >> c2 >> v.z()) || c1 != ',' || c2 != ',' || !(ss >> std::ws).eof() || !v.allFinite()) {
    throw ConfigError(std::string(what) + ": expected three comma-separated numbers (rad), got '" + text + "'");
  }
  return v;
}

int cmd_keys() {
  for (const ConfigKey& k : list_keys()) {
    std::cout << std::left << std::setw(34) << k.key << " default " << std::setw(18) << k.default_value << ' ' << k.help
              << '\n';
  }
  return kExitOk;
}

}  // namespace

int svsim_main(int argc, char** argv) {
  CLI::App app{"svsim: 6-DOF supercavitating vehicle simulator (Zhang et al. 2024, J. Mar. Sci. Eng. 12, 865)"};
  app.require_subcommand(1);

  // open-loop
  CLI::App* ol = app.add_subcommand("open-loop", "Run the plant under a zero-order-hold actuator schedule");
  ModelOptions ol_model;
  std::string schedule_path, traj_path, initial_attitude;
  OpenLoopOptions ol_opt;
  ol->add_option("--actuators", schedule_path, "CSV t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4 (s, rad); first row t = 0")
      ->required();
  ol->add_option("--duration", ol_opt.duration_s, "Simulated time, s")->required()->check(CLI::PositiveNumber);
  ol->add_option("--out", traj_path, "Trajectory CSV t,x,y,z,phi,theta,psi,v,w,p,q,r (SI, rad)")->required();
  ol->add_option("--initial-attitude", initial_attitude, "PHI,THETA,PSI in rad (default 0,0,0)");
  ol->add_option("--log-every", ol_opt.log_every, "Write every N-th sub-step (default 1)")->check(CLI::PositiveNumber);
  add_model_options(*ol, ol_model);

  CLI::App* keys = app.add_subcommand("keys", "List every configuration key with its default and meaning");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitUsage;
  }

  try {
    if (keys->parsed()) return cmd_keys();
    if (ol->parsed()) {
      const SimConfig cfg = build_config(ol_model, {});
      if (!initial_attitude.empty()) ol_opt.initial_euler_rad = parse_triple(initial_attitude, "--initial-attitude");
      const std::vector<ScheduleRow> schedule = read_schedule(schedule_path);
      std::ofstream out(traj_path);
      if (!out) {
        std::cerr << "svsim: cannot write " << traj_path << '\n';
        return kExitRuntime;
      }
      const State x = run_open_loop(cfg, schedule, ol_opt, out);
      std::cout << "open-loop: " << ol_opt.duration_s << " s simulated, final " << describe_state(x) << "\nwrote "
                << traj_path << '\n';
      return kExitOk;
    }
  } catch (const ConfigError& e) {
    std::cerr << "svsim: configuration error: " << e.what() << '\n';
    return kExitUsage;
  } catch (const DivergenceError& e) {
    std::cerr << "svsim: " << e.what() << '\n';
    return kExitDiverged;
  } catch (const std::exception& e) {
    std::cerr << "svsim: error: " << e.what() << '\n';
    return kExitRuntime;
  }
  return kExitUsage;
}

}  // namespace svsim
