# grop_renderers: the renderer interface (renderer.h), its OSMesa backend, mesh I/O through
# Assimp, procedural objects and view folders. Depends on grop_core only.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(assimp REQUIRED)

add_library(grop_renderers
  background.cc
  mesh.cc
  mesh_io.cc
  osmesa_renderer.cc
  procedural.cc
  renderer.cc
  view_folders.cc
)
target_link_libraries(grop_renderers
  PUBLIC grop_core
  PRIVATE PkgConfig::OSMESA assimp::assimp)
