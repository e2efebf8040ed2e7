# SPDX-License-Identifier: BSD-3-Clause
# Cortex-M7 images for qemu's mps2-an500: the product images (budget: 128 KiB flash, 32 KiB RAM), the
# self-test (run by ctest under qemu-system-arm with semihosting) and the step-count images.
# Allocation and exceptions fail the link: any reference to these resolves to an undefined __wrap_ symbol.
set(SVFC_FORBIDDEN malloc free calloc realloc _malloc_r _free_r _Znwj _Znaj _ZdlPv _ZdaPv _ZdlPvj _ZdaPvj
    __cxa_allocate_exception __cxa_throw __cxa_begin_catch _Unwind_Resume __gxx_personality_v0)
set(SVFC_WRAPS "")
foreach(sym IN LISTS SVFC_FORBIDDEN)
  list(APPEND SVFC_WRAPS "-Wl,--wrap=${sym}")
endforeach()

add_library(svfc_board_mps2 OBJECT startup.cpp semihosting.cpp)
target_link_libraries(svfc_board_mps2 PRIVATE svfc_embedded_flags)
svfc_warnings(svfc_board_mps2)

function(svfc_m7_image name ldscript)
  add_executable(${name} ${ARGN} $<TARGET_OBJECTS:svfc_board_mps2>)
  set_target_properties(${name} PROPERTIES SUFFIX ".elf")
  target_link_libraries(${name} PRIVATE svfc::core svfc::app svfc::selftest svfc_embedded_flags)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_options(${name} PRIVATE --specs=nano.specs --specs=nosys.specs -nostartfiles
    -Wl,--gc-sections -Wl,-L${CMAKE_CURRENT_SOURCE_DIR} -Wl,-T${CMAKE_CURRENT_SOURCE_DIR}/${ldscript}
    -Wl,-Map=$<TARGET_FILE:${name}>.map -Wl,--print-memory-usage ${SVFC_WRAPS})
  set_target_properties(${name} PROPERTIES LINK_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${ldscript};${CMAKE_CURRENT_SOURCE_DIR}/sections.ld")
  svfc_warnings(${name})
  add_custom_command(TARGET ${name} POST_BUILD COMMAND ${CMAKE_SIZE} -A -d $<TARGET_FILE:${name}> > $<TARGET_FILE:${name}>.size
                     COMMAND ${CMAKE_SIZE} $<TARGET_FILE:${name}>)
endfunction()

# The product image: the node over SLCAN on UART0 (board_can.hpp, cmsdk_uart.cpp), paced by the samples.
svfc_m7_image(svfc_m7_product product.ld product_main.cpp cmsdk_uart.cpp)
target_link_libraries(svfc_m7_product PRIVATE svfc::can_protocol svfc::hal_slcan)
# The same product with authenticated frames: the node over a SecuredBus (portable AES-128-CMAC).
svfc_m7_image(svfc_m7_product_secured product.ld product_main.cpp cmsdk_uart.cpp)
target_link_libraries(svfc_m7_product_secured PRIVATE svfc::can_protocol svfc::can_secured svfc::secoc svfc::hal_slcan)
target_compile_definitions(svfc_m7_product_secured PRIVATE SVFC_PRODUCT_SECURED=1)
# Processor in the loop: the product's node, bus and drivers in the lockstep loop of svsim hil --target m7
# (the tick and acknowledgement over semihosting; docs/pil.md).
svfc_m7_image(svfc_m7_pil product.ld product_main.cpp cmsdk_uart.cpp)
target_link_libraries(svfc_m7_pil PRIVATE svfc::can_protocol svfc::can_secured svfc::secoc svfc::hal_slcan
  svfc::lockstep)
target_compile_definitions(svfc_m7_pil PRIVATE SVFC_PIL_LOCKSTEP=1)
svfc_m7_image(svfc_m7_selftest selftest.ld selftest_main.cpp)
# The step workload (controller alone, whole passes of the recorded closed loop: 1 and 2 passes of 2000).
svfc_m7_image(svfc_m7_steps_2000 selftest.ld step_count_main.cpp)
target_compile_definitions(svfc_m7_steps_2000 PRIVATE SVFC_STEPS=2000)
svfc_m7_image(svfc_m7_steps_4000 selftest.ld step_count_main.cpp)
target_compile_definitions(svfc_m7_steps_4000 PRIVATE SVFC_STEPS=4000)
# The self-test's closed loop (controller + embedded plant, 10 RK4 sub-steps per control step).
svfc_m7_image(svfc_m7_closed_loop_1000 selftest.ld step_count_main.cpp)
target_compile_definitions(svfc_m7_closed_loop_1000 PRIVATE SVFC_STEPS=1000 SVFC_CLOSED_LOOP)
svfc_m7_image(svfc_m7_closed_loop_2000 selftest.ld step_count_main.cpp)
target_compile_definitions(svfc_m7_closed_loop_2000 PRIVATE SVFC_STEPS=2000 SVFC_CLOSED_LOOP)

# SecOC (hal/secoc, portable AES-128-CMAC): the cost images (protect + verify of an 8-byte actuator frame,
# counted like the control step) and the product image with the module linked in (svfc_secoc_budget()
# kept alive), which must fit the same 128 KiB / 32 KiB budget with the same heap/exception-free link.
svfc_m7_image(svfc_m7_secoc_1000 selftest.ld secoc_count_main.cpp)
target_link_libraries(svfc_m7_secoc_1000 PRIVATE svfc::secoc)
target_compile_definitions(svfc_m7_secoc_1000 PRIVATE SVFC_FRAMES=1000)
svfc_m7_image(svfc_m7_secoc_3000 selftest.ld secoc_count_main.cpp)
target_link_libraries(svfc_m7_secoc_3000 PRIVATE svfc::secoc)
target_compile_definitions(svfc_m7_secoc_3000 PRIVATE SVFC_FRAMES=3000)
svfc_m7_image(svfc_m7_product_secoc product.ld product_main.cpp cmsdk_uart.cpp secoc_budget.cpp)
target_link_libraries(svfc_m7_product_secoc PRIVATE svfc::can_protocol svfc::secoc svfc::hal_slcan)
target_link_options(svfc_m7_product_secoc PRIVATE -Wl,--undefined=svfc_secoc_budget)

find_program(SVFC_QEMU_ARM qemu-system-arm REQUIRED)
set(SVFC_QEMU_M7 ${SVFC_QEMU_ARM} -M mps2-an500 -nographic -monitor none -serial none
    -semihosting-config enable=on,target=native)
# Passes on the image's exit status (semihosting) and, separately, its PASS line: see run_selftest.sh.
add_test(NAME m7_selftest COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_selftest.sh "${SVFC_QEMU_M7}"
         $<TARGET_FILE:svfc_m7_selftest>)
set_tests_properties(m7_selftest PROPERTIES LABELS "unit;m7" TIMEOUT 600)

# Guest instructions per control step: the step-count images under a TCG plugin built for the host.
find_program(SVFC_HOST_CC NAMES cc gcc REQUIRED NO_CMAKE_FIND_ROOT_PATH)
set(SVFC_INSN_PLUGIN ${CMAKE_CURRENT_BINARY_DIR}/qemu_insn_count.so)
add_custom_command(OUTPUT ${SVFC_INSN_PLUGIN}
  COMMAND ${SVFC_HOST_CC} -shared -fPIC -O2 -Wall -Wextra -Werror -o ${SVFC_INSN_PLUGIN}
          ${PROJECT_SOURCE_DIR}/tools/qemu_insn_plugin/insn_count.c
  DEPENDS ${PROJECT_SOURCE_DIR}/tools/qemu_insn_plugin/insn_count.c
  COMMENT "host TCG plugin qemu_insn_count.so")
# Per-function profile (development): qemu ... -plugin qemu_insn_profile.so,out=FILE, then
# tools/qemu_insn_plugin/profile_symbols.py folds FILE by the image's symbols.
set(SVFC_PROFILE_PLUGIN ${CMAKE_CURRENT_BINARY_DIR}/qemu_insn_profile.so)
add_custom_command(OUTPUT ${SVFC_PROFILE_PLUGIN}
  COMMAND ${SVFC_HOST_CC} -shared -fPIC -O2 -Wall -Wextra -Werror -o ${SVFC_PROFILE_PLUGIN}
          ${PROJECT_SOURCE_DIR}/tools/qemu_insn_plugin/insn_profile.c
  DEPENDS ${PROJECT_SOURCE_DIR}/tools/qemu_insn_plugin/insn_profile.c
  COMMENT "host TCG plugin qemu_insn_profile.so")
add_custom_target(svfc_qemu_insn_plugin ALL DEPENDS ${SVFC_INSN_PLUGIN} ${SVFC_PROFILE_PLUGIN})
add_test(NAME m7_instructions_per_step
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/count_instructions.sh "${SVFC_QEMU_M7}" ${SVFC_INSN_PLUGIN}
          $<TARGET_FILE:svfc_m7_steps_2000> $<TARGET_FILE:svfc_m7_steps_4000> 2000 1800)
set_tests_properties(m7_instructions_per_step PROPERTIES LABELS "unit;m7" TIMEOUT 300)
# The closed-loop self-test per control step (plant included), reported; the limit only catches a blow-up.
add_test(NAME m7_closed_loop_instructions_per_step
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/count_instructions.sh "${SVFC_QEMU_M7}" ${SVFC_INSN_PLUGIN}
          $<TARGET_FILE:svfc_m7_closed_loop_1000> $<TARGET_FILE:svfc_m7_closed_loop_2000> 1000 100000)
set_tests_properties(m7_closed_loop_instructions_per_step PROPERTIES LABELS "unit;m7" TIMEOUT 300)
# The product images' budget: 128 KiB flash, 32 KiB RAM (stack included); fails above it.
add_test(NAME m7_sizes COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_sizes.sh ${CMAKE_SIZE}
         $<TARGET_FILE:svfc_m7_product> 131072 32768)
set_tests_properties(m7_sizes PROPERTIES LABELS "unit;m7")
add_test(NAME m7_sizes_secured COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_sizes.sh ${CMAKE_SIZE}
         $<TARGET_FILE:svfc_m7_product_secured> 131072 32768)
set_tests_properties(m7_sizes_secured PROPERTIES LABELS "unit;m7")
add_test(NAME m7_sizes_pil COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_sizes.sh ${CMAKE_SIZE}
         $<TARGET_FILE:svfc_m7_pil> 131072 32768)
set_tests_properties(m7_sizes_pil PROPERTIES LABELS "unit;m7")

# Guest instructions per authenticated frame (sender protect() + receiver verify()); the counting script's
# "control step" is one frame here.
add_test(NAME m7_instructions_per_secoc_frame
  COMMAND bash -c "set -o pipefail; bash \"$0\" \"$@\" | sed 's/per control step/per authenticated frame (protect + verify)/'"
          ${CMAKE_CURRENT_SOURCE_DIR}/count_instructions.sh "${SVFC_QEMU_M7}" ${SVFC_INSN_PLUGIN}
          $<TARGET_FILE:svfc_m7_secoc_1000> $<TARGET_FILE:svfc_m7_secoc_3000> 2000 6000)
set_tests_properties(m7_instructions_per_secoc_frame PROPERTIES LABELS "unit;m7" TIMEOUT 300)
# The module's flash/RAM by object (portable AES, CMAC, SecOC layer), its stack use per function, and the
# product image with the module linked in.
add_test(NAME m7_secoc_sizes
  COMMAND bash -c "${CMAKE_SIZE} -A -d \"$0\" && cat \"$1\"/*.su && ${CMAKE_SIZE} -A -d \"$2\""
          $<TARGET_FILE:svfc_secoc> $<TARGET_FILE_DIR:svfc_secoc>/CMakeFiles/svfc_secoc.dir/src
          $<TARGET_FILE:svfc_m7_product_secoc>)
set_tests_properties(m7_secoc_sizes PROPERTIES LABELS "m7")
