// map_server maps: YAML keys and errors, PGM/PNG decoding, nav2_map_server's
// pixel rules (trinary/scale/raw, negate, row order) and Nav2's static layer.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#if defined(MPPI_COSTMAP2D_HAS_PNG)
#include <png.h>
#endif

#include "mppi/costmap2d/map_io.hpp"

using namespace mppi::costmap2d;
namespace fs = std::filesystem;

namespace {

class MapIo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("mppi_costmap2d_map_io_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& bytes) {
    const std::string p = (dir_ / name).string();
    std::ofstream f(p, std::ios::binary);
    f << bytes;
    return p;
  }
  // 8-bit binary PGM, rows from the top.
  std::string pgm(const std::string& name, int w, int h, const std::vector<int>& px, int maxval = 255) {
    std::string s = "P5\n# written by the test\n" + std::to_string(w) + " " + std::to_string(h) + "\n" +
                    std::to_string(maxval) + "\n";
    for (int v : px) s.push_back(static_cast<char>(v));
    return write(name, s);
  }
  std::string yaml(const std::string& name, const std::string& body) { return write(name, body); }
  fs::path dir_;
};

const char* kYaml =
    "image: map.pgm\n"
    "resolution: 0.5\n"
    "origin: [-1.0, 2.0, 0.0]\n"
    "negate: 0\n"
    "occupied_thresh: 0.65\n"
    "free_thresh: 0.196\n";

}  // namespace

TEST_F(MapIo, TrinaryMapFollowsNav2MapServer) {
  // 3 x 2 image: top row (max y) then bottom row.
  //   occ = (255 - v) / 255: 0 -> 1.0 occupied, 254 -> 0.004 free,
  //   128 -> 0.498 unknown, 90 -> 0.647 (not > 0.65: unknown), 89 -> 0.651 occupied,
  //   205 -> 0.196 (not < 0.196: unknown)
  pgm("map.pgm", 3, 2, {0, 254, 128, 90, 89, 205});
  const std::string y = yaml("map.yaml", kYaml);
  OccupancyMap m;
  std::string err;
  ASSERT_TRUE(load_occupancy_map(y, &m, &err)) << err;
  EXPECT_EQ(m.width, 3);
  EXPECT_EQ(m.height, 2);
  EXPECT_EQ(m.meta.image_path, (dir_ / "map.pgm").string());
  // data row 0 = image bottom row.
  const std::vector<std::int8_t> want = {-1, 100, -1, 100, 0, -1};
  EXPECT_EQ(m.data, want);

  Costmap2D cm;
  ASSERT_TRUE(load_costmap(y, StaticLayerOptions{}, &cm, &err)) << err;
  EXPECT_EQ(cm.nx(), 3);
  EXPECT_EQ(cm.ny(), 2);
  EXPECT_DOUBLE_EQ(cm.resolution(), 0.5);
  EXPECT_DOUBLE_EQ(cm.origin_x(), -1.0);
  EXPECT_DOUBLE_EQ(cm.origin_y(), 2.0);
  // World (-0.75, 2.75) is cell (0, 1): the image's top-left pixel (0 = occupied).
  EXPECT_EQ(cm.at_world(-0.75, 2.75), LETHAL_OBSTACLE);
  EXPECT_EQ(cm.at(1, 1), FREE_SPACE);
  EXPECT_EQ(cm.at(2, 1), NO_INFORMATION);
  EXPECT_EQ(cm.at(0, 0), NO_INFORMATION);
  EXPECT_EQ(cm.at(1, 0), LETHAL_OBSTACLE);
  EXPECT_EQ(cm.at(2, 0), NO_INFORMATION);
  StaticLayerOptions no_track;
  no_track.track_unknown_space = false;
  ASSERT_TRUE(load_costmap(y, no_track, &cm, &err)) << err;
  EXPECT_EQ(cm.at(2, 1), FREE_SPACE);
}

