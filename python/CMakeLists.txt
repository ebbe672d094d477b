# The Python module `import grop` (docs/python.md): the package python/grop/ and its C++ half,
# grop._grop (module.cc, pybind11), built from the same libraries as `grop`.
#
# Build tree: ${CMAKE_BINARY_DIR}/python/grop/ holds the package (its .py files copied at build
# time, _grop.*.so, _location.py); PYTHONPATH=build/python imports it.
# Install: into the folder the install prefix's Python searches (install_dir.py says which; a
# prefix with its own bin/python3, such as a venv, is asked directly), with _location.py pointing
# at the installed LibTorch module. GROP_PYTHON_INSTALL_DIR (relative to the prefix, or
# absolute) overrides it.
#
# The interpreter is Debian's python3 (the one python3-numpy, python3-pytest and python3-torch
# are installed for), not whatever `python3` comes first on PATH: -DPython3_EXECUTABLE=... to use
# another of the same version.
set(PYBIND11_FINDPYTHON ON)
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python that grop's module is for")
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 REQUIRED CONFIG)

set(GROP_PYTHON_DIR ${CMAKE_BINARY_DIR}/python CACHE INTERNAL "The build tree's Python folder")
set(package_dir ${GROP_PYTHON_DIR}/grop)

# NO_EXTRAS: no LTO (the rest of GROP is built without it) and no stripping.
pybind11_add_module(grop_python MODULE NO_EXTRAS module.cc)
target_link_libraries(grop_python PRIVATE grop_core grop_builtin_methods)
target_include_directories(grop_python PRIVATE ${CMAKE_BINARY_DIR}/generated)
# Its own copy of GROP's static libraries with hidden symbols, as the LibTorch module has: a
# process that also loads that module (a LibTorch method) or a plugin keeps each copy apart.
set_target_properties(grop_python PROPERTIES
  OUTPUT_NAME _grop
  LIBRARY_OUTPUT_DIRECTORY ${package_dir}
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
target_link_options(grop_python PRIVATE -Wl,--exclude-libs,ALL)

# The package's Python files, copied beside _grop at build time (edits show up after a build).
set(py_files __init__.py _dataset.py)
set(copied)
foreach(f IN LISTS py_files)
  add_custom_command(OUTPUT ${package_dir}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/grop/${f}
            ${package_dir}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/grop/${f})
  list(APPEND copied ${package_dir}/${f})
endforeach()
# Where the LibTorch methods' module is (torch_module.h): the package sets GROP_TORCH_MODULE to
# it unless the environment already does (a Python process is not bin/grop, whose folder `grop`
# finds it from).
set(GROP_TORCH_MODULE_DIR ${CMAKE_INSTALL_LIBDIR}/grop)  # as grop/CMakeLists.txt lays it out
if(GROP_TORCH_METHODS)
  set(torch_module_path ${CMAKE_BINARY_DIR}/${GROP_TORCH_MODULE_DIR}/grop_torch_methods.so)
else()
  set(torch_module_path "")
endif()
file(GENERATE OUTPUT ${package_dir}/_location.py CONTENT
  "# Written by the build (python/CMakeLists.txt).\nTORCH_MODULE = \"${torch_module_path}\"\n")
add_custom_target(grop_python_files ALL DEPENDS ${copied})
add_dependencies(grop_python grop_python_files)

set(GROP_PYTHON_INSTALL_DIR "" CACHE STRING
    "Where `cmake --install` puts the package (empty: where the prefix's Python finds it)")
foreach(f IN LISTS py_files)
  list(APPEND install_files ${CMAKE_CURRENT_SOURCE_DIR}/grop/${f})
endforeach()
install(CODE "
  set(dir \"${GROP_PYTHON_INSTALL_DIR}\")
  if(dir STREQUAL \"\")
    set(py \"${Python3_EXECUTABLE}\")
    if(EXISTS \"\${CMAKE_INSTALL_PREFIX}/bin/python3\")
      set(py \"\${CMAKE_INSTALL_PREFIX}/bin/python3\")
    endif()
    execute_process(COMMAND \"\${py}\" \"${CMAKE_CURRENT_SOURCE_DIR}/install_dir.py\"
                            \"\${CMAKE_INSTALL_PREFIX}\"
                    OUTPUT_VARIABLE dir OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE rc)
    if(NOT rc EQUAL 0)
      message(FATAL_ERROR \"python/install_dir.py failed; set GROP_PYTHON_INSTALL_DIR\")
    endif()
  elseif(NOT IS_ABSOLUTE \"\${dir}\")
    set(dir \"\${CMAKE_INSTALL_PREFIX}/\${dir}\")
  endif()
  file(INSTALL DESTINATION \"\${dir}/grop\" TYPE FILE FILES ${install_files}
       \"$<TARGET_FILE:grop_python>\")
  set(torch \"\")
  if(${GROP_TORCH_METHODS})
    set(torch \"\${CMAKE_INSTALL_PREFIX}/${GROP_TORCH_MODULE_DIR}/grop_torch_methods.so\")
  endif()
  message(STATUS \"Installing: \${dir}/grop/_location.py\")
  file(WRITE \"\$ENV{DESTDIR}\${dir}/grop/_location.py\"
       \"# Written by cmake --install (python/CMakeLists.txt).\\nTORCH_MODULE = \\\"\${torch}\\\"\\n\")
")
