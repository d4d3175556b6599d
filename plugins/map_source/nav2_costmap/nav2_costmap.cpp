// nav2_costmap.cpp - the `nav2_costmap` map source: Nav2's local costmap over
// DDS (nav2_msgs/Costmap on costmap_raw with its CostmapUpdate topic, or
// nav_msgs/OccupancyGrid on costmap) into the controller's one-layer grid,
// through CostmapInbox (costmap_inbox.hpp: the checks and the cell rules).
// QoS as Nav2 publishes them: reliable, transient local, keep last 1, so the
// last full map arrives when this reader joins. The node is on a
// participant of its own in domain_id (the dds transport's network
// settings). docs/dds.md, "Nav2".
#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "costmap_inbox.hpp"
#include "mppi/abi.hpp"
#include "mppi/dds/participant.hpp"
#include "mppi/map_source.hpp"
#include "nav2_msgs/msg/CostmapPubSubTypes.h"
#include "nav2_msgs/msg/CostmapUpdatePubSubTypes.h"
#include "nav_msgs/msg/OccupancyGridPubSubTypes.h"

namespace mppi {
namespace maps {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

class Nav2CostmapSource final : public MapSource {
 public:
  ~Nav2CostmapSource() override { shutdown(); }

  void initialize(VoxelGrid& grid) override {
    grid.reset(geometry_, Cell::kUnknown);
    grid.set_outside(outside_cell());
    // Bounded wait for the first map (transient local: it comes at once when published).
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_for_map_);
    while (inbox_.accepted() == 0 && std::chrono::steady_clock::now() < end)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    if (inbox_.accepted() == 0 && wait_for_map_ > 0 && logger_)
      logger_->warn(instance_name() + ": no costmap on '" + topic() + "' within " + std::to_string(wait_for_map_) +
                    " s; the grid starts unknown");
    inbox_.apply(grid);
  }

  void update(const MapUpdateInput&, VoxelGrid& grid) override { inbox_.apply(grid); }

  std::vector<Metric> metrics() const override {
    return {{"costmap_received", static_cast<double>(inbox_.received())},
            {"costmap_accepted", static_cast<double>(inbox_.accepted())},
            {"costmap_refused", static_cast<double>(inbox_.refused())},
            {"costmap_refused_size", static_cast<double>(inbox_.refused_size())},
            {"costmap_refused_frame", static_cast<double>(inbox_.refused_frame())},
            {"costmap_refused_geometry", static_cast<double>(inbox_.refused_geometry())},
            {"costmap_undecodable", static_cast<double>(undecodable())}};
  }

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override {
    p.add("input", &input_, std::string("costmap_raw")).choices({"costmap_raw", "occupancy_grid"})
        .describe("nav2_msgs/Costmap (values 0..255) with its updates, or nav_msgs/OccupancyGrid (-1, 0..100)");
    p.add("costmap_topic", &costmap_topic_, std::string("/local_costmap/costmap_raw"))
        .describe("nav2_msgs/Costmap in (input costmap_raw)");
    p.add("updates_topic", &updates_topic_, std::string("/local_costmap/costmap_raw_updates"))
        .describe("nav2_msgs/CostmapUpdate in (input costmap_raw); empty: off");
    p.add("occupancy_topic", &occupancy_topic_, std::string("/local_costmap/costmap"))
        .describe("nav_msgs/OccupancyGrid in (input occupancy_grid)");
    p.add("frame", &frame_, std::string("odom"))
        .describe("the costmaps' header.frame_id (Nav2's local costmap global_frame; the controller's frame)");
    p.add("bounds", &bounds_, std::vector<double>{-10, -10, 10, 10}).size(4).unit("m")
        .describe("the controller's grid [x_min, y_min, x_max, y_max] in frame; the costmap moves inside it");
    p.add("resolution", &resolution_, 0.05).positive().unit("m").describe("cell edge: the costmap's resolution");
    p.add("lethal_cost", &lethal_cost_, 253).range(1, 254)
        .describe("Costmap values >= this are occupied (253 inscribed, 254 lethal); 255 is unknown");
    p.add("lethal_occupancy", &lethal_occupancy_, 99).range(1, 100)
        .describe("OccupancyGrid values >= this are occupied (Nav2 maps 253 to 99, 254 to 100); -1 is unknown");
    p.add("unknown", &unknown_, std::string("unknown")).choices({"unknown", "free", "occupied"})
        .describe("what an unknown cell becomes");
    p.add("outside", &outside_, std::string("occupied")).choices({"free", "occupied", "unknown"})
        .describe("what a lookup outside the grid returns");
    p.add("wait_for_map", &wait_for_map_, 5.0).at_least(0).unit("s")
        .describe("initialize() waits this long (wall) for the first costmap");
    p.add("domain_id", &domain_id_, 0).range(0, 232).describe("DDS domain id (the dds transport's)");
    p.add("node_name", &node_name_, std::string("mppi_costmap_client")).describe("node name announced");
    p.add("namespace", &namespace_, std::string("")).describe("ROS 2 namespace of relative topic names");
    p.add("loopback_only", &loopback_only_, true).describe("UDPv4 on 127.0.0.1 only (as the dds transport's)");
    p.add("shared_memory", &shared_memory_, false).describe("as the dds transport's");
  }