TEST_F(MapIo, NegateScaleAndRawModes) {
  pgm("map.pgm", 4, 1, {0, 255, 100, 180});
  std::string err;
  OccupancyMap m;
  // negate: occ = v / 255.
  yaml("neg.yaml", std::string(kYaml).replace(std::string(kYaml).find("negate: 0"), 9, "negate: 1"));
  ASSERT_TRUE(load_occupancy_map((dir_ / "neg.yaml").string(), &m, &err)) << err;
  EXPECT_EQ(m.data, (std::vector<std::int8_t>{0, 100, -1, 100}));
  // scale: between the thresholds, rint((occ - free) / (occ_t - free) * 100).
  yaml("scale.yaml", std::string(kYaml) + "mode: scale\n");
  ASSERT_TRUE(load_occupancy_map((dir_ / "scale.yaml").string(), &m, &err)) << err;
  const double occ100 = (255.0 - 100) / 255, occ180 = (255.0 - 180) / 255;
  const int s100 = static_cast<int>(std::rint((occ100 - 0.196) / (0.65 - 0.196) * 100));
  const int s180 = static_cast<int>(std::rint((occ180 - 0.196) / (0.65 - 0.196) * 100));
  EXPECT_EQ(m.data, (std::vector<std::int8_t>{100, 0, static_cast<std::int8_t>(s100),
                                               static_cast<std::int8_t>(s180)}));
  EXPECT_EQ(s100, 91);
  EXPECT_EQ(s180, 22);
  // Static layer with trinary_costmap false grades: (uint8)(v / 100 * 254).
  StaticLayerOptions graded;
  graded.trinary_costmap = false;
  Costmap2D cm;
  ASSERT_TRUE(load_costmap((dir_ / "scale.yaml").string(), graded, &cm, &err)) << err;
  EXPECT_EQ(cm.at(0, 0), LETHAL_OBSTACLE);
  EXPECT_EQ(cm.at(1, 0), FREE_SPACE);
  EXPECT_EQ(cm.at(2, 0), static_cast<std::uint8_t>(91 / 100.0 * 254));
  EXPECT_EQ(cm.at(3, 0), static_cast<std::uint8_t>(22 / 100.0 * 254));
  // Trinary static layer: below the lethal threshold is free.
  ASSERT_TRUE(load_costmap((dir_ / "scale.yaml").string(), StaticLayerOptions{}, &cm, &err)) << err;
  EXPECT_EQ(cm.at(2, 0), FREE_SPACE);
  // raw: the pixel value itself if in [0, 100], else unknown (negate ignored).
  pgm("raw.pgm", 4, 1, {0, 100, 101, 37});
  yaml("raw.yaml", "image: raw.pgm\nresolution: 1\norigin: [0, 0, 0]\nnegate: 1\n"
                   "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: raw\n");
  ASSERT_TRUE(load_occupancy_map((dir_ / "raw.yaml").string(), &m, &err)) << err;
  EXPECT_EQ(m.data, (std::vector<std::int8_t>{0, 100, -1, 37}));
}

TEST_F(MapIo, AsciiPgmAndMaxval) {
  // P2 with comments and maxval 15: shade = v / 15.
  write("a.pgm", "P2\n# c\n3 1\n# c2\n15\n0 15\n  8\n");
  yaml("a.yaml", "image: a.pgm\nresolution: 1\norigin: [0, 0, 0]\nnegate: 0\n"
                 "occupied_thresh: 0.65\nfree_thresh: 0.196\n");
  OccupancyMap m;
  std::string err;
  ASSERT_TRUE(load_occupancy_map((dir_ / "a.yaml").string(), &m, &err)) << err;
  EXPECT_EQ(m.data, (std::vector<std::int8_t>{100, 0, -1}));
  // An absolute image path is used as is.
  const std::string abs = (dir_ / "a.pgm").string();
  fs::create_directories(dir_ / "sub");
  yaml("sub/b.yaml", "image: " + abs + "\nresolution: 1\norigin: [0, 0, 0]\n"
                     "occupied_thresh: 0.65\nfree_thresh: 0.196\n");
  ASSERT_TRUE(load_occupancy_map((dir_ / "sub/b.yaml").string(), &m, &err)) << err;
  EXPECT_EQ(m.meta.image_path, abs);
  EXPECT_FALSE(m.meta.negate);  // negate defaults to 0
}

