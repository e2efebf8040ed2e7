# SPDX-License-Identifier: BSD-3-Clause
# firmware/app: the thin application layer that wires the core to hal/ (ControlNode, platform-independent),
# and the Linux process svfc (linux/).
add_library(svfc_app INTERFACE)
target_include_directories(svfc_app INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(svfc_app INTERFACE svfc::core svfc::can_protocol svfc::hal_api)
add_library(svfc::app ALIAS svfc_app)

# The lockstep side channel between the firmware and the simulator: its wire contract (lockstep.hpp) and the
# firmware's step (lockstep_step.hpp, OS-free: svfc and the board's processor-in-the-loop image), header only.
add_library(svfc_lockstep INTERFACE)
target_include_directories(svfc_lockstep INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(svfc_lockstep INTERFACE svfc::hal_api svfc::app svfc::can_secured)
add_library(svfc::lockstep ALIAS svfc_lockstep)

if(NOT SVFC_BARE_METAL)
  # The firmware's configuration keys (hosted: strings, TOML files). svfc and the simulator both use it.
  add_library(svfc_config STATIC linux/src/config.cpp)
  target_include_directories(svfc_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/linux/include)
  target_link_libraries(svfc_config PUBLIC svfc::app PRIVATE svfc_tomlplusplus)
  # toml++ without exceptions: every error comes back as a value (the registry never throws).
  target_compile_definitions(svfc_config PRIVATE TOML_EXCEPTIONS=0)
  svfc_warnings(svfc_config)
  add_library(svfc::config ALIAS svfc_config)
endif()

if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_executable(svfc linux/svfc_main.cpp)
  target_link_libraries(svfc PRIVATE svfc::app svfc::config svfc::lockstep svfc_hal_socketcan svfc::can_secured
    svfc::secoc_keyfile CLI11::CLI11
    nlohmann_json::nlohmann_json svfc::build_info)
  svfc_warnings(svfc)
endif()
