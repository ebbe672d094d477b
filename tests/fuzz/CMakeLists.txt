# libFuzzer targets, one per parser of a user's file or a plugin's answer (README, "Fuzzing and
# sanitizers"; scripts/fuzz.sh builds them into build-fuzz/ and runs each with its seed corpus
# from corpus/<name>/). Only with -DGROP_FUZZ=ON and clang: the top-level CMakeLists.txt then
# instruments every target for coverage and with ASan + UBSan, and these link libFuzzer's main.
add_custom_target(grop_fuzzers)

function(grop_add_fuzzer name)
  add_executable(${name} ${name}.cc ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE grop_core)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  add_dependencies(grop_fuzzers ${name})
endfunction()

grop_add_fuzzer(fuzz_pair_list)
grop_add_fuzzer(fuzz_pair_list_depth)
grop_add_fuzzer(fuzz_depth)
grop_add_fuzzer(fuzz_results)
grop_add_fuzzer(fuzz_npy)
grop_add_fuzzer(fuzz_options ${PROJECT_SOURCE_DIR}/grop/exec_method.cc)
grop_add_fuzzer(fuzz_sweep_spec)
target_link_libraries(fuzz_sweep_spec PRIVATE grop_reports)
grop_add_fuzzer(fuzz_exec_answer ${PROJECT_SOURCE_DIR}/grop/exec_method.cc)
grop_add_fuzzer(fuzz_provenance)
target_link_libraries(fuzz_provenance PRIVATE grop_reports)
grop_add_fuzzer(fuzz_bop)
grop_add_fuzzer(fuzz_views)
find_package(assimp REQUIRED)
grop_add_fuzzer(fuzz_mesh)
target_link_libraries(fuzz_mesh PRIVATE grop_renderers assimp::assimp)

# The capture protocol's model files (pairs/capture_formats.h).
foreach(f fuzz_colmap_text fuzz_colmap_binary fuzz_transforms)
  grop_add_fuzzer(${f})
  target_link_libraries(${f} PRIVATE grop_pairs)
endforeach()

# The learned methods' configuration readers: grop_learned_config (methods/CMakeLists.txt) has
# them without LibTorch.
grop_add_fuzzer(fuzz_weights_config)
target_link_libraries(fuzz_weights_config PRIVATE grop_learned_config)
