// libFuzzer target for the Nav2 inputs of the dds transport and the
// nav2_costmap map source: one byte picks the message (0 nav2_msgs/Costmap,
// 1 CostmapUpdate, 2 nav_msgs/OccupancyGrid, 3 tf2_msgs/TFMessage,
// 4 nav_msgs/Path), the rest is the sample's payload -> the generated
// deserialize (through SafePubSubType, as a reader does) -> the checks:
// CostmapInbox (costmap_inbox.hpp), TfBuffer (mppi/tf/tf_buffer.hpp),
// path_in_frame (nav2_io.hpp).
//   build-fuzz/tests/fuzz/fuzz_nav2 tests/fuzz/corpus/nav2   (seeds: make_nav2_corpus.py)
// Invariants (a trap is a finding): nothing throws; an accepted costmap has
// size_x * size_y == its data size; apply() changes at most the grid's cells
// and a second apply() changes none; every successful lookup gives finite
// numbers and a unit quaternion; an accepted path has one finite pose per
// input pose.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "costmap_inbox.hpp"
#include "mppi/dds/participant.hpp"
#include "mppi/dds/wire.hpp"
#include "mppi/tf/tf_buffer.hpp"
#include "nav2_io.hpp"
#include "nav2_msgs/msg/CostmapPubSubTypes.h"
#include "nav2_msgs/msg/CostmapUpdatePubSubTypes.h"
#include "nav_msgs/msg/OccupancyGridPubSubTypes.h"
#include "nav_msgs/msg/PathPubSubTypes.h"
#include "tf2_msgs/msg/TFMessagePubSubTypes.h"

