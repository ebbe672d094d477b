# grop_core: the bottom layer every other module builds on.
add_library(grop_core
  allocator.cc
  crop.cc
  eval.cc
  files.cc
  json_fields.cc
  method.cc
  pair_list.cc
  random.cc
  results.cc
  rotation.cc
  sha256.cc
  version.cc
  view_loader.cc
)
target_include_directories(grop_core PUBLIC ${PROJECT_SOURCE_DIR}
                                     PRIVATE ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(grop_core
  PUBLIC Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json
         Threads::Threads
  PRIVATE OpenSSL::Crypto)
set_source_files_properties(version.cc PROPERTIES
  COMPILE_DEFINITIONS "GROP_BUILD_TYPE=\"${CMAKE_BUILD_TYPE}\"")
add_dependencies(grop_core grop_version_stamp)

# The command-line program: parsing is separate from the work (each cmd_*.cc parses, then calls the
# library).
add_library(grop_cli STATIC
  cli/cmd_eval.cc
  cli/cmd_pairs.cc
  cli/cmd_render.cc
  cli/app.cc
)
target_link_libraries(grop_cli PUBLIC grop_core grop_renderers CLI11::CLI11)

add_executable(grop cli/main.cc)
target_link_libraries(grop PRIVATE grop_cli)
set_target_properties(grop PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
