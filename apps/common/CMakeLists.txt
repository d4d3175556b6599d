# What the apps share: the run figures (scripts/plot_run.py) after a run.
add_library(mppi_app_common STATIC figures.cpp)
target_include_directories(mppi_app_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mppi_app_common PRIVATE fmt::fmt)
target_compile_definitions(mppi_app_common PRIVATE
  MPPI_SOURCE_SCRIPTS_DIR="${CMAKE_SOURCE_DIR}/scripts"
  MPPI_INSTALL_SCRIPTS_DIR="${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/mppi/scripts")
