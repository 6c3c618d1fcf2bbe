# SPDX-License-Identifier: BSD-3-Clause
find_package(CLI11 CONFIG REQUIRED)
# One file per subcommand group (cmd_<group>.cpp, each exposing register_<group>_commands()); a new
# file joins without editing this list.
file(GLOB _cli_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(smplcap_cli ${_cli_src})
set_target_properties(smplcap_cli PROPERTIES OUTPUT_NAME smplcap RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(smplcap_cli PRIVATE smplcap::smplcap CLI11::CLI11 opencv_core opencv_imgproc opencv_imgcodecs)
if(SMPLCAP_UNITY)
  # Two unity groups: the commands whose file parses <torch/torch.h> itself, and the rest (each
  # group parses the PCH, CLI11 and, for the first, torch.h once; docs/build.md).
  set_target_properties(smplcap_cli PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
  foreach(f IN LISTS _cli_src)
    file(STRINGS ${f} _full REGEX "^#include <torch/torch.h>")
    if(_full)
      set_source_files_properties(${f} PROPERTIES UNITY_GROUP heavy)
    else()
      set_source_files_properties(${f} PROPERTIES UNITY_GROUP light)
    endif()
  endforeach()
endif()
if(SMPLCAP_USE_PCH)
  target_precompile_headers(smplcap_cli PRIVATE ${PROJECT_SOURCE_DIR}/libsmplcap/src/pch.h)
endif()
if(SMPLCAP_INSTALL)
  # The installed CLI finds the installed libsmplcap from any prefix.
  file(RELATIVE_PATH _bin_to_lib /_p/${CMAKE_INSTALL_BINDIR} /_p/${CMAKE_INSTALL_LIBDIR})
  set_target_properties(smplcap_cli PROPERTIES INSTALL_RPATH "\$ORIGIN/${_bin_to_lib}")
  install(TARGETS smplcap_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
