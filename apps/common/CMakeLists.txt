# What the apps (mppi_run, mppi_sim) share: the run figures (scripts/plot_run.py)
# after a run, the output folder policy (run_folder) and the run manifest
# run.yaml (manifest: SHA-256 of the plugin libraries with OpenSSL).
find_package(OpenSSL REQUIRED)
# The git revision of the source tree at configure time (run.yaml); a source
# tarball without .git records none.
set(MPPI_GIT_REVISION "")
set(MPPI_GIT_DIRTY 0)
find_package(Git QUIET)
if(GIT_FOUND AND EXISTS ${CMAKE_SOURCE_DIR}/.git)
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse HEAD WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                  OUTPUT_VARIABLE MPPI_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE _git_rc)
  if(NOT _git_rc EQUAL 0)
    set(MPPI_GIT_REVISION "")
  endif()
  execute_process(COMMAND ${GIT_EXECUTABLE} status --porcelain --untracked-files=no WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                  OUTPUT_VARIABLE _git_status OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(NOT _git_status STREQUAL "")
    set(MPPI_GIT_DIRTY 1)
  endif()
endif()

add_library(mppi_app_common STATIC figures.cpp run_folder.cpp manifest.cpp)
target_include_directories(mppi_app_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# manifest.hpp names mppi::Executive::PluginRecord.
target_link_libraries(mppi_app_common PUBLIC mppi_core PRIVATE fmt::fmt yaml-cpp OpenSSL::Crypto)
target_compile_definitions(mppi_app_common PRIVATE
  MPPI_SOURCE_SCRIPTS_DIR="${CMAKE_SOURCE_DIR}/scripts"
  MPPI_INSTALL_SCRIPTS_DIR="${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/mppi/scripts"
  MPPI_VERSION="${PROJECT_VERSION}" MPPI_GIT_REVISION="${MPPI_GIT_REVISION}" MPPI_GIT_DIRTY=${MPPI_GIT_DIRTY})
