mppi_add_test(test_mission SOURCES test_mission.cpp
              LIBRARIES mppi_reference_goal_sequence_objs mppi_reference_path_objs mppi_world fmt::fmt
              LABELS mission unit)