TEST_F(MapIo, YamlErrorsNameFileLineColumn) {
  const std::string n = "m.yaml";
  MapMetadata meta;
  std::string err;
  auto bad = [&](const std::string& text, const std::string& where, const std::string& what) {
    err.clear();
    EXPECT_FALSE(parse_map_yaml(text, n, &meta, &err)) << text;
    EXPECT_EQ(err.find(where), 0u) << err;
    EXPECT_NE(err.find(what), std::string::npos) << err;
    EXPECT_EQ(err.find('\n'), std::string::npos) << err;
  };
  bad("image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 1.2\nfree_thresh: 0.1\n",
      "m.yaml:4:18:", "outside [0, 1]");
  bad("image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 0.6\nfree_thresh: -0.1\n",
      "m.yaml:5:14:", "free_thresh");
  bad("image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 0.3\nfree_thresh: 0.5\n",
      "m.yaml:5:14:", "free_thresh must be <= occupied_thresh");
  bad("image: map.pgm\nresolution: abc\norigin: [0, 0, 0]\noccupied_thresh: 0.6\nfree_thresh: 0.1\n",
      "m.yaml:2:13:", "not a number");
  bad("image: map.pgm\nresolution: 0.05\norigin: [0, 0]\noccupied_thresh: 0.6\nfree_thresh: 0.1\n",
      "m.yaml:3:9:", "[x, y, yaw]");
  bad("image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 0.6\nfree_thresh: 0.1\n"
      "mode: fancy\n",
      "m.yaml:6:7:", "trinary, scale or raw");
  bad("resolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 0.6\nfree_thresh: 0.1\n", "m.yaml:1:1:",
      "missing key 'image'");
  bad("image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0\n", "m.yaml:", "YAML syntax error");
  bad("image: a.pgm\nimage: b.pgm\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 0.6\n"
      "free_thresh: 0.1\n",
      "m.yaml:2:1:", "duplicate key 'image'");
  bad("image: map.pgm\nresolution: -1\norigin: [0, 0, 0]\noccupied_thresh: 0.6\nfree_thresh: 0.1\n",
      "m.yaml:2:13:", "must be > 0");
  bad("image: map.pgm\nresolution: 1\norigin: [0, 0, 0]\nnegate: maybe\noccupied_thresh: 0.6\n"
      "free_thresh: 0.1\n",
      "m.yaml:4:9:", "use 0 or 1");
  EXPECT_FALSE(load_map_yaml((dir_ / "none.yaml").string(), &meta, &err));
  EXPECT_NE(err.find("none.yaml: cannot read"), std::string::npos) << err;
}

TEST_F(MapIo, ImageErrorsSayWhatToFix) {
  OccupancyMap m;
  std::string err;
  yaml("map.yaml", kYaml);
  // Missing image.
  EXPECT_FALSE(load_occupancy_map((dir_ / "map.yaml").string(), &m, &err));
  EXPECT_NE(err.find("map.pgm: map image missing"), std::string::npos) << err;
  // Truncated P5.
  write("map.pgm", "P5\n4 4\n255\nabc");
  EXPECT_FALSE(load_occupancy_map((dir_ / "map.yaml").string(), &m, &err));
  EXPECT_NE(err.find("truncated: 4 x 4 pixels need 16 bytes, the file has 3"), std::string::npos) << err;
  // 16-bit PGM.
  write("map.pgm", "P5\n1 1\n65535\n\x01\x02");
  EXPECT_FALSE(load_occupancy_map((dir_ / "map.yaml").string(), &m, &err));
  EXPECT_NE(err.find("maxval 65535"), std::string::npos) << err;
  EXPECT_NE(err.find("8-bit"), std::string::npos) << err;
  // Bad header: position of the problem.
  write("map.pgm", "P5\n4 x\n255\n");
  EXPECT_FALSE(load_occupancy_map((dir_ / "map.yaml").string(), &m, &err));
  EXPECT_NE(err.find("map.pgm:2:3: PGM header: expected the height"), std::string::npos) << err;
  // P2 value above maxval, with its position.
  write("map.pgm", "P2\n2 1\n10\n3 11\n");
  EXPECT_FALSE(load_occupancy_map((dir_ / "map.yaml").string(), &m, &err));
  EXPECT_NE(err.find("map.pgm:4:3: PGM pixel value 11 exceeds maxval 10"), std::string::npos) << err;
  // Not an image at all / PBM.
  write("map.pgm", "hello");
  EXPECT_FALSE(load_occupancy_map((dir_ / "map.yaml").string(), &m, &err));
  EXPECT_NE(err.find("not a PGM image"), std::string::npos) << err;
  write("map.pgm", "P4\n1 1\n\x01");
  EXPECT_FALSE(load_occupancy_map((dir_ / "map.yaml").string(), &m, &err));
  EXPECT_NE(err.find("not supported"), std::string::npos) << err;
  // Non-zero yaw cannot make an axis-aligned costmap.
  pgm("map.pgm", 1, 1, {255});
  yaml("yaw.yaml", "image: map.pgm\nresolution: 1\norigin: [0, 0, 0.5]\noccupied_thresh: 0.65\n"
                   "free_thresh: 0.196\n");
  Costmap2D cm;
  EXPECT_FALSE(load_costmap((dir_ / "yaw.yaml").string(), StaticLayerOptions{}, &cm, &err));
  EXPECT_NE(err.find("origin yaw 0.5"), std::string::npos) << err;
  StaticLayerOptions o;
  o.lethal_threshold = 101;
  EXPECT_FALSE(load_costmap((dir_ / "map.yaml").string(), o, &cm, &err));
  EXPECT_NE(err.find("lethal_threshold 101"), std::string::npos) << err;
}

