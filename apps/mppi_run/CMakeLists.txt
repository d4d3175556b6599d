find_package(OpenSSL REQUIRED)  # SHA-256 of the plugin libraries in run.yaml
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

add_executable(mppi_run main.cpp trials.cpp run_folder.cpp manifest.cpp)
target_link_libraries(mppi_run PRIVATE mppi_core mppi_app_common fmt::fmt nlohmann_json::nlohmann_json CLI11::CLI11
                      yaml-cpp OpenSSL::Crypto)
target_compile_definitions(mppi_run PRIVATE MPPI_VERSION="${PROJECT_VERSION}"
  MPPI_GIT_REVISION="${MPPI_GIT_REVISION}" MPPI_GIT_DIRTY=${MPPI_GIT_DIRTY}
  MPPI_BUILD_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
install(TARGETS mppi_run RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
