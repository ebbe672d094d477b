# app/: the program's composition, the one place that includes every layer (grop/, pairs/,
# renderers/, baselines/, methods/, nets/, reports/); nothing below it includes app/.

# Every built-in method, registered by name in one place (builtin_methods.cc). Modules that provide
# methods (baselines/, methods/) are linked here, and each adds one line to builtin_methods.cc.
# The LibTorch methods are only named there (deferred, grop/torch_module.h): their code is in the
# module below, which `grop` opens when one of them is first asked for.
add_library(grop_builtin_methods STATIC builtin_methods.cc)
target_link_libraries(grop_builtin_methods PUBLIC grop_core grop_core_methods grop_baselines)

if(GROP_WITH_TORCH)
  # The LibTorch methods' list (torch_methods.h), for the module and for the LibTorch test
  # programs, which register them directly.
  add_library(grop_torch_registry STATIC torch_methods.cc)
  target_link_libraries(grop_torch_registry PUBLIC grop_core grop_ours grop_learned_baselines
                                                   grop_xfeat_baselines)
  grop_torch_cxx(grop_torch_registry)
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

add_executable(grop cli/main.cc)
target_link_libraries(grop PRIVATE grop_cli)
set_target_properties(grop PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                      ${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR})

# The LibTorch module (torch_module.h): the LibTorch methods and `grop train`, opened by `grop`
# on demand. The build tree lays it out as an install does, relative to `grop`
# (bin/grop -> lib/grop/grop_torch_methods.so), so that one relative path finds it in both. It
# carries its own copy of GROP's static libraries with hidden symbols (as plugins do: only the
# entry point is exported), so they cannot clash with the program's. Building `grop` builds it.
if(GROP_TORCH_METHODS)
  # `grop train`, the one subcommand that includes LibTorch's headers.
  add_library(grop_cli_train OBJECT cli/cmd_train.cc)
  target_link_libraries(grop_cli_train PUBLIC grop_core grop_pairs grop_reports grop_ours
                                              grop_learned_baselines CLI11::CLI11)
  grop_torch_cxx(grop_cli_train)
  add_library(grop_torch_methods MODULE torch_module_entry.cc)
  # (Its one source includes no LibTorch header: no grop_torch_cxx, whose precompiled header
  # clang would refuse for its hidden visibility.)
  target_link_libraries(grop_torch_methods PRIVATE grop_torch_registry grop_cli_train)
  set_target_properties(grop_torch_methods PROPERTIES
    PREFIX ""
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/${GROP_TORCH_MODULE_DIR})
  target_link_options(grop_torch_methods PRIVATE -Wl,--exclude-libs,ALL)
  if(GROP_SANITIZE STREQUAL "")
    # Under the sanitizers the module leaves their runtime's symbols to the program that loads it.
    target_link_options(grop_torch_methods PRIVATE -Wl,--no-undefined)
  endif()
  add_dependencies(grop grop_torch_methods)
  install(TARGETS grop_torch_methods LIBRARY DESTINATION ${GROP_TORCH_MODULE_DIR})
endif()
