# libFuzzer targets for every grainlab parser (issue #9). Built only with -DGRAINLAB_FUZZ=ON and clang
# (configure preset "fuzz"); bench/fuzz/run.sh builds them, makes seed corpora and runs each for a
# bounded time. The whole project is then compiled with -fsanitize=fuzzer-no-link,address,undefined
# (top-level CMakeLists.txt), so the parsers' code is instrumented; only these executables link the
# libFuzzer main.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "GRAINLAB_FUZZ=ON needs clang (libFuzzer): use the 'fuzz' preset (clang++-14)")
endif()

set(GRAINLAB_FUZZ_TARGETS)
function(grainlab_fuzz_target name)
  add_executable(fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set(GRAINLAB_FUZZ_TARGETS ${GRAINLAB_FUZZ_TARGETS} fuzz_${name} PARENT_SCOPE)
endfunction()

grainlab_fuzz_target(csv grainlab::core)
grainlab_fuzz_target(model_toml grainlab::dem)
grainlab_fuzz_target(experiment_json grainlab::dem)
grainlab_fuzz_target(scan_csv grainlab::dem)
grainlab_fuzz_target(nrrd grainlab::io)
grainlab_fuzz_target(metaimage grainlab::io)
grainlab_fuzz_target(tiff grainlab::io)
grainlab_fuzz_target(raw grainlab::io)
grainlab_fuzz_target(imaged11 grainlab::xrd)
grainlab_fuzz_target(fusion_csv grainlab::fusion)
grainlab_fuzz_target(diagnose_model grainlab::diagnose)
add_custom_target(fuzz_all DEPENDS ${GRAINLAB_FUZZ_TARGETS})
