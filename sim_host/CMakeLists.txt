# SPDX-License-Identifier: BSD-3-Clause
# sim_host/: the host simulator. plant/ (model, RK4, actuators), config/ (keys, files), output/ (CSV,
# JSON, traffic), runners/ (open loop, closed loop), app/ (the svsim command line).

add_library(svsim_plant STATIC plant/src/plant.cpp plant/src/actuators.cpp)
target_include_directories(svsim_plant PUBLIC plant/include)
target_link_libraries(svsim_plant PUBLIC svfc::model)
svfc_warnings(svsim_plant)

add_library(svsim_config STATIC config/src/sim_config.cpp)
target_include_directories(svsim_config PUBLIC config/include)
target_link_libraries(svsim_config PUBLIC svsim_plant svsim_nodes svfc::config)
svfc_warnings(svsim_config)

add_library(svsim_output STATIC output/src/csv.cpp output/src/step_record.cpp output/src/traffic.cpp output/src/wire_bits.cpp)
target_include_directories(svsim_output PUBLIC output/include)
find_package(Threads REQUIRED)
target_link_libraries(svsim_output PUBLIC svsim_plant svfc::hal_api nlohmann_json::nlohmann_json
  PRIVATE svfc::can_protocol Threads::Threads)
svfc_warnings(svsim_output)

add_library(svsim_scenarios STATIC scenarios/src/scenario.cpp)
target_include_directories(svsim_scenarios PUBLIC scenarios/include)
target_link_libraries(svsim_scenarios PUBLIC svsim_plant svfc::config PRIVATE svsim_config)
# Scenarios and profiles are data in the source tree (scenarios/, profiles/); $SVSIM_DATA_DIR overrides.
target_compile_definitions(svsim_scenarios PRIVATE SVSIM_DATA_DIR="${PROJECT_SOURCE_DIR}")
svfc_warnings(svsim_scenarios)

add_library(svsim_nodes STATIC nodes/src/nodes.cpp)
target_include_directories(svsim_nodes PUBLIC nodes/include)
target_link_libraries(svsim_nodes PUBLIC svsim_plant svfc::core svfc::can_protocol PRIVATE svfc::can_secured)
svfc_warnings(svsim_nodes)

add_library(svsim_faults STATIC faults/src/faults.cpp)
target_include_directories(svsim_faults PUBLIC faults/include)
target_link_libraries(svsim_faults PUBLIC svfc::hal_api PRIVATE svsim_config svfc::can_protocol)
svfc_warnings(svsim_faults)

add_library(svsim_campaign STATIC campaign/src/campaign.cpp)
target_include_directories(svsim_campaign PUBLIC campaign/include)
target_link_libraries(svsim_campaign PUBLIC svsim_runners svsim_config svsim_scenarios PRIVATE Threads::Threads)
svfc_warnings(svsim_campaign)

add_library(svsim_runners STATIC runners/src/open_loop.cpp runners/src/closed_loop.cpp runners/src/hil.cpp
  runners/src/firmware_process.cpp runners/src/auth.cpp)
target_include_directories(svsim_runners PUBLIC runners/include)
target_link_libraries(svsim_runners PUBLIC svsim_config svsim_output svsim_scenarios svsim_nodes svsim_faults svfc::core
  svfc::can_secured PRIVATE svfc::lockstep svfc_hal_socketcan svfc_hal_inprocess svfc::app svfc::secoc_keyfile)
svfc_warnings(svsim_runners)

add_library(svsim_app STATIC app/src/commands.cpp)
target_include_directories(svsim_app PUBLIC app/include)
target_link_libraries(svsim_app PRIVATE svsim_runners svsim_campaign svsim_config CLI11::CLI11 svfc::lockstep
                                        svfc::build_info)
svfc_warnings(svsim_app)

add_executable(svsim app/src/main.cpp)
target_link_libraries(svsim PRIVATE svsim_app)
svfc_warnings(svsim)
