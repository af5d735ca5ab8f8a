// Small hand-checkable worlds shared by the sim tests.
#pragma once

#include <cmath>
#include <vector>

#include "pace/core/pose.h"
#include "pace/sim/random.h"
#include "pace/sim/ros_map.h"
#include "pace/sim/world.h"

namespace pace::sim::testing {

// Axis-aligned rectangle [x0, x1] x [y0, y1].
inline World Rectangle(double x0, double y0, double x1, double y1) {
  return *World::Create({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}});
}

// L-shape: a horizontal arm [0, 10] x [0, 2] and a vertical arm [8, 10] x [0, 10].
inline World LShape() { return *World::Create({{0, 0}, {10, 0}, {10, 10}, {8, 10}, {8, 2}, {0, 2}}); }

// Zig-zag corridor of width 2 with `bends` right-angle bends: alternating horizontal and vertical legs of
// length 8, built as a staircase polyline thickened to both sides.
inline World ZigZag(int bends) {
  // Staircase centre line: (0,0) -> (8,0) -> (8,8) -> (16,8) -> ...; corridor half-width 1.
  std::vector<Eigen::Vector2d> centre = {{0, 0}};
  for (int i = 0; i <= bends; ++i) {
    const Eigen::Vector2d last = centre.back();
    centre.push_back(i % 2 == 0 ? Eigen::Vector2d(last.x() + 8, last.y())
                                : Eigen::Vector2d(last.x(), last.y() + 8));
  }
  // Left side (upper-left offset) and right side (lower-right offset) of a staircase going right and up.
  Ring right, left;
  const int n = static_cast<int>(centre.size());
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d& p = centre[i];
    if (i == 0) {
      right.push_back({p.x(), p.y() - 1});
      left.push_back({p.x(), p.y() + 1});
    } else if (i == n - 1) {
      const bool horizontal = (bends % 2 == 0);  // last leg direction
      right.push_back(horizontal ? Eigen::Vector2d(p.x(), p.y() - 1) : Eigen::Vector2d(p.x() + 1, p.y()));
      left.push_back(horizontal ? Eigen::Vector2d(p.x(), p.y() + 1) : Eigen::Vector2d(p.x() - 1, p.y()));
    } else {
      // A staircase going right and up always has its right-hand wall corner at (+1, -1) from the centre
      // line's corner and its left-hand one at (-1, +1), whichever way the corner turns.
      right.push_back({p.x() + 1, p.y() - 1});
      left.push_back({p.x() - 1, p.y() + 1});
    }
  }
  Ring ring = right;
  for (auto it = left.rbegin(); it != left.rend(); ++it) ring.push_back(*it);
  return *World::Create(ring);
}

// A square hall of side `side` with a square pillar (side 0.8 m, turned by `turn` radians) every `pitch`.
inline World PillarHall(double side, double pitch, double turn) {
  Ring outer = {{0, 0}, {side, 0}, {side, side}, {0, side}};
  std::vector<Ring> holes;
  for (double x = pitch; x < side - 1.0; x += pitch) {
    for (double y = pitch; y < side - 1.0; y += pitch) {
      Ring h;
      for (int k = 0; k < 4; ++k) {
        const double a = turn + M_PI / 4 + k * M_PI / 2;
        h.push_back({x + 0.4 * M_SQRT2 * std::cos(a), y + 0.4 * M_SQRT2 * std::sin(a)});
      }
      holes.push_back(h);
    }
  }
  return *World::Create(outer, holes, "pillar-hall");
}

// A 18 x 15 m grid map at 0.05 m (as map_server writes them, traced as ImportRosMap does): a border wall and
// 260 random rectangular obstacles, about 600 to 700 edges.
inline World GridMap(uint64_t seed) {
  PgmImage img;
  img.width = 360;
  img.height = 300;
  img.maxval = 255;
  img.pixels.assign(static_cast<size_t>(img.width) * img.height, 254);
  auto set = [&](int r, int c, uint16_t v) { img.pixels[static_cast<size_t>(r) * img.width + c] = v; };
  for (int r = 0; r < img.height; ++r) {
    for (int c = 0; c < img.width; ++c) {
      if (r < 3 || c < 3 || r >= img.height - 3 || c >= img.width - 3) set(r, c, 0);
    }
  }
  Rng rng(seed);
  for (int k = 0; k < 260; ++k) {
    const int r0 = static_cast<int>(rng.Uniform(5, img.height - 20));
    const int c0 = static_cast<int>(rng.Uniform(5, img.width - 20));
    const int h = static_cast<int>(rng.Uniform(1, 9)), w = static_cast<int>(rng.Uniform(1, 9));
    for (int r = r0; r < r0 + h; ++r) {
      for (int c = c0; c < c0 + w; ++c) set(r, c, 0);
    }
  }
  RosMapYaml yaml;
  yaml.resolution = 0.05;
  yaml.origin[0] = -3.0;
  yaml.origin[1] = 1.0;
  return *WorldFromRosMap(yaml, img, "grid-map");
}

// GridMap 1..4 side by side (2 x 2) in one hall, about 36 x 30 m and 4,000 edges: a large imported map.
inline World GridMapHall() {
  const World tile = GridMap(1);
  const Eigen::Vector2d lo = tile.min_corner() - Eigen::Vector2d(0.5, 0.5);
  const Eigen::Vector2d size = tile.max_corner() - tile.min_corner() + Eigen::Vector2d(1.0, 1.0);
  const Ring outer = {lo, lo + Eigen::Vector2d(2 * size.x(), 0), lo + 2 * size,
                      lo + Eigen::Vector2d(0, 2 * size.y())};
  std::vector<Ring> holes;
  for (int t = 0; t < 4; ++t) {
    const World g = GridMap(1 + t);
    const Eigen::Vector2d shift((t % 2) * size.x(), (t / 2) * size.y());
    for (const Ring& h : g.holes()) {
      holes.push_back(h);
      for (auto& p : holes.back()) p += shift;
    }
  }
  return *World::Create(outer, holes, "grid-map-hall");
}

// `count` poses drawn uniformly over the world's bounds, kept where the clearance exceeds `clearance`.
inline std::vector<Pose2D> FreePoses(const World& w, uint64_t seed, int count, double clearance) {
  Rng rng(seed);
  std::vector<Pose2D> out;
  while (static_cast<int>(out.size()) < count) {
    const Eigen::Vector2d p(rng.Uniform(w.min_corner().x(), w.max_corner().x()),
                            rng.Uniform(w.min_corner().y(), w.max_corner().y()));
    const double theta = rng.Uniform(-M_PI, M_PI);
    if (w.Contains(p) && w.DistanceToBoundary(p) > clearance) out.push_back({p.x(), p.y(), theta});
  }
  return out;
}

}  // namespace pace::sim::testing
