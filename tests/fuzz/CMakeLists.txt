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
grop_add_fuzzer(fuzz_results)
grop_add_fuzzer(fuzz_npy)
grop_add_fuzzer(fuzz_options ${PROJECT_SOURCE_DIR}/grop/exec_method.cc)
grop_add_fuzzer(fuzz_sweep_spec)
target_link_libraries(fuzz_sweep_spec PRIVATE grop_reports)
grop_add_fuzzer(fuzz_exec_answer ${PROJECT_SOURCE_DIR}/grop/exec_method.cc)
grop_add_fuzzer(fuzz_provenance)
target_link_libraries(fuzz_provenance PRIVATE grop_reports)
grop_add_fuzzer(fuzz_bop)
find_package(assimp REQUIRED)
grop_add_fuzzer(fuzz_mesh)
target_link_libraries(fuzz_mesh PRIVATE grop_renderers assimp::assimp)

# LibTorch: the learned methods' configuration readers (their libraries take long to build).
# Two workarounds for Debian's clang 14, in the fuzz build only:
# - it cannot compile LibTorch's headers as C++20 (std::vector<c10::IValue> of an incomplete
#   type: `#include <torch/torch.h>` alone fails), but does as C++17, in which these sources
#   compile (grop's headers use C++20 only where clang accepts it as an extension, e.g. a
#   defaulted ==): they are built as C++17;
# - methods/ours/fast_verify.cc uses GCC's target_clones on templates: the sources of grop_ours
#   and grop_learned_baselines are compiled into the target with fast_verify_stub.cc instead.
grop_add_fuzzer(fuzz_weights_config fast_verify_stub.cc
  ${PROJECT_SOURCE_DIR}/methods/ours/model.cc ${PROJECT_SOURCE_DIR}/methods/ours/method.cc
  ${PROJECT_SOURCE_DIR}/baselines/learned/pair_encoder.cc
  ${PROJECT_SOURCE_DIR}/baselines/learned/regress.cc
  ${PROJECT_SOURCE_DIR}/baselines/learned/relpose.cc)
target_link_libraries(fuzz_weights_config PRIVATE grop_learn grop_nets)
target_compile_definitions(fuzz_weights_config PRIVATE GROP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
foreach(t grop_learn grop_nets fuzz_weights_config)
  set_target_properties(${t} PROPERTIES CXX_STANDARD 17)
  target_compile_options(${t} PRIVATE -Wno-c++20-extensions)
endforeach()