namespace {

void check(bool ok) {
  if (!ok) __builtin_trap();
}

template <class PubSubT, class Msg>
bool decode(const std::uint8_t* data, std::size_t size, Msg* msg) {
  eprosima::fastrtps::rtps::SerializedPayload_t p(static_cast<std::uint32_t>(size));
  if (size) std::memcpy(p.data, data, size);
  p.length = static_cast<std::uint32_t>(size);
  mppi::dds::SafePubSubType<PubSubT> type;
  return type.deserialize(&p, msg);
}

mppi::GridGeometry grid_geometry() {
  mppi::GridGeometry g;
  g.size = {16, 12, 1};
  g.resolution = {0.5, 0.5, 1};
  g.origin = {-4.0, -3.0, -0.5};
  return g;
}

template <class PoseT>
void origin(const PoseT& p, mppi::maps::ReceivedCostmap* c) {
  c->origin_x = p.position().x();
  c->origin_y = p.position().y();
  c->origin_rotation = {p.orientation().x(), p.orientation().y(), p.orientation().z(), p.orientation().w()};
}

void apply_twice(mppi::maps::CostmapInbox& in) {
  mppi::VoxelGrid grid(grid_geometry(), mppi::Cell::kUnknown);
  check(in.apply(grid) <= grid.cell_count());
  check(in.apply(grid) == 0);
}

void costmap_in(const nav2_msgs::msg::dds_::Costmap_* full, const nav2_msgs::msg::dds_::CostmapUpdate_* upd,
                const nav_msgs::msg::dds_::OccupancyGrid_* occ) {
  mppi::maps::CostmapInbox in;
  in.reset(grid_geometry(), {});
  std::string why;
  if (upd) {  // after a valid full map of 4 x 2 at (-1, 0)
    std::vector<std::uint8_t> d(8, 0);
    mppi::maps::ReceivedCostmap base;
    base.frame_id = "odom";
    base.resolution = 0.5;
    base.size_x = 4;
    base.size_y = 2;
    base.origin_x = -1.0;
    base.data = d.data();
    base.data_size = d.size();
    check(in.accept(base, &why));
    mppi::maps::ReceivedUpdate u;
    u.frame_id = upd->header().frame_id();
    u.x = upd->x();
    u.y = upd->y();
    u.size_x = upd->size_x();
    u.size_y = upd->size_y();
    u.data = upd->data().data();
    u.data_size = upd->data().size();
    const bool ok = in.accept(u, &why);
    if (ok) check(static_cast<std::uint64_t>(u.size_x) * u.size_y == u.data_size && u.x + u.size_x <= 4);
    apply_twice(in);
    return;
  }
  mppi::maps::ReceivedCostmap c;
  if (full) {
    c.frame_id = full->header().frame_id();
    c.resolution = full->metadata().resolution();
    c.size_x = full->metadata().size_x();
    c.size_y = full->metadata().size_y();
    origin(full->metadata().origin(), &c);
    c.data = full->data().data();
    c.data_size = full->data().size();
  } else {
    c.occupancy = true;
    c.frame_id = occ->header().frame_id();
    c.resolution = occ->info().resolution();
    c.size_x = occ->info().width();
    c.size_y = occ->info().height();
    origin(occ->info().origin(), &c);
    c.data = occ->data().data();
    c.data_size = occ->data().size();
  }
  if (in.accept(c, &why)) check(static_cast<std::uint64_t>(c.size_x) * c.size_y == c.data_size);
  else check(!why.empty() && why.size() < 400);
  apply_twice(in);
}

void tf_in(const tf2_msgs::msg::dds_::TFMessage_& m) {
  mppi::tf::TfBufferOptions o;
  o.max_frames = 16;
  o.max_samples_per_edge = 8;
  mppi::tf::TfBuffer b(o);
  std::vector<std::string> frames;
  std::vector<double> times{0.0};
  for (const auto& ts : m.transforms()) {
    if (!mppi::dds::stamp_valid(ts.header().stamp())) continue;
    const double t = mppi::dds::from_wire(ts.header().stamp()).seconds();
    const auto& tr = ts.transform();
    mppi::tf::Transform T;
    T.translation = {tr.translation().x(), tr.translation().y(), tr.translation().z()};
    T.rotation = {tr.rotation().x(), tr.rotation().y(), tr.rotation().z(), tr.rotation().w()};
    std::string why;
    b.set_transform(ts.header().frame_id(), ts.child_frame_id(), t, T, (t == 0.0), &why);
    frames.push_back(ts.header().frame_id());
    frames.push_back(ts.child_frame_id());
    times.push_back(t);
    times.push_back(t + 0.05);
  }
  check(b.frame_count() <= 16);
  for (std::size_t i = 0; i < frames.size() && i < 8; ++i)
    for (std::size_t j = 0; j < frames.size() && j < 8; ++j)
      for (double t : times) {
        mppi::tf::Transform r;
        std::string why;
        if (!b.lookup(frames[i], frames[j], t, &r, &why)) continue;
        double n = 0;
        for (double v : r.rotation) n += v * v;
        for (double v : r.translation) check(std::isfinite(v));
        check(std::fabs(n - 1.0) < 1e-6);
      }
}

void path_in(const nav_msgs::msg::dds_::Path_& m) {
  mppi::tf::TfBuffer b;
  check(b.set_transform("map", "odom", 0.0, mppi::tf::Transform::planar(1, 2, 0.5), true, nullptr));
  std::vector<mppi::Pose> out;
  std::string why;
  if (!mppi::dds::path_in_frame(m, &b, "odom", 1000, &out, &why)) return;
  check(out.size() == m.poses().size());
  for (const auto& p : out)
    for (double v : p.position) check(std::isfinite(v));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t kind = data[0] % 5;
  ++data;
  --size;
  switch (kind) {
    case 0: {
      nav2_msgs::msg::dds_::Costmap_ m;
      if (decode<nav2_msgs::msg::dds_::Costmap_PubSubType>(data, size, &m)) costmap_in(&m, nullptr, nullptr);
      break;
    }
    case 1: {
      nav2_msgs::msg::dds_::CostmapUpdate_ m;
      if (decode<nav2_msgs::msg::dds_::CostmapUpdate_PubSubType>(data, size, &m)) costmap_in(nullptr, &m, nullptr);
      break;
    }
    case 2: {
      nav_msgs::msg::dds_::OccupancyGrid_ m;
      if (decode<nav_msgs::msg::dds_::OccupancyGrid_PubSubType>(data, size, &m)) costmap_in(nullptr, nullptr, &m);
      break;
    }
    case 3: {
      tf2_msgs::msg::dds_::TFMessage_ m;
      if (decode<tf2_msgs::msg::dds_::TFMessage_PubSubType>(data, size, &m)) tf_in(m);
      break;
    }
    default: {
      nav_msgs::msg::dds_::Path_ m;
      if (decode<nav_msgs::msg::dds_::Path_PubSubType>(data, size, &m)) path_in(m);
      break;
    }
  }
  return 0;
}
