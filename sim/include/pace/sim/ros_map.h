// pace/sim/ros_map.h — import of ROS map_server maps (YAML + PGM) as polygon worlds.
//
// The YAML is map_server's flat "key: value" file; this strict reader accepts exactly the keys image,
// resolution, origin ([x, y, yaw]), negate, occupied_thresh, free_thresh and mode (trinary, scale or raw),
// '#' comments and blank lines, and names the line of anything else. Images are binary (P5) or ASCII (P2) PGM,
// 8 or 16 bit. Pixels are classified as map_server does: p = (maxval - v) / maxval (or v / maxval with
// negate: 1); occupied when p > occupied_thresh, free when p < free_thresh, unknown otherwise (raw mode:
// p = v / 100, v > 100 unknown).
//
// Conversion (a decision, see sim/README.md): the world is the largest 4-connected region of free pixels;
// unknown pixels count as obstacles. Diagonal pinches (two free pixels touching only at a corner) are opened
// by dropping one of the two pixels, which keeps every boundary loop simple. The region's boundary is traced
// along pixel edges into one outer ring and one hole per enclosed obstacle, and collinear vertices are merged,
// so the polygon covers exactly the free pixels. Pixel (row, col) of the image (row 0 at the top) spans
// x in origin_x + [col, col + 1) * res, y in origin_y + [H - 1 - row, H - row) * res, rotated by yaw about
// the origin.
//
//   pace::StatusOr<pace::sim::World> w = pace::sim::ImportRosMap("maps/office.yaml");
//
// Threading: pure functions.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pace/core/status.h"
#include "pace/sim/world.h"

namespace pace::sim {

struct RosMapYaml {
  std::string image;             // path of the PGM, relative to the YAML's folder unless absolute
  double resolution = 0.0;       // metres per pixel
  double origin[3] = {0, 0, 0};  // x, y, yaw of the lower-left pixel corner
  int negate = 0;
  double occupied_thresh = 0.65;
  double free_thresh = 0.196;
  std::string mode = "trinary";
};

struct PgmImage {
  int width = 0;
  int height = 0;
  int maxval = 255;
  std::vector<uint16_t> pixels;  // row-major, row 0 at the top
};

StatusOr<RosMapYaml> ParseMapYaml(const std::string& text, const std::string& source = "map.yaml");
StatusOr<PgmImage> ParsePgm(const std::vector<uint8_t>& bytes, const std::string& source = "map.pgm");
// Builds the world from already-read parts (see above for the conversion).
StatusOr<World> WorldFromRosMap(const RosMapYaml& yaml, const PgmImage& image, const std::string& name = "");
// Reads the YAML and the PGM it names.
StatusOr<World> ImportRosMap(const std::string& yaml_path);

}  // namespace pace::sim
