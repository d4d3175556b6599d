// reference_stage.hpp - the cycle's Reference: the pipeline's reference
// provider fed with the estimate's pose and the goals and paths the transport
// received; a static Reference when the pipeline has no provider.
//
// A goal from the transport outside the controller's map is refused (an
// event); any other goes to the provider, which may refuse it too. Paths go
// to the provider as they are. A speed limit from the transport
// (Transport::speed_limit()) lowers the cycle's Reference::speed_limit when
// it is below the provider's. Internal to mppi_core.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mppi/dynamics.hpp"
#include "mppi/reference.hpp"
#include "mppi/transport.hpp"
#include "mppi/voxel_grid.hpp"
#include "../loop_records.hpp"

namespace mppi {

class ReferenceStage {
 public:
  ReferenceStage(ReferenceProvider* provider, const Dynamics& dyn, const VoxelGrid* map, TimingRing& ring)
      : provider_(provider), dyn_(dyn), map_(map), ring_(ring) {
    path_.reserve(256);
    if (provider_) ref_ = &provider_->current();
  }

  /// Polls the transport, updates the provider; the result is valid until the next call.
  const Reference& update(Transport& tr, double elapsed, const float* x, OdometryData& odom) {
    Pose g;
    if (tr.poll_goal(&g)) accept_goal(g);
    if (tr.poll_path(&path_) && provider_) {
      std::string why;
      if (!provider_->set_path(path_, &why)) ++refused_goals_;
    }
    if (!provider_) return limited(tr, static_ref_);
    ReferenceInput in;
    in.time = elapsed;
    in.state = x;
    in.pose = dyn_.pose(x);
    // speed for rules such as "landed and slow": |v| does not depend on the frame
    in.has_velocity = dyn_.odometry_from_state(x, &odom, nullptr);
    if (in.has_velocity) in.velocity = odom.linear_velocity;
    return limited(tr, provider_->update(in));
  }

  const Reference& current() const { return *ref_; }
  std::uint64_t refused_goals() const { return refused_goals_; }

 private:
  // The provider's reference, or a copy of it under the transport's lower speed limit.
  const Reference& limited(const Transport& tr, const Reference& r) {
    const double limit = tr.speed_limit();
    if (limit > 0.0 && limit < r.speed_limit) {
      limited_ = r;
      limited_.speed_limit = limit;
      ref_ = &limited_;
    } else {
      ref_ = &r;
    }
    return *ref_;
  }
  void accept_goal(const Pose& g) {
    const auto& p = g.position;
    std::string why;
    if ((map_ && !map_->contains_point(p[0], p[1], p[2])) || !provider_ || !provider_->set_goal(g, &why)) {
      ++refused_goals_;
      push_event(ring_, EventCode::kGoalRefused, p[0], p[1], p[2]);
      return;
    }
    push_event(ring_, EventCode::kGoalAccepted, p[0], p[1], p[2]);
  }
  ReferenceProvider* provider_;
  const Dynamics& dyn_;
  const VoxelGrid* map_;
  TimingRing& ring_;
  Reference static_ref_, limited_;
  const Reference* ref_ = &static_ref_;
  std::vector<Pose> path_;
  std::uint64_t refused_goals_ = 0;
};

}  // namespace mppi
