# cmake -DSRC=<project> -DBIN=<build dir> -DMPPI_BUILD=<mppi's build tree>
#       -DGENERATOR=<gen> -DCXX=<compiler> [-DBUILD_TYPE=<type>] -P build_project.cmake
# Installs mppi from its build tree into <BIN>/mppi-prefix, then configures and
# builds the out-of-tree plugin project against that installed package alone.
file(REMOVE_RECURSE ${BIN})
if(NOT BUILD_TYPE)
  set(BUILD_TYPE Release)
endif()
set(PREFIX ${BIN}/mppi-prefix)
execute_process(COMMAND ${CMAKE_COMMAND} --install ${MPPI_BUILD} --prefix ${PREFIX}
                OUTPUT_QUIET RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "out-of-tree plugin: installing mppi from ${MPPI_BUILD} to ${PREFIX} failed (${rc})")
endif()
file(GLOB_RECURSE _config ${PREFIX}/*/mppiConfig.cmake)
if(NOT _config)
  message(FATAL_ERROR "out-of-tree plugin: no mppiConfig.cmake under ${PREFIX}")
endif()
list(GET _config 0 _config)
get_filename_component(MPPI_DIR ${_config} DIRECTORY)
execute_process(
  COMMAND ${CMAKE_COMMAND} -S ${SRC} -B ${BIN} -G ${GENERATOR} -Dmppi_DIR=${MPPI_DIR}
          -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_BUILD_TYPE=${BUILD_TYPE}
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "out-of-tree plugin: configuring ${SRC} against ${MPPI_DIR} failed (${rc})")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${BIN} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "out-of-tree plugin: building ${BIN} failed (${rc})")
endif()
# The install rule that mppi_add_plugin() wrote: <prefix>/lib/mppi/plugins.
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BIN} --prefix ${BIN}/stage RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "out-of-tree plugin: installing ${BIN} to ${BIN}/stage failed (${rc})")
endif()
