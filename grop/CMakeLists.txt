# grop_core: the bottom layer every other module builds on.
add_library(grop_core
  allocator.cc
  crop.cc
  datasets.cc
  npy.cc
  error.cc
  eval.cc
  files.cc
  json_fields.cc
  merge.cc
  method.cc
  method_registry.cc
  pair_list.cc
  pair_stats.cc
  plugin_loader.cc
  progress.cc
  random.cc
  results.cc
  rotation.cc
  runner.cc
  sha256.cc
  version.cc
  view_loader.cc
  virtual_camera.cc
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

# The methods and method loading that belong to the core layer: `identity`, `random`, `exec` (an
# external process) and the loader of the LibTorch module (torch_module.h). The registry of every
# built-in method is the program's (app/builtin_methods.cc), which includes every layer.
add_library(grop_core_methods STATIC
  exec_method.cc
  torch_module.cc
  trivial_methods.cc
)
target_link_libraries(grop_core_methods PUBLIC grop_core PRIVATE ${CMAKE_DL_LIBS})
if(GROP_TORCH_METHODS)
  target_compile_definitions(grop_core_methods PUBLIC GROP_TORCH_METHODS=1)
  set_source_files_properties(torch_module.cc PROPERTIES COMPILE_DEFINITIONS
    "GROP_TORCH_MODULE_RELATIVE_PATH=\"${GROP_TORCH_MODULE_RELATIVE_PATH}\"")
else()
  target_compile_definitions(grop_core_methods PUBLIC GROP_TORCH_METHODS=0)
endif()
