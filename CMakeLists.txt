# SPDX-License-Identifier: BSD-3-Clause
# svfc: event-triggered terminal sliding mode attitude control for a supercavitating vehicle.
cmake_minimum_required(VERSION 3.25)
project(svfc VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SVFC_WERROR "Treat warnings as errors" OFF)
option(SVFC_BUILD_SIM "Build the host simulator sim_host/ (host builds only)" ON)
option(SVFC_BUILD_TESTS "Build the GoogleTest suites" ON)
option(SVFC_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(SVFC_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(SVFC_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; ASan + UBSan; the fuzz preset)" OFF)

include(cmake/warnings.cmake)
# The Linux builds evaluate a * b + c as written (GCC fuses it by default wherever the target has FMA): the
# host (x86-64's baseline has no FMA, so nothing changes there) and the aarch64 svfc then compute the same
# double arithmetic but for Eigen's NEON kernels, which fuse by intrinsic (docs/pil.md). The bare-metal
# image keeps the Cortex-M7's fused single-precision arithmetic.
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_compile_options(-ffp-contract=off)
endif()
# The version and commit the programs report (--version, summary.json): regenerated at every build.
set(SVFC_BUILD_INFO_DIR ${CMAKE_BINARY_DIR}/generated)
add_custom_target(svfc_build_info_header
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${SVFC_BUILD_INFO_DIR}/svfc/build_info.hpp
          -DVERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/build_info.cmake
  BYPRODUCTS ${SVFC_BUILD_INFO_DIR}/svfc/build_info.hpp
  COMMENT "svfc/build_info.hpp: version and commit")
add_library(svfc_build_info INTERFACE)
target_include_directories(svfc_build_info INTERFACE ${SVFC_BUILD_INFO_DIR})
add_dependencies(svfc_build_info svfc_build_info_header)
add_library(svfc::build_info ALIAS svfc_build_info)
if(SVFC_BUILD_TESTS)
  enable_testing()
endif()

# Bare metal (Cortex-M7): the core, the app layer and the board images only; the simulator, the
# benchmarks and GoogleTest need a hosted platform.
if(CMAKE_SYSTEM_NAME STREQUAL "Generic")
  set(SVFC_BARE_METAL ON)
else()
  set(SVFC_BARE_METAL OFF)
endif()
set(SVFC_WITH_SIM ${SVFC_BUILD_SIM})
set(SVFC_WITH_BENCHMARKS ${SVFC_BUILD_BENCHMARKS})
if(SVFC_BARE_METAL)
  set(SVFC_WITH_SIM OFF)
  set(SVFC_WITH_BENCHMARKS OFF)
endif()

# Header-only dependencies through their CMake packages. Their headers are architecture-free, so a
# cross build takes the host's packages (NO_CMAKE_FIND_ROOT_PATH: the sysroot has none).
find_package(Eigen3 3.4 REQUIRED NO_MODULE NO_CMAKE_FIND_ROOT_PATH)
if(NOT SVFC_BARE_METAL)
  find_package(CLI11 REQUIRED NO_CMAKE_FIND_ROOT_PATH)
  find_package(nlohmann_json 3.10 REQUIRED NO_CMAKE_FIND_ROOT_PATH)
  # toml++'s package lives under the host's multiarch directory and points at its shared library; the
  # project uses toml++ in its header-only mode, which needs only the (architecture-free) header.
  find_path(SVFC_TOMLPP_INCLUDE toml++/toml.h PATHS /usr/include NO_CMAKE_FIND_ROOT_PATH REQUIRED)
  add_library(svfc_tomlplusplus INTERFACE)
  target_include_directories(svfc_tomlplusplus SYSTEM INTERFACE ${SVFC_TOMLPP_INCLUDE})
  target_compile_definitions(svfc_tomlplusplus INTERFACE TOML_HEADER_ONLY=1)
endif()
include(cmake/embedded.cmake)
include(cmake/layering.cmake)

if(SVFC_SANITIZE)
  # vptr checks need RTTI, which the firmware and hal libraries are built without.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=vptr -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined -fno-sanitize=vptr)
  # GCC 12 reports false maybe-uninitialized errors inside libstdc++ (std::regex, std::function) when the
  # sanitizers instrument it; the plain presets keep the warning.
  add_compile_options(-Wno-maybe-uninitialized)
endif()
if(SVFC_FUZZ)
  # libFuzzer comes with clang. Every translation unit gets the fuzzer's coverage instrumentation and
  # ASan + UBSan (no recovery: any report is a finding); the fuzz targets link the fuzzer's main
  # (tests/fuzz). vptr checks need RTTI, which the firmware and hal libraries are built without.
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SVFC_FUZZ needs clang (libFuzzer): use the fuzz preset")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize=vptr -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize=vptr)
endif()

# Dependencies point down: common <- hal <- firmware <- sim_host; tools, tests and benchmarks on top.
add_subdirectory(common)
add_subdirectory(hal)
add_subdirectory(firmware)
if(SVFC_WITH_SIM)
  add_subdirectory(sim_host)
endif()
if(NOT SVFC_BARE_METAL AND NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(tools)
endif()

if(SVFC_BUILD_TESTS)
  if(SVFC_BARE_METAL)
    # GoogleTest does not run bare metal: the board's self-test image is the test (firmware/board).
  else()
    add_subdirectory(tests)
  endif()
endif()
if(SVFC_WITH_BENCHMARKS AND SVFC_WITH_SIM)
  add_subdirectory(benchmarks)
endif()

svfc_check_layering()
