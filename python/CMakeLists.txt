# SPDX-License-Identifier: BSD-3-Clause
# The extension is built against Debian's /usr/bin/python3 and python3-torch (the same build as
# libtorch-dev), so torch tensors cross the boundary without copies.
set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python with python3-torch")
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
find_library(TORCH_PYTHON_LIBRARY torch_python PATHS "${TORCH_INSTALL_PREFIX}/lib" REQUIRED)

# One bind_<module>.cpp per module, globbed (a new file joins without editing this list).
file(GLOB _bind_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# No link-time optimisation (pybind11_add_module's Release default): the bindings are glue around
# libsmplcap, which is not built with LTO either, and the LTO link ran 18 s on one core at the end
# of every build (docs/build.md).
set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
pybind11_add_module(_smplcap MODULE ${_bind_src})
target_link_libraries(_smplcap PRIVATE smplcap::smplcap ${TORCH_PYTHON_LIBRARY})
target_include_directories(_smplcap PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
if(SMPLCAP_UNITY)
  # The binding files that parse <torch/torch.h> themselves in one unity group, the rest in batches
  # of the other (docs/build.md).
  set_target_properties(_smplcap PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
  set(_i 0)
  foreach(f IN LISTS _bind_src)
    file(STRINGS ${f} _full REGEX "^#include <torch/torch.h>")
    if(_full)
      set_source_files_properties(${f} PROPERTIES UNITY_GROUP heavy)
    else()
      math(EXPR _g "${_i} / 7")
      math(EXPR _i "${_i} + 1")
      set_source_files_properties(${f} PROPERTIES UNITY_GROUP light${_g})
    endif()
  endforeach()
endif()
if(SMPLCAP_USE_PCH)
  target_precompile_headers(_smplcap PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/bind_pch.h)
endif()

# The importable package in the build tree: build/python/smplcap/{__init__.py, ..., _smplcap*.so}
set(_pkg_out ${PROJECT_BINARY_DIR}/python/smplcap)
set_target_properties(_smplcap PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${_pkg_out}
                                          BUILD_RPATH "\$ORIGIN;$<TARGET_FILE_DIR:smplcap>")
# ($ORIGIN first: `pip install .` puts libsmplcap beside the extension; see setup.py.)
file(GLOB_RECURSE _py_src CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/smplcap
     ${CMAKE_CURRENT_SOURCE_DIR}/smplcap/*.py ${CMAKE_CURRENT_SOURCE_DIR}/smplcap/*.pyi
     ${CMAKE_CURRENT_SOURCE_DIR}/smplcap/py.typed)
set(_py_out)
foreach(f IN LISTS _py_src)
  add_custom_command(OUTPUT ${_pkg_out}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/smplcap/${f} ${_pkg_out}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/smplcap/${f})
  list(APPEND _py_out ${_pkg_out}/${f})
endforeach()
add_custom_target(smplcap_python_files ALL DEPENDS ${_py_out})
add_dependencies(_smplcap smplcap_python_files)

if(SMPLCAP_INSTALL)
  # <prefix>/lib/python3.X/dist-packages on Debian (site-packages elsewhere): with the default
  # prefix /usr/local that is on Debian python3's sys.path; for another prefix, PYTHONPATH names it
  # (docs/install.md). Debian's own scheme (posix_local) puts a "local/" in front, meant for base
  # /usr, which under the prefix /usr/local made /usr/local/local/... (issue 32): stripped.
  execute_process(COMMAND ${Python3_EXECUTABLE} -c
    "import sysconfig; p = sysconfig.get_path('platlib', vars={'platbase': '', 'base': ''}).lstrip('/'); print(p[6:] if p.startswith('local/') else p)"
    OUTPUT_VARIABLE _py_rel OUTPUT_STRIP_TRAILING_WHITESPACE)
  # (A new name: the old SMPLCAP_PYTHON_INSTALL_DIR cached the "local/..." path in existing builds.)
  set(SMPLCAP_INSTALL_PYTHONDIR "${_py_rel}" CACHE STRING
      "Where `import smplcap` is installed, relative to the prefix (lib/python3.X/dist-packages)")
  # The installed extension finds the installed libsmplcap from any prefix.
  file(RELATIVE_PATH _py_to_lib /_p/${SMPLCAP_INSTALL_PYTHONDIR}/smplcap /_p/${CMAKE_INSTALL_LIBDIR})
  set_target_properties(_smplcap PROPERTIES INSTALL_RPATH "\$ORIGIN/${_py_to_lib}")
  install(TARGETS _smplcap LIBRARY DESTINATION ${SMPLCAP_INSTALL_PYTHONDIR}/smplcap)
  install(DIRECTORY smplcap/ DESTINATION ${SMPLCAP_INSTALL_PYTHONDIR}/smplcap FILES_MATCHING PATTERN "*.py"
          PATTERN "*.pyi" PATTERN "py.typed")
endif()
