# mppi_core: interfaces, registry, configuration, optimizer (CPU and CUDA), executive.
file(GLOB MPPI_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/executive/*.cpp)
list(SORT MPPI_CORE_SOURCES)
set(_cuda_sources "")
if(MPPI_WITH_CUDA)
  file(GLOB_RECURSE _cuda_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/cuda/*.cu
       ${CMAKE_CURRENT_SOURCE_DIR}/src/cuda/*.cpp)
  list(SORT _cuda_sources)
endif()
add_library(mppi_core SHARED ${MPPI_CORE_SOURCES} ${_cuda_sources})
add_library(mppi::core ALIAS mppi_core)
set_target_properties(mppi_core PROPERTIES OUTPUT_NAME mppi_core EXPORT_NAME core
                      VERSION ${PROJECT_VERSION} SOVERSION 1)
target_include_directories(mppi_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(mppi_core SYSTEM PUBLIC $<BUILD_INTERFACE:${RANDOM123_INCLUDE_DIR}>)
target_compile_definitions(mppi_core PUBLIC EIGEN_MAX_ALIGN_BYTES=${MPPI_EIGEN_MAX_ALIGN_BYTES}
  PRIVATE MPPI_BUILD_PLUGIN_DIR="${MPPI_PLUGIN_OUTPUT_DIR}"
          MPPI_INSTALL_PLUGIN_DIR="${CMAKE_INSTALL_PREFIX}/${MPPI_PLUGIN_INSTALL_DIR}")
target_link_libraries(mppi_core PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE yaml-cpp fmt::fmt nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
target_include_directories(mppi_core SYSTEM PRIVATE ${Boost_INCLUDE_DIRS})
if(MPPI_WITH_CUDA)
  target_compile_definitions(mppi_core PUBLIC MPPI_WITH_CUDA=1)
  set_target_properties(mppi_core PROPERTIES CUDA_RUNTIME_LIBRARY Shared)
  target_link_libraries(mppi_core PUBLIC CUDA::cudart)
endif()
install(TARGETS mppi_core EXPORT mppiTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/mppi DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
