// Built twice into one directory: two libraries exporting one name.
#include "test_plugins.hpp"

MPPI_EXPORT_PLUGIN(mppi_test::ConstantCost, kCost, reg_dup, "1.0.0", "duplicate name test");
