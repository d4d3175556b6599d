// Export of the `ground_truth`, `fov_observer` and `grid_file` map source plugins.
#include "basic.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::maps::GroundTruthSource, kMapSource, ground_truth, "1.0.0",
                   "Fully observable map: a copy of the world grid, refreshed when the world changes");
MPPI_EXPORT_PLUGIN(mppi::maps::FovObserverSource, kMapSource, fov_observer, "1.0.0",
                   "Partially observable map: starts unknown, filled from the world through a field-of-view mask");
MPPI_EXPORT_PLUGIN(mppi::maps::GridFileSource, kMapSource, grid_file, "1.0.0",
                   "World or map loaded from an MPPIGRID text file or an OctoMap .bt file");
