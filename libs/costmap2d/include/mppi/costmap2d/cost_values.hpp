// mppi/costmap2d/cost_values.hpp - the meaning of a costmap cell (Nav2's).
//
//   0          FREE_SPACE
//   1..252     graded cost (inflation decay, scaled static maps)
//   253        INSCRIBED_INFLATED_OBSTACLE: the robot's centre here puts an obstacle
//              inside its inscribed circle (a sure collision)
//   254        LETHAL_OBSTACLE: the cell itself is occupied
//   255        NO_INFORMATION: unknown
#pragma once

#include <cstdint>

namespace mppi {
namespace costmap2d {

constexpr std::uint8_t FREE_SPACE = 0;
constexpr std::uint8_t MAX_NON_OBSTACLE = 252;
constexpr std::uint8_t INSCRIBED_INFLATED_OBSTACLE = 253;
constexpr std::uint8_t LETHAL_OBSTACLE = 254;
constexpr std::uint8_t NO_INFORMATION = 255;

}  // namespace costmap2d
}  // namespace mppi
