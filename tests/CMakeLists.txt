# GoogleTest suite; tests/ mirrors the source folders. Tests that need ../shared/data skip with a
# message when it is absent. Label "slow" marks scenarios kept out of the default run.
set(GROP_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "The shared/ folder with test data")

add_library(grop_test_util STATIC test_util.cc)
target_link_libraries(grop_test_util PUBLIC grop_core GTest::gtest)
target_include_directories(grop_test_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(grop_test_util PUBLIC
  GROP_SHARED_DIR="${GROP_SHARED_DIR}"
  GROP_BINARY="$<TARGET_FILE:grop>"
  GROP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

function(grop_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE grop_test_util GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

grop_add_test(grop_core_test
  grop/crop_test.cc
  grop/eval_test.cc
  grop/method_test.cc
  grop/pair_list_test.cc
  grop/random_test.cc
  grop/results_test.cc
  grop/rotation_test.cc
)
grop_add_test(grop_cli_test grop/cli/cli_test.cc)
add_dependencies(grop_cli_test grop)

grop_add_test(grop_renderers_test
  renderers/render_test_util.cc
  renderers/mesh_io_test.cc
  renderers/render_cli_test.cc
  renderers/renderer_test.cc
  renderers/view_folders_test.cc
)
target_link_libraries(grop_renderers_test PRIVATE grop_renderers)
add_dependencies(grop_renderers_test grop)

if(GROP_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(grop_render_bench renderers/render_bench.cc)
  target_link_libraries(grop_render_bench PRIVATE grop_renderers grop_test_util benchmark::benchmark)
endif()
