# SPDX-License-Identifier: BSD-3-Clause
# tests/fuzz: one libFuzzer target per entry point that takes outside input (docs/reliability.md, "Fuzzing").
#   fuzz preset (SVFC_FUZZ, clang): fuzz_NAME, instrumented for libFuzzer with ASan + UBSan; ctest runs each
#     for SVFC_FUZZ_SECONDS from its seed corpus corpus/NAME (label fuzz) through run_target.sh, and
#     scripts/fuzz.sh runs them long.
#   the other unsanitized host presets: fuzz_replay_NAME, the same harness with a plain main (replay_main.cpp) that runs
#     each seed once under the preset's own checks, label unit (not under host-asan: the fuzz preset runs the
#     corpora under ASan + UBSan already); and
#     svfc_fuzz_corpus, which writes the seed corpora and dictionaries (the test fuzz_corpus_current checks
#     that the committed ones are what it writes).
set(SVFC_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs under ctest (fuzz preset)")
set(SVFC_FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)

if(SVFC_FUZZ)
  add_custom_target(svfc_fuzzers)
endif()

function(svfc_fuzz_target name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  if(SVFC_FUZZ)
    set(exe fuzz_${name})
    add_executable(${exe} fuzz_${name}.cpp)
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
    add_dependencies(svfc_fuzzers ${exe})
    add_test(NAME fuzz.${name}
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_target.sh $<TARGET_FILE:${exe}> ${SVFC_FUZZ_SECONDS}
                     ${CMAKE_BINARY_DIR}/fuzz-work)
    math(EXPR limit "${SVFC_FUZZ_SECONDS} + 300")
    set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT ${limit})
  else()
    set(exe fuzz_replay_${name})
    add_executable(${exe} fuzz_${name}.cpp replay_main.cpp)
    add_test(NAME fuzz_replay.${name} COMMAND ${exe} ${SVFC_FUZZ_CORPUS}/${name})
    set_tests_properties(fuzz_replay.${name} PROPERTIES LABELS unit)
  endif()
  target_include_directories(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${exe} PRIVATE SVFC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(${exe} PRIVATE ${F_LIBS})
  svfc_warnings(${exe})
  # The harnesses are warning-free under GCC and clang; the fuzz preset leaves SVFC_WERROR off because clang
  # warns about production code the GCC presets build with -Werror (e.g. -Wunused-private-field).
  target_compile_options(${exe} PRIVATE -Werror)
endfunction()

svfc_fuzz_target(codec LIBS svfc::can_protocol)
svfc_fuzz_target(control_node LIBS svfc::app svfc::config svfc_hal_inprocess)
svfc_fuzz_target(nodes LIBS svsim_nodes)
svfc_fuzz_target(config_set LIBS svfc::config svsim_config)
svfc_fuzz_target(config_toml LIBS svfc::config svsim_config)
svfc_fuzz_target(reference_table LIBS svfc::config)
svfc_fuzz_target(schedule LIBS svsim_runners)
svfc_fuzz_target(secure_link LIBS svfc::can_secured)

if(NOT SVFC_FUZZ)
  add_executable(svfc_fuzz_corpus make_corpus.cpp)
  target_include_directories(svfc_fuzz_corpus PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(svfc_fuzz_corpus PRIVATE SVFC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(svfc_fuzz_corpus PRIVATE svfc::can_protocol svsim_config)
  svfc_warnings(svfc_fuzz_corpus)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC 12 at -O3 reports impossible std::string overlaps in the corpus writer's string building
    # (-Wrestrict false positives, GCC bug 105329); the program is a test tool, not product code.
    target_compile_options(svfc_fuzz_corpus PRIVATE -Wno-restrict)
  endif()
  add_test(NAME fuzz_corpus_current
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/corpus_current.sh $<TARGET_FILE:svfc_fuzz_corpus>)
  set_tests_properties(fuzz_corpus_current PROPERTIES LABELS unit)
endif()