  bool on_validate(std::string* error) const override {
    GridGeometry g;
    return make_geometry(&g, error);
  }

  void on_init(const InitContext& ctx) override {
    logger_ = ctx.logger;
    std::string err;
    if (!make_geometry(&geometry_, &err)) throw PluginError(err);
    CostmapInboxOptions o;
    o.frame = frame_;
    o.lethal_cost = lethal_cost_;
    o.lethal_occupancy = lethal_occupancy_;
    o.unknown = unknown_ == "free" ? Cell::kFree : unknown_ == "occupied" ? Cell::kOccupied : Cell::kUnknown;
    inbox_.reset(geometry_, o);
    for (int k = 0; k < 3; ++k) undecodable_at_init_[k] = undecodable_total(k);
    dds::NodeOptions no;
    // A participant of its own: a type registered on the process's shared
    // participant from this library would outlive the library when the
    // participant's last holder is another plugin (its code gone at deletion).
    no.shared_participant = false;
    no.domain_id = domain_id_;
    no.node_name = node_name_;
    no.node_namespace = namespace_;
    no.loopback_only = loopback_only_;
    no.shared_memory = shared_memory_;
    node_ = dds::Node::create(no, &err);
    if (!node_) throw PluginError(err);
    listener_.self = this;
    dds::QosSpec q;  // Nav2's costmap publisher: reliable, transient local, keep last 1
    q.depth = 1;
    q.transient_local = true;
    auto need = [&](fdds::DataReader* r) {
      if (!r) throw PluginError(err);
    };
    if (input_ == "costmap_raw") {
      need(node_->make_reader<nav2_msgs::msg::dds_::Costmap_PubSubType>(costmap_topic_, q, &listener_, &err));
      if (!updates_topic_.empty())
        need(node_->make_reader<nav2_msgs::msg::dds_::CostmapUpdate_PubSubType>(updates_topic_, q, &listener_, &err));
    } else {
      need(node_->make_reader<nav_msgs::msg::dds_::OccupancyGrid_PubSubType>(occupancy_topic_, q, &listener_, &err));
    }
    if (!node_->announce(&err)) throw PluginError(err);
  }

 private:
  struct Listener : fdds::DataReaderListener {
    Nav2CostmapSource* self = nullptr;
    void on_data_available(fdds::DataReader* r) override { self->take(r); }
  };

