#include "path_follower.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::plugins::PathProvider, kReference, path, "1.0.0",
                   "a path of poses to follow (from the YAML, a file or the transport), with progress along it");
