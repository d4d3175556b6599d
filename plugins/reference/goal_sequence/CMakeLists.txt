# `goal_sequence` reference provider: the mission's goals in order.
mppi_add_plugin(mppi_reference_goal_sequence SOURCES goal_sequence.cpp EXPORT_SOURCES plugin.cpp
                LIBRARIES fmt::fmt)