TEST(StaticLayer, InterpretValueIsNav2s) {
  StaticLayerOptions o;  // lethal 100, unknown -1, trinary, track unknown
  EXPECT_EQ(interpret_value(255, o), NO_INFORMATION);
  EXPECT_EQ(interpret_value(100, o), LETHAL_OBSTACLE);
  EXPECT_EQ(interpret_value(99, o), FREE_SPACE);
  EXPECT_EQ(interpret_value(0, o), FREE_SPACE);
  o.trinary_costmap = false;
  EXPECT_EQ(interpret_value(50, o), 127);  // (uint8)(0.5 * 254)
  EXPECT_EQ(interpret_value(99, o), 251);  // (uint8)(0.99 * 254) = 251.46
  o.lethal_threshold = 65;
  EXPECT_EQ(interpret_value(65, o), LETHAL_OBSTACLE);
  EXPECT_EQ(interpret_value(64, o), static_cast<std::uint8_t>(64.0 / 65 * 254));
  o.track_unknown_space = false;
  EXPECT_EQ(interpret_value(255, o), FREE_SPACE);
}

#if defined(MPPI_COSTMAP2D_HAS_PNG)
TEST_F(MapIo, PngGrayAndRgbaLikeNav2) {
  ASSERT_TRUE(png_supported());
  // Gray 2 x 1: 0 (occupied), 255 (free).
  png_image pi;
  std::memset(&pi, 0, sizeof pi);
  pi.version = PNG_IMAGE_VERSION;
  pi.width = 2;
  pi.height = 1;
  pi.format = PNG_FORMAT_GRAY;
  const unsigned char gray[2] = {0, 255};
  ASSERT_TRUE(png_image_write_to_file(&pi, (dir_ / "g.png").string().c_str(), 0, gray, 0, nullptr));
  yaml("g.yaml", "image: g.png\nresolution: 1\norigin: [0, 0, 0]\noccupied_thresh: 0.65\n"
                 "free_thresh: 0.196\n");
  OccupancyMap m;
  std::string err;
  ASSERT_TRUE(load_occupancy_map((dir_ / "g.yaml").string(), &m, &err)) << err;
  EXPECT_EQ(m.data, (std::vector<std::int8_t>{100, 0}));
  // RGBA: trinary averages R, G, B and the opacity; scale makes transparent unknown.
  std::memset(&pi, 0, sizeof pi);
  pi.version = PNG_IMAGE_VERSION;
  pi.width = 2;
  pi.height = 1;
  pi.format = PNG_FORMAT_RGBA;
  // Pixel 0: white but fully transparent -> shade (255*3 + 0) / 4 / 255 = 0.75,
  // occ 0.25: unknown in trinary. Pixel 1: opaque red -> shade (255 + 255) / 4 / 255 = 0.5.
  const unsigned char rgba[8] = {255, 255, 255, 0, 255, 0, 0, 255};
  ASSERT_TRUE(png_image_write_to_file(&pi, (dir_ / "c.png").string().c_str(), 0, rgba, 0, nullptr));
  yaml("c.yaml", "image: c.png\nresolution: 1\norigin: [0, 0, 0]\noccupied_thresh: 0.65\n"
                 "free_thresh: 0.196\n");
  ASSERT_TRUE(load_occupancy_map((dir_ / "c.yaml").string(), &m, &err)) << err;
  EXPECT_EQ(m.data, (std::vector<std::int8_t>{-1, -1}));
  yaml("c2.yaml", "image: c.png\nresolution: 1\norigin: [0, 0, 0]\noccupied_thresh: 0.6\n"
                  "free_thresh: 0.3\nmode: scale\n");
  ASSERT_TRUE(load_occupancy_map((dir_ / "c2.yaml").string(), &m, &err)) << err;
  // Opaque red without alpha in the mean: shade 255/3/255, occ 2/3 > 0.6: occupied.
  EXPECT_EQ(m.data, (std::vector<std::int8_t>{-1, 100}));
}
#else
TEST_F(MapIo, PngIsRefusedWithAFix) {
  EXPECT_FALSE(png_supported());
  write("g.png", std::string("\x89PNG\r\n\x1a\n", 8) + "rest");
  yaml("g.yaml", "image: g.png\nresolution: 1\norigin: [0, 0, 0]\noccupied_thresh: 0.65\n"
                 "free_thresh: 0.196\n");
  OccupancyMap m;
  std::string err;
  EXPECT_FALSE(load_occupancy_map((dir_ / "g.yaml").string(), &m, &err));
  EXPECT_NE(err.find("PNG images are not supported"), std::string::npos) << err;
  EXPECT_NE(err.find("convert the map to PGM"), std::string::npos) << err;
}
#endif
