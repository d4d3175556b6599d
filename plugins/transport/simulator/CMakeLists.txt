# `simulator` transport: the built-in quadrotor world.
# The implementation is an object library so that tests/simulator can link the
# same code directly; the plugin module adds only the export.
add_library(mppi_simulator_objs OBJECT sim_models.cpp simulator.cpp)
target_link_libraries(mppi_simulator_objs PUBLIC mppi_core mppi_quadrotor_model mppi_world)
target_include_directories(mppi_simulator_objs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(mppi_simulator_objs PUBLIC EIGEN_MAX_ALIGN_BYTES=${MPPI_EIGEN_MAX_ALIGN_BYTES})
set_target_properties(mppi_simulator_objs PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
mppi_add_plugin(mppi_transport_simulator SOURCES plugin.cpp $<TARGET_OBJECTS:mppi_simulator_objs>
                LIBRARIES mppi_world mppi_quadrotor_model)
target_include_directories(mppi_transport_simulator PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
