mppi_add_test(test_philox SOURCES test_philox.cpp LABELS optimizer)

mppi_add_test(test_thread_pool SOURCES test_thread_pool.cpp ${CMAKE_SOURCE_DIR}/core/src/thread_pool.cpp
  LABELS optimizer)

# The toy plugins' classes are used directly, without the registry: the tests
# link their object libraries.
set(_toy_plugins mppi_sampler_gaussian_objs mppi_smoother_savitzky_golay_objs mppi_dynamics_toys_objs
    mppi_cost_toys_objs)

mppi_add_test(test_optimizer SOURCES test_optimizer.cpp LIBRARIES ${_toy_plugins} LABELS optimizer)

mppi_add_test(test_optimizer_alloc SOURCES test_optimizer_alloc.cpp LIBRARIES ${_toy_plugins} LABELS optimizer)

mppi_add_test(test_temperature SOURCES test_temperature.cpp LIBRARIES ${_toy_plugins} LABELS optimizer)