  void take(fdds::DataReader* r) {
    fdds::SampleInfo info;
    std::string why;
    const std::string type = r->type().get_type_name();
    if (type == "nav2_msgs::msg::dds_::Costmap_") {
      nav2_msgs::msg::dds_::Costmap_ m;
      while (r->take_next_sample(&m, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        ReceivedCostmap c;
        c.frame_id = m.header().frame_id();
        c.resolution = m.metadata().resolution();
        c.size_x = m.metadata().size_x();
        c.size_y = m.metadata().size_y();
        fill_origin(m.metadata().origin(), &c);
        c.data = m.data().data();
        c.data_size = m.data().size();
        if (!inbox_.accept(c, &why)) warn(why);
      }
    } else if (type == "nav2_msgs::msg::dds_::CostmapUpdate_") {
      nav2_msgs::msg::dds_::CostmapUpdate_ m;
      while (r->take_next_sample(&m, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        ReceivedUpdate u;
        u.frame_id = m.header().frame_id();
        u.x = m.x();
        u.y = m.y();
        u.size_x = m.size_x();
        u.size_y = m.size_y();
        u.data = m.data().data();
        u.data_size = m.data().size();
        if (!inbox_.accept(u, &why)) warn(why);
      }
    } else {
      nav_msgs::msg::dds_::OccupancyGrid_ m;
      while (r->take_next_sample(&m, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        ReceivedCostmap c;
        c.occupancy = true;
        c.frame_id = m.header().frame_id();
        c.resolution = m.info().resolution();
        c.size_x = m.info().width();
        c.size_y = m.info().height();
        fill_origin(m.info().origin(), &c);
        c.data = m.data().data();
        c.data_size = m.data().size();
        if (!inbox_.accept(c, &why)) warn(why);
      }
    }
  }

  template <class PoseT>
  static void fill_origin(const PoseT& p, ReceivedCostmap* c) {
    c->origin_x = p.position().x();
    c->origin_y = p.position().y();
    c->origin_rotation = {p.orientation().x(), p.orientation().y(), p.orientation().z(), p.orientation().w()};
  }

  // The first three refusals, then every 100th (listener thread).
  void warn(const std::string& why) {
    const std::uint64_t n = inbox_.refused();
    if (logger_ && (n <= 3 || n % 100 == 0)) logger_->warn(instance_name() + ": " + why + " [" + std::to_string(n) + " so far]");
  }

  std::string topic() const { return input_ == "costmap_raw" ? costmap_topic_ : occupancy_topic_; }

  static std::uint64_t undecodable_total(int k) {
    switch (k) {
      case 0: return dds::SafePubSubType<nav2_msgs::msg::dds_::Costmap_PubSubType>::refused();
      case 1: return dds::SafePubSubType<nav2_msgs::msg::dds_::CostmapUpdate_PubSubType>::refused();
      default: return dds::SafePubSubType<nav_msgs::msg::dds_::OccupancyGrid_PubSubType>::refused();
    }
  }
  std::uint64_t undecodable() const {
    std::uint64_t n = 0;
    for (int k = 0; k < 3; ++k) n += undecodable_total(k) - undecodable_at_init_[k];
    return n;
  }

  bool make_geometry(GridGeometry* g, std::string* error) const {
    if (bounds_.size() != 4 || !(bounds_[2] > bounds_[0]) || !(bounds_[3] > bounds_[1])) {
      *error = "bounds must be [x_min, y_min, x_max, y_max] with x_max > x_min and y_max > y_min";
      return false;
    }
    g->size = {static_cast<int>(std::ceil((bounds_[2] - bounds_[0]) / resolution_ - 1e-9)),
               static_cast<int>(std::ceil((bounds_[3] - bounds_[1]) / resolution_ - 1e-9)), 1};
    g->resolution = {resolution_, resolution_, 1.0};
    g->origin = {bounds_[0], bounds_[1], -0.5};
    return g->IsValid(error);
  }

  Cell outside_cell() const {
    return outside_ == "free" ? Cell::kFree : outside_ == "unknown" ? Cell::kUnknown : Cell::kOccupied;
  }

  void shutdown() { node_.reset(); }  // readers (and the listener's calls) go first

  std::string input_, costmap_topic_, updates_topic_, occupancy_topic_, frame_, unknown_, outside_, node_name_,
      namespace_;
  std::vector<double> bounds_;
  double resolution_ = 0.05, wait_for_map_ = 5.0;
  int lethal_cost_ = 253, lethal_occupancy_ = 99, domain_id_ = 0;
  bool loopback_only_ = true, shared_memory_ = false;
  Logger* logger_ = nullptr;
  GridGeometry geometry_;
  CostmapInbox inbox_;
  Listener listener_;
  std::unique_ptr<dds::Node> node_;
  std::uint64_t undecodable_at_init_[3] = {};
};

}  // namespace maps
}  // namespace mppi

MPPI_EXPORT_PLUGIN(mppi::maps::Nav2CostmapSource, kMapSource, nav2_costmap, "1.0.0",
                   "Nav2's local costmap over DDS (nav2_msgs/Costmap + updates, or nav_msgs/OccupancyGrid) into the grid");
