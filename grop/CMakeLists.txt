# grop_core: the bottom layer every other module builds on.
add_library(grop_core
  allocator.cc
  crop.cc
  datasets.cc
  npy.cc
  eval.cc
  files.cc
  json_fields.cc
  merge.cc
  method.cc
  method_registry.cc
  pair_list.cc
  plugin_loader.cc
  progress.cc
  random.cc
  results.cc
  rotation.cc
  runner.cc
  sha256.cc
  version.cc
  view_loader.cc
)
target_include_directories(grop_core
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_BINARY_DIR}/generated)
# Position-independent: plugins (shared libraries) link the installed static library.
set_target_properties(grop_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(grop_core
  PUBLIC Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json
         Threads::Threads
  PRIVATE OpenSSL::Crypto ${CMAKE_DL_LIBS})
set_source_files_properties(version.cc PROPERTIES
  COMPILE_DEFINITIONS "GROP_BUILD_TYPE=\"${CMAKE_BUILD_TYPE}\"")
add_dependencies(grop_core grop_version_stamp)

# Every built-in method, registered by name in one place (builtin_methods.cc). Modules that provide
# methods (baselines/, methods/) are linked here, and each adds one line to builtin_methods.cc.
# builtin_methods.cc includes the LibTorch methods' headers: it is an object library of its own so
# that grop_torch_cxx (CMakeLists.txt) can compile it alone as C++17 where clang needs that.
add_library(grop_method_registry OBJECT builtin_methods.cc)
target_link_libraries(grop_method_registry PUBLIC grop_core grop_baselines)
add_library(grop_builtin_methods STATIC
  exec_method.cc
  trivial_methods.cc
)
target_link_libraries(grop_builtin_methods PUBLIC grop_method_registry grop_core grop_baselines)
if(GROP_TORCH_METHODS)
  target_link_libraries(grop_method_registry PUBLIC grop_ours grop_learned_baselines
    grop_xfeat_baselines)
  target_compile_definitions(grop_method_registry PUBLIC GROP_TORCH_METHODS=1)
  grop_torch_cxx(grop_method_registry)
else()
  target_compile_definitions(grop_method_registry PUBLIC GROP_TORCH_METHODS=0)
endif()

# The command-line program: parsing is separate from the work (each cmd_*.cc parses, then calls the
# library).
add_library(grop_cli STATIC
  cli/cmd_eval.cc
  cli/cmd_make_pairs.cc
  cli/cmd_merge.cc
  cli/cmd_methods.cc
  cli/cmd_pairs.cc
  cli/cmd_report.cc
  cli/cmd_run.cc
  cli/cmd_sweep.cc
  cli/method_setup.cc
  cli/cmd_render.cc
  cli/app.cc
)
target_link_libraries(grop_cli PUBLIC grop_core grop_pairs grop_reports grop_builtin_methods
                                      grop_renderers
                                      CLI11::CLI11)
if(GROP_TORCH_METHODS)  # `grop train` (app.cc lists it when GROP_TORCH_METHODS)
  # The one subcommand that includes LibTorch's headers, in an object library of its own for
  # grop_torch_cxx as above.
  add_library(grop_cli_train OBJECT cli/cmd_train.cc)
  target_link_libraries(grop_cli_train PUBLIC grop_core grop_pairs grop_reports grop_ours
                                              grop_learned_baselines CLI11::CLI11)
  grop_torch_cxx(grop_cli_train)
  target_link_libraries(grop_cli PUBLIC grop_cli_train)
endif()

add_executable(grop cli/main.cc)
target_link_libraries(grop PRIVATE grop_cli)
set_target_properties(grop PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
