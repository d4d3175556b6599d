set(_toy_plugins
  ${CMAKE_SOURCE_DIR}/plugins/sampler/gaussian/gaussian_sampler.cpp
  ${CMAKE_SOURCE_DIR}/plugins/smoother/savitzky_golay/savitzky_golay.cpp
  ${CMAKE_SOURCE_DIR}/plugins/dynamics/toys/toy_dynamics.cpp
  ${CMAKE_SOURCE_DIR}/plugins/cost/toys/quadratic_goal.cpp)
set(_toy_includes
  ${CMAKE_SOURCE_DIR}/plugins/sampler/gaussian ${CMAKE_SOURCE_DIR}/plugins/smoother/savitzky_golay
  ${CMAKE_SOURCE_DIR}/plugins/dynamics/toys ${CMAKE_SOURCE_DIR}/plugins/cost/toys)

mppi_add_test(test_philox SOURCES test_philox.cpp LABELS optimizer)

mppi_add_test(test_thread_pool SOURCES test_thread_pool.cpp ${CMAKE_SOURCE_DIR}/core/src/thread_pool.cpp
  LABELS optimizer)

# The toy plugins are compiled into the test binaries (their classes are used
# directly, without the registry).
mppi_add_test(test_optimizer SOURCES test_optimizer.cpp ${_toy_plugins} LIBRARIES fmt::fmt LABELS optimizer)
target_include_directories(test_optimizer PRIVATE ${_toy_includes})

mppi_add_test(test_optimizer_alloc SOURCES test_optimizer_alloc.cpp ${_toy_plugins} LIBRARIES fmt::fmt
  LABELS optimizer)
target_include_directories(test_optimizer_alloc PRIVATE ${_toy_includes})
