# SPDX-License-Identifier: BSD-3-Clause
# Installs the build tree into a scratch prefix, then configures, builds and runs the consumer.
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${SMPLCAP_BUILD_DIR} --prefix ${WORK_DIR}/prefix
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "install failed: ${rc}")
endif()
# The docs' C++ blocks as one unit, compiled with the consumer (tests/consumer/docs_cpp.py).
execute_process(COMMAND ${PYTHON} ${CONSUMER_SRC}/docs_cpp.py ${CONSUMER_SRC}/../.. ${WORK_DIR}/docs_blocks.cpp
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "extracting the docs' C++ blocks failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${CONSUMER_SRC} -B ${WORK_DIR}/build
                        -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_BUILD_TYPE=Release
                        -DDOCS_CPP=${WORK_DIR}/docs_blocks.cpp
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "consumer configure failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "consumer build failed: ${rc}")
endif()
# Each program prints "<name> ok" (with "_" as a space) when its own checks pass.
foreach(exe consumer consumer_eigen)
  execute_process(COMMAND ${WORK_DIR}/build/${exe} RESULT_VARIABLE rc OUTPUT_VARIABLE out)
  message(STATUS "${out}")
  if(rc)
    message(FATAL_ERROR "${exe} run failed: ${rc}")
  endif()
  string(REPLACE "_" " " ok "${exe} ok")
  if(NOT out MATCHES "${ok}")
    message(FATAL_ERROR "${exe} printed no '${ok}'")
  endif()
endforeach()
