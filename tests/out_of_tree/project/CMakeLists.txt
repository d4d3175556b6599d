# A third-party plugin project: everything it needs comes from find_package(mppi).
cmake_minimum_required(VERSION 3.16)
project(mppi_out_of_tree_plugin LANGUAGES CXX)
find_package(mppi REQUIRED)
mppi_add_plugin(oot_linear_cost SOURCES linear_cost.cpp)
# A planar robot (dynamics and a goal-pose cost) in one library.
mppi_add_plugin(oot_planar_robot SOURCES planar_robot.cpp)
