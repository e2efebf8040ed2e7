# SPDX-License-Identifier: BSD-3-Clause
# tests/: GoogleTest suites mirroring the source tree. Labels: unit, closed_loop, hil (needs vcan), fuzz.
if(SVFC_FUZZ)
  # The fuzz preset builds and runs the libFuzzer targets only (tests/fuzz).
  add_subdirectory(fuzz)
  return()
endif()
find_package(GTest CONFIG)
if(NOT GTest_FOUND)
  # Cross builds: the sysroot has no GoogleTest package, so it is built for the target from the sources
  # Debian's googletest package ships (the same version as the host's libgtest-dev).
  find_path(SVFC_GTEST_SOURCE_DIR CMakeLists.txt PATHS /usr/src/googletest NO_DEFAULT_PATH NO_CMAKE_FIND_ROOT_PATH REQUIRED)
  set(CMAKE_POLICY_DEFAULT_CMP0077 NEW)  # let the option() defaults below stand
  set(INSTALL_GTEST OFF)
  set(BUILD_GMOCK OFF)
  add_subdirectory(${SVFC_GTEST_SOURCE_DIR} ${CMAKE_BINARY_DIR}/googletest EXCLUDE_FROM_ALL)
endif()
include(GoogleTest)

function(svfc_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  svfc_warnings(${name})
  gtest_discover_tests(${name} PROPERTIES LABELS ${T_LABEL} DISCOVERY_TIMEOUT 120 DISCOVERY_MODE PRE_TEST)
endfunction()

svfc_test(sim_host_tests LABEL unit
  SOURCES sim_host/plant_test.cpp sim_host/config_test.cpp sim_host/nodes_test.cpp sim_host/wire_bits_test.cpp
          sim_host/trace_writer_test.cpp sim_host/sensor_model_test.cpp sim_host/faults_test.cpp
  LIBS svsim_runners svsim_config svsim_plant svsim_nodes svsim_output svsim_faults)

svfc_test(firmware_core_tests LABEL unit
  SOURCES firmware/core_test.cpp firmware/kinematics_test.cpp firmware/law_hand_test.cpp firmware/allocation_test.cpp
          firmware/conditioning_test.cpp firmware/float_path_test.cpp firmware/command_curve_test.cpp
  LIBS svfc::core)
target_include_directories(firmware_core_tests PRIVATE support)

# Replaces malloc/operator new to count them: its own executable. The sanitizers own malloc, so this suite
# is built in the plain presets (scripts/test.sh runs it in host-release and aarch64) and not under host-asan.
if(NOT SVFC_SANITIZE)
  svfc_test(firmware_no_alloc_tests LABEL unit
    SOURCES firmware/no_alloc_test.cpp support/counting_allocator.cpp
    LIBS svfc::core svsim_plant)
  target_include_directories(firmware_no_alloc_tests PRIVATE support)
endif()

# The closed-loop suites: host builds (a cross build's test preset runs the unit tests; the closed loop on aarch64
# is the aarch64 svfc against svsim over vcan, tests/scripts/aarch64_hil_test.sh).
if(NOT CMAKE_CROSSCOMPILING)
  svfc_test(closed_loop_tests LABEL closed_loop
    SOURCES sim_host/closed_loop_test.cpp
    LIBS svsim_runners svsim_app)

  svfc_test(flight_tests LABEL closed_loop
    SOURCES sim_host/flight_test.cpp
    LIBS svsim_runners svsim_scenarios)

  svfc_test(campaign_tests LABEL closed_loop
    SOURCES sim_host/campaign_test.cpp
    LIBS svsim_campaign)
endif()
# The command-line campaign tests start svsim from bash: host builds only (a cross-built svsim needs the
# emulator, which these scripts do not put in front of it; the campaign engine itself runs in campaign_tests).
if(NOT CMAKE_CROSSCOMPILING)
  add_test(NAME sweep_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/sweep_cli_test.sh $<TARGET_FILE:svsim>)
  set_tests_properties(sweep_cli PROPERTIES LABELS closed_loop)
  add_test(NAME campaign_report COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/campaign_report_test.sh $<TARGET_FILE:svsim>)
  set_tests_properties(campaign_report PROPERTIES LABELS closed_loop)
  add_test(NAME bad_input COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/bad_input_test.sh $<TARGET_FILE:svsim>
                                  $<TARGET_FILE:svfc>)
  set_tests_properties(bad_input PROPERTIES LABELS closed_loop)
  # svsim run --codec --candump through tools/candump_decode.py (Debian's python3-canmatrix) against the trace.
  add_test(NAME candump_decode COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/candump_decode_test.py
                                       $<TARGET_FILE:svsim> ${PROJECT_SOURCE_DIR})
  set_tests_properties(candump_decode PROPERTIES LABELS closed_loop)
  # tools/plot_run.py and tools/plot_figures.py on svsim's outputs (Debian's python3-matplotlib).
  add_test(NAME plot_tools COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/plot_tools_test.py
                                   $<TARGET_FILE:svsim> ${PROJECT_SOURCE_DIR})
  set_tests_properties(plot_tools PROPERTIES LABELS closed_loop)
endif()

svfc_test(hal_tests LABEL unit
  SOURCES hal/protocol_test.cpp hal/codec_golden_test.cpp hal/dbc_values_test.cpp
  LIBS svfc::can_protocol svfc::can_secured svfc_hal_inprocess)
target_compile_definitions(hal_tests PRIVATE SVFC_DBC_PATH="${PROJECT_SOURCE_DIR}/hal/can/svfc.dbc")
# The DBC through another project's parser (Debian's python3-canmatrix, scripts/setup.sh installs it).
if(NOT CMAKE_CROSSCOMPILING)
  add_test(NAME dbc_external COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/dbc_external_test.py
                                     ${PROJECT_SOURCE_DIR}/hal/can/svfc.dbc)
  set_tests_properties(dbc_external PROPERTIES LABELS unit)
endif()
target_include_directories(hal_tests PRIVATE support)

# SecOC-style authentication: AES/CMAC vectors, both backends, freshness, sync; the key file (hosted).
svfc_test(hal_secoc_tests LABEL unit
  SOURCES hal/secoc_test.cpp hal/secoc_key_file_test.cpp
  LIBS svfc::secoc svfc::secoc_keyfile)
# The authenticated frame path of the protocol (hal/can/secured.hpp).
svfc_test(hal_secured_tests LABEL unit
  SOURCES hal/secured_test.cpp
  LIBS svfc::can_secured svfc_hal_inprocess)
if(NOT SVFC_SANITIZE)
  svfc_test(hal_secoc_no_alloc_tests LABEL unit
    SOURCES hal/secoc_no_alloc_test.cpp support/counting_allocator.cpp
    LIBS svfc::secoc)
  target_include_directories(hal_secoc_no_alloc_tests PRIVATE support)
endif()

# SLCAN over a byte stream: the line codec and the bus (hal/slcan).
svfc_test(hal_slcan_tests LABEL unit
  SOURCES hal/slcan_test.cpp
  LIBS svfc::hal_slcan)

# The SocketCAN backend's error naming, which needs no interface.
svfc_test(hal_socketcan_unit_tests LABEL unit
  SOURCES hal/socketcan_errno_test.cpp
  LIBS svfc_hal_socketcan)

# Host-in-the-loop over real vcan: label hil, run inside the VM by scripts/test.sh from host-release (and the
# coverage presets); not built under the sanitizers or for a cross target, whose presets never run label hil.
if(NOT SVFC_SANITIZE AND NOT CMAKE_CROSSCOMPILING)
  svfc_test(hil_tests LABEL hil
    SOURCES sim_host/hil_test.cpp hal/socketcan_test.cpp
    LIBS svsim_app svfc_hal_socketcan svfc_can_protocol)
  target_compile_definitions(hil_tests PRIVATE SVFC_BIN_PATH="$<TARGET_FILE:svfc>" SVFC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(hil_tests svfc)
endif()

svfc_test(firmware_app_tests LABEL unit
  SOURCES firmware/control_node_test.cpp firmware/control_node_modes_test.cpp firmware/coasting_test.cpp firmware/actuator_failure_test.cpp
          firmware/pacer_test.cpp
  LIBS svfc::app svfc_hal_inprocess)
target_include_directories(firmware_app_tests PRIVATE support)

svfc_test(board_selftest_tests LABEL unit
  SOURCES firmware/selftest_test.cpp
  LIBS svfc::selftest)

svfc_test(svfc_cli_tests LABEL unit
  SOURCES firmware/svfc_cli_test.cpp
  LIBS svfc::common)
# A cross build starts svfc through the same emulator ctest uses for the tests themselves.
list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " SVFC_EMULATOR)
target_compile_definitions(svfc_cli_tests PRIVATE SVFC_BIN_PATH="$<TARGET_FILE:svfc>" SVFC_EMULATOR="${SVFC_EMULATOR}")
add_dependencies(svfc_cli_tests svfc)

# Dependencies point down: no include from a layer above (the link graph is checked at configure time).
if(TARGET svfc_frame_campaign)
  add_test(NAME frame_campaign COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/frame_campaign_test.sh
                                       $<TARGET_FILE:svfc_frame_campaign>)
  set_tests_properties(frame_campaign PROPERTIES LABELS unit)
endif()
add_test(NAME layering_includes COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layering_test.sh)
set_tests_properties(layering_includes PROPERTIES LABELS unit)

# The fuzz targets' harnesses replay their seed corpora once under this preset (the fuzz preset fuzzes them,
# from the same corpora, under ASan + UBSan: so not under the sanitizers here, where the replay would repeat it).
if(NOT CMAKE_CROSSCOMPILING AND NOT SVFC_SANITIZE)
  add_subdirectory(fuzz)
endif()
