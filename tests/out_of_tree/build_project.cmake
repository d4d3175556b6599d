# cmake -DSRC=<project> -DBIN=<build dir> -DMPPI_DIR=<dir with mppiConfig.cmake>
#       -DGENERATOR=<gen> -DCXX=<compiler> [-DBUILD_TYPE=<type>] -P build_project.cmake
# Configures and builds the out-of-tree plugin project against mppi's exported package.
file(REMOVE_RECURSE ${BIN})
if(NOT BUILD_TYPE)
  set(BUILD_TYPE Release)
endif()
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
