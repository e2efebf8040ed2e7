# svfc: event-triggered terminal sliding mode attitude control for a supercavitating vehicle.
cmake_minimum_required(VERSION 3.25)
project(svfc VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SVFC_WERROR "Treat warnings as errors" OFF)
option(SVFC_BUILD_SIM "Build the host simulator sim_host/ (host builds only)" ON)
option(SVFC_BUILD_TESTS "Build the GoogleTest suites" ON)
option(SVFC_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(SVFC_SANITIZE "Build with AddressSanitizer and UBSan" OFF)

include(cmake/warnings.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

if(SVFC_SANITIZE)
  # vptr checks need RTTI, which the firmware and hal libraries are built without.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=vptr -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined -fno-sanitize=vptr)
  # GCC 12 reports false maybe-uninitialized errors inside libstdc++ (std::regex, std::function) when the
  # sanitizers instrument it; the plain presets keep the warning.
  add_compile_options(-Wno-maybe-uninitialized)
endif()

add_subdirectory(firmware)
add_subdirectory(hal)
if(SVFC_BUILD_SIM)
  add_subdirectory(sim_host)
endif()
add_subdirectory(firmware/app)

if(SVFC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SVFC_BUILD_BENCHMARKS AND SVFC_BUILD_SIM)
  add_subdirectory(benchmarks)
endif()
