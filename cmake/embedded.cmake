# SPDX-License-Identifier: BSD-3-Clause
# The embedded contract every firmware and hal translation unit is built with, on every target:
# no exceptions, no RTTI, Eigen without I/O. On the Cortex-M7 it also carries the MCU flags (the one
# place they are written), -O2 and section GC, and EIGEN_NO_MALLOC (an Eigen allocation is an
# assertion, never a silent malloc; NDEBUG stays off for that reason), and SVFC_CONSTRAINED_FLASH.
set(SVFC_MCU_FLAGS -mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb)

add_library(svfc_embedded_flags INTERFACE)
target_compile_options(svfc_embedded_flags INTERFACE -fno-exceptions -fno-rtti)
target_compile_definitions(svfc_embedded_flags INTERFACE EIGEN_NO_IO EIGEN_MAX_ALIGN_BYTES=16)
if(SVFC_BARE_METAL)
  # -O2: Eigen's -Os code was larger and three times slower.
  target_compile_options(svfc_embedded_flags INTERFACE ${SVFC_MCU_FLAGS}
    -O2 -ffunction-sections -fdata-sections -fno-threadsafe-statics -fno-use-cxa-atexit)
  target_link_options(svfc_embedded_flags INTERFACE ${SVFC_MCU_FLAGS})
  # SVFC_CONSTRAINED_FLASH: the 64 KiB image budget leaves out what controller_config.hpp names (check()
  # refuses a configuration that asks for it), for every translation unit of the build alike.
  target_compile_definitions(svfc_embedded_flags INTERFACE EIGEN_NO_MALLOC EIGEN_DONT_VECTORIZE SVFC_CONSTRAINED_FLASH=1)
endif()
