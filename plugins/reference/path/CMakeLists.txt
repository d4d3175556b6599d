# `path` reference provider: a path of poses to follow, with progress along it.
mppi_add_plugin(mppi_reference_path SOURCES path_follower.cpp EXPORT_SOURCES plugin.cpp LIBRARIES fmt::fmt)
