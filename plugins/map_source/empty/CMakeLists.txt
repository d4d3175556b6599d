# `empty` map source.
mppi_add_plugin(mppi_map_source_empty SOURCES empty_map.cpp EXPORT_SOURCES plugin.cpp)
