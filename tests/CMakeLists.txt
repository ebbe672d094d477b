# GoogleTest suite; tests/ mirrors the source folders. Tests that need ../shared/data skip with a
# message when it is absent. Label "slow" marks scenarios kept out of the default run.
set(GROP_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "The shared/ folder with test data")

add_library(grop_test_util STATIC test_util.cc)
target_link_libraries(grop_test_util PUBLIC grop_core GTest::gtest)
target_include_directories(grop_test_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(grop_test_util PUBLIC
  GROP_SHARED_DIR="${GROP_SHARED_DIR}"
  GROP_BINARY="$<TARGET_FILE:grop>"
  GROP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  GROP_TORCH_METHODS=$<BOOL:${GROP_TORCH_METHODS}>)

function(grop_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE grop_test_util GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

grop_add_test(grop_core_test
  grop/allocator_test.cc
  grop/crop_test.cc
  grop/datasets_test.cc
  grop/error_test.cc
  grop/eval_test.cc
  grop/files_test.cc
  grop/method_test.cc
  grop/pair_list_test.cc
  grop/pair_stats_test.cc
  grop/random_test.cc
  grop/results_test.cc
  grop/rotation_test.cc
  grop/virtual_camera_test.cc
)
grop_add_test(grop_pairs_test pairs/protocols_test.cc pairs/capture_test.cc
  pairs/capture_formats_test.cc pairs/capture_test_util.cc)
target_link_libraries(grop_pairs_test PRIVATE grop_pairs grop_renderers opencv_calib3d)
# `grop make-pairs --protocol capture`: exit codes, default outputs, nothing written on error.
grop_add_test(grop_capture_cli_test pairs/capture_cli_test.cc pairs/capture_test_util.cc)
target_link_libraries(grop_capture_cli_test PRIVATE grop_pairs grop_renderers opencv_calib3d)
add_dependencies(grop_capture_cli_test grop)
grop_add_test(grop_cli_test app/cli/cli_test.cc)
add_dependencies(grop_cli_test grop)

# The learned methods' configurations and the config.json beside their weights, without
# LibTorch (grop_learned_config): builds in seconds.
grop_add_test(grop_learned_config_test methods/ours_config_test.cc baselines/learned_config_test.cc
  grop/learn/weights_file_test.cc grop/learn/hypotheses_test.cc)
target_link_libraries(grop_learned_config_test PRIVATE grop_learned_config)
# The LibTorch programs (CMakeLists.txt, GROP_WITH_TORCH): the learned methods, the pretrained
# networks against the reference outputs in ../shared/weights/reference, the XFeat matchers and
# `grop train`.
if(GROP_WITH_TORCH)
  grop_add_test(grop_ours_test methods/ours_model_test.cc methods/ours_train_test.cc
    methods/ours_shipped_test.cc baselines/rendered_views.cc grop/learn/data_test.cc
    grop/learn/modes_test.cc grop/learn/pointwise_conv_test.cc grop/learn/tensor_test.cc)
  target_link_libraries(grop_ours_test PRIVATE grop_ours grop_pairs grop_renderers)
  grop_add_test(grop_learned_baselines_test baselines/learned_test.cc app/torch_methods_test.cc
                baselines/rendered_views.cc)
  target_link_libraries(grop_learned_baselines_test PRIVATE grop_learned_baselines
                        grop_torch_registry grop_builtin_methods grop_pairs grop_renderers)
  grop_add_test(grop_nets_test nets/xfeat_test.cc nets/lighterglue_test.cc)
  target_link_libraries(grop_nets_test PRIVATE grop_nets)
  grop_add_test(grop_xfeat_matching_test baselines/xfeat_matching_test.cc
                baselines/rendered_views.cc)
  target_link_libraries(grop_xfeat_matching_test PRIVATE grop_xfeat_baselines grop_renderers)
  grop_torch_cxx(grop_ours_test grop_learned_baselines_test grop_nets_test grop_xfeat_matching_test)
  # zsp on rendered views with the renderer's depth (docs/depth.md).
  grop_add_test(grop_zsp_method_test baselines/zsp_test.cc baselines/rendered_views.cc)
  target_link_libraries(grop_zsp_method_test PRIVATE grop_xfeat_baselines grop_renderers)
  grop_torch_cxx(grop_zsp_method_test)
  if(GROP_TORCH_METHODS)  # needs `grop train`
    grop_add_test(grop_train_cli_test app/cli/train_cli_test.cc)
    target_link_libraries(grop_train_cli_test PRIVATE grop_ours grop_pairs)
    add_dependencies(grop_train_cli_test grop)
    grop_torch_cxx(grop_train_cli_test)
  endif()
endif()

grop_add_test(grop_reports_test reports/report_test.cc reports/sweep_test.cc
  reports/gallery_test.cc)
target_link_libraries(grop_reports_test PRIVATE grop_reports grop_run_fixture)
add_dependencies(grop_reports_test grop)
grop_add_test(grop_baselines_test
  baselines/inplane_test.cc
  baselines/matching_test.cc
  baselines/relative_pose_test.cc
  baselines/rendered_views.cc
)
target_link_libraries(grop_baselines_test PRIVATE grop_baselines grop_renderers)
# ZSP's geometry without a network (baselines/zsp_geometry.h): builds in seconds.
grop_add_test(grop_zsp_test baselines/zsp_geometry_test.cc)
target_link_libraries(grop_zsp_test PRIVATE grop_baselines)

# The registry, the runner and `grop run` / `methods` / `merge` (issue 5).
add_library(grop_run_fixture STATIC grop/run_fixture.cc)
target_link_libraries(grop_run_fixture PUBLIC grop_test_util)
target_include_directories(grop_run_fixture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/grop)
grop_add_test(grop_runner_test grop/runner_test.cc grop/trivial_methods_test.cc)
target_link_libraries(grop_runner_test PRIVATE grop_run_fixture grop_builtin_methods)
grop_add_test(grop_run_cli_test app/cli/run_cli_test.cc app/cli/run_output_test.cc
  app/cli/one_writer_test.cc app/cli/one_line_error_test.cc)
target_link_libraries(grop_run_cli_test PRIVATE grop_run_fixture)
add_dependencies(grop_run_cli_test grop)
# Depth in lists, views, crops, make-pairs and the exec protocol (docs/depth.md).
grop_add_test(grop_depth_test grop/depth_test.cc)
target_link_libraries(grop_depth_test PRIVATE grop_run_fixture grop_pairs grop_renderers)
# A C++ plugin that asks for depth (the SDK's side of it).
add_library(grop_depth_probe_plugin MODULE grop/depth_probe_plugin.cc)
target_link_libraries(grop_depth_probe_plugin PRIVATE grop_core)
target_compile_definitions(grop_depth_test PRIVATE
  GROP_DEPTH_PROBE_PLUGIN="$<TARGET_FILE:grop_depth_probe_plugin>")
add_dependencies(grop_depth_test grop grop_depth_probe_plugin)
grop_add_test(grop_exec_method_test grop/exec_method_test.cc)
target_link_libraries(grop_exec_method_test PRIVATE grop_run_fixture grop_builtin_methods)
add_dependencies(grop_exec_method_test grop)
# Builds examples/plugin out of tree against `cmake --install` of this build (about 15 s).
grop_add_test(grop_plugin_test grop/plugin_test.cc)
target_link_libraries(grop_plugin_test PRIVATE grop_run_fixture)
target_compile_definitions(grop_plugin_test PRIVATE
  GROP_CMAKE_COMMAND="${CMAKE_COMMAND}" GROP_BUILD_DIR="${CMAKE_BINARY_DIR}"
  GROP_CMAKE_GENERATOR="${CMAKE_GENERATOR}")
add_dependencies(grop_plugin_test grop grop_core)

# scripts/slurm_shards.sh on a private one-node Slurm cluster, with a requeue (issue 17, item 4):
# about 30 s; skipped (77) without Slurm and MUNGE (scripts/setup.sh) or when not root.
add_test(NAME grop_slurm_cluster_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/slurm_cluster_test.sh $<TARGET_FILE:grop>)
# It mostly waits on its daemons: COST starts it first, so that on a clean clone (no measured
# costs in Testing/ for CTest to order by) it overlaps the rest instead of running alone at the
# end (20 s of one idle core, measured December 21).
set_tests_properties(grop_slurm_cluster_test PROPERTIES
  LABELS slurm TIMEOUT 300 SKIP_RETURN_CODE 77 COST 1000)

# The renderer library's tests need no `grop` binary (it links LibTorch and takes long to build);
# `grop render` has its own target.
grop_add_test(grop_renderers_test
  renderers/render_test_util.cc
  renderers/mesh_io_test.cc
  renderers/renderer_test.cc
  renderers/view_folders_test.cc
)
target_link_libraries(grop_renderers_test PRIVATE grop_renderers)
grop_add_test(grop_render_cli_test renderers/render_cli_test.cc renderers/render_test_util.cc)
target_link_libraries(grop_render_cli_test PRIVATE grop_renderers)
add_dependencies(grop_render_cli_test grop)

# Google Benchmark targets (not part of ctest): build with GROP_BUILD_BENCHMARKS=ON.
if(GROP_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(grop_matching_bench baselines/matching_bench.cc baselines/rendered_views.cc)
  target_include_directories(grop_matching_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(grop_matching_bench PRIVATE grop_baselines grop_renderers
                                                    benchmark::benchmark)
  add_executable(grop_inplane_bench baselines/inplane_bench.cc baselines/rendered_views.cc)
  target_include_directories(grop_inplane_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(grop_inplane_bench PRIVATE grop_baselines grop_renderers
                                                   benchmark::benchmark)
  if(GROP_WITH_TORCH)
    add_executable(grop_ours_bench methods/ours_bench.cc)
    target_link_libraries(grop_ours_bench PRIVATE grop_ours benchmark::benchmark)
    add_executable(grop_learned_bench baselines/learned_bench.cc)
    target_link_libraries(grop_learned_bench PRIVATE grop_learned_baselines benchmark::benchmark)
    add_executable(grop_xfeat_matching_bench baselines/xfeat_matching_bench.cc
                                             baselines/rendered_views.cc)
    target_include_directories(grop_xfeat_matching_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(grop_xfeat_matching_bench PRIVATE grop_xfeat_baselines grop_renderers
                                                            benchmark::benchmark)
    add_executable(grop_nets_bench nets/nets_bench.cc)
    target_link_libraries(grop_nets_bench PRIVATE grop_nets benchmark::benchmark)
    add_executable(grop_zsp_bench baselines/zsp_bench.cc baselines/rendered_views.cc)
    target_include_directories(grop_zsp_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(grop_zsp_bench PRIVATE grop_xfeat_baselines grop_renderers
                                                 benchmark::benchmark)
    grop_torch_cxx(grop_ours_bench grop_learned_bench grop_xfeat_matching_bench grop_nets_bench
                   grop_zsp_bench)
  endif()
  # Runner overhead per pair with `identity` (README, "Speed of the runner").
  add_executable(grop_runner_bench grop/runner_bench.cc)
  target_link_libraries(grop_runner_bench PRIVATE grop_run_fixture grop_builtin_methods
                                                  benchmark::benchmark)
  add_executable(grop_render_bench renderers/render_bench.cc)
  target_link_libraries(grop_render_bench PRIVATE grop_renderers grop_test_util benchmark::benchmark)
endif()

# The documentation, checked against the program and the published files so that it cannot
# rot (tests/docs/; python3 only, no pytest). docs/cli.md's generated blocks are the program's
# --help texts and docs/methods.md's is what `grop methods` prints (regenerate both with
# `python3 scripts/cli_reference.py`); the README's quick start
# prints what the README shows (a few seconds: two procedural objects); the README's results
# tables, and the docs/ tables marked <!-- figures: -->, are the published leaderboards' figures;
# relative links in README.md and docs/ resolve;
# docs/protocols.md's list hashes are the lists' own.
find_program(GROP_PYTHON3 python3)
if(GROP_PYTHON3)
  # The pages describe the whole program: a build without the LibTorch methods (no `grop train`,
  # fewer methods) prints less, so only a build with them checks the pages.
  if(GROP_TORCH_METHODS)
    add_test(NAME grop_docs_cli_reference
      COMMAND ${GROP_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/cli_reference.py --check
              --grop $<TARGET_FILE:grop> --doc ${PROJECT_SOURCE_DIR}/docs/cli.md
              --methods-doc ${PROJECT_SOURCE_DIR}/docs/methods.md)
    set_tests_properties(grop_docs_cli_reference PROPERTIES LABELS docs TIMEOUT 120)
  endif()
  add_test(NAME grop_docs_quickstart
    COMMAND ${GROP_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_quickstart.py
            --grop $<TARGET_FILE:grop> --readme ${PROJECT_SOURCE_DIR}/README.md)
  add_test(NAME grop_docs_readme_results
    COMMAND ${GROP_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_readme_results.py
            ${PROJECT_SOURCE_DIR})
  add_test(NAME grop_docs_links
    COMMAND ${GROP_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_links.py ${PROJECT_SOURCE_DIR})
  add_test(NAME grop_docs_list_hashes
    COMMAND ${GROP_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_list_hashes.py
            ${PROJECT_SOURCE_DIR})
  # The paper's figures quoted beside GROP's, against its LaTeX tables in ../shared/seed/
  # (skipped, 77, without it).
  add_test(NAME grop_docs_paper_figures
    COMMAND ${GROP_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_paper_figures.py
            ${PROJECT_SOURCE_DIR})
  set_tests_properties(grop_docs_paper_figures PROPERTIES SKIP_RETURN_CODE 77)
  set_tests_properties(grop_docs_quickstart grop_docs_readme_results
                       grop_docs_links grop_docs_list_hashes grop_docs_paper_figures
                       PROPERTIES LABELS docs TIMEOUT 120)
endif()

# The Python module's tests (python/, docs/python.md): one CTest test per tests/python/test_*.py,
# run by pytest through run_pytest.py, which turns "collected nothing" into a failure, or into a
# skip (77) when the file skipped itself (test_dataset.py without torch).
if(GROP_PYTHON)
  file(GLOB grop_python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
  if(NOT grop_python_tests)
    message(FATAL_ERROR "no tests/python/test_*.py: the Python module would go untested")
  endif()
  foreach(t IN LISTS grop_python_tests)
    get_filename_component(n ${t} NAME_WE)
    add_test(NAME grop_python.${n}
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/run_pytest.py ${t})
    set_tests_properties(grop_python.${n} PROPERTIES
      SKIP_RETURN_CODE 77
      LABELS python
      TIMEOUT 300
      ENVIRONMENT "PYTHONPATH=${GROP_PYTHON_DIR};GROP_BINARY=$<TARGET_FILE:grop>;GROP_BUILD_DIR=${CMAKE_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1")
  endforeach()
endif()
