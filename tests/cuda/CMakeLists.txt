# CUDA backend tests. Built only with CUDA; every test that needs a
# device skips with "no CUDA device: <reason>" where there is none (CI).
if(NOT MPPI_WITH_CUDA)
  return()
endif()
mppi_add_test(test_cuda_backend SOURCES test_cuda_backend.cpp LIBRARIES CUDA::cudart LABELS cuda gpu)
set(_cuda_test_plugins mppi_sampler_gaussian mppi_smoother_savitzky_golay mppi_dynamics_toys mppi_cost_toys
    mppi_dynamics_quadrotor mppi_cost_quadrotor_navigation mppi_dynamics_ground mppi_cost_ground_critics
    mppi_cost_costmap_obstacles)
foreach(t ${_cuda_test_plugins})
  if(TARGET ${t})
    add_dependencies(test_cuda_backend ${t})
  endif()
endforeach()

# The parameterisations' device halves and the CUDA optimizer's theta path
# against the CPU (map, control cost, shift; full iterations).
mppi_add_test(test_parameterization_cuda SOURCES test_parameterization_cuda.cpp LIBRARIES CUDA::cudart
              LABELS cuda gpu parameterization)
foreach(t ${_cuda_test_plugins} mppi_parameterization_basic)
  if(TARGET ${t})
    add_dependencies(test_parameterization_cuda ${t})
  endif()
endforeach()

# GPU timing sweep (not a test; run by scripts/gpu/run_device.sh).
add_executable(cuda_bench cuda_bench.cpp)
target_link_libraries(cuda_bench PRIVATE mppi_core CUDA::cudart)
set_target_properties(cuda_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/cuda)
foreach(t ${_cuda_test_plugins})
  if(TARGET ${t})
    add_dependencies(cuda_bench ${t})
  endif()
endforeach()
