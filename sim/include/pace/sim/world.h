// pace/sim/world.h — a polygonal environment: one outer boundary and optional holes (obstacles).
//
// Free space is the interior of the outer ring minus the interiors of the holes. The outer ring is stored
// counter-clockwise and holes clockwise (Create() reorients), so free space is always on the left of every
// edge. Edges are numbered globally: the outer ring's edges first (edge i runs from vertex i to i + 1), then
// each hole's in order. Every geometric query of the simulator (LiDAR, Level-2, link distance, paths,
// collision) runs on this one type.
//
// World file (JSON, "pace.world" version 1; see sim/README.md):
//   {"format": "pace.world", "version": 1, "name": "world-000017",
//    "outer": [[x, y], ...], "holes": [[[x, y], ...], ...],     // metres, any orientation
//    "meta": {...}}                                              // free-form, kept verbatim
//
//   pace::StatusOr<pace::sim::World> w = pace::sim::LoadWorldJson("worlds/17.json");
//   if (!w.ok()) return w.status();    // "worlds/17.json: outer: edges 3 and 7 cross (polygon not simple)"
//   bool hit = w->DiscCollides({1.0, 2.0}, 0.3);
//
// Threading: immutable after Create(); concurrent const use is safe.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "pace/core/status.h"
#include "pace/sim/geometry.h"

namespace pace::sim {

namespace internal {
struct WorldCut;  // sim/src/local_world.cpp: builds cut worlds from rings it has already made valid
}  // namespace internal

// One boundary edge of the world; `ring` 0 is the outer boundary, 1.. the holes.
struct Edge {
  Eigen::Vector2d a;
  Eigen::Vector2d b;
  int ring = 0;
  int prev = 0;  // global index of the edge ending at a
  int next = 0;  // global index of the edge starting at b
};

class World {
 public:
  World() = default;

  // Validates (each ring >= 3 vertices, finite coordinates, simple, non-zero area, holes inside the outer
  // ring and not crossing it or each other) and orients the rings. The message names the ring and edges.
  static StatusOr<World> Create(Ring outer, std::vector<Ring> holes = {}, std::string name = "");

  const Ring& outer() const { return outer_; }
  const std::vector<Ring>& holes() const { return holes_; }
  const std::string& name() const { return name_; }
  const std::vector<Edge>& edges() const { return edges_; }
  // Axis-aligned bounds of the outer ring.
  Eigen::Vector2d min_corner() const { return min_; }
  Eigen::Vector2d max_corner() const { return max_; }
  // Total number of vertices (outer + holes); vertex v is the start of edge v.
  int num_vertices() const { return static_cast<int>(edges_.size()); }
  const Eigen::Vector2d& vertex(int v) const { return edges_[v].a; }

  // Whether p is in free space (inside the outer ring, outside every hole).
  bool Contains(const Eigen::Vector2d& p) const;
  // Distance from p to the nearest boundary edge (the clearance when Contains(p)).
  double DistanceToBoundary(const Eigen::Vector2d& p) const;
  // Whether a disc robot of `radius` at `center` touches a wall or leaves free space.
  bool DiscCollides(const Eigen::Vector2d& center, double radius) const;
  // Whether the closed segment [a, b] stays in free space without crossing or touching any edge, except at
  // a or b themselves when they are vertices (`skip_vertex_a` / `_b` give their indices, -1 for none).
  bool SegmentVisible(const Eigen::Vector2d& a, const Eigen::Vector2d& b, int skip_vertex_a = -1,
                      int skip_vertex_b = -1) const;
  // First boundary hit of the ray origin + t * dir, t > 0 (|dir| units): {t, edge}, or {inf, -1}.
  std::pair<double, int> RayCast(const Eigen::Vector2d& origin, const Eigen::Vector2d& dir) const;

  // Extra metadata kept with the file (JSON text of the "meta" object, "{}" when none).
  const std::string& meta_json() const { return meta_json_; }
  void set_meta_json(std::string meta) { meta_json_ = std::move(meta); }

 private:
  friend struct internal::WorldCut;
  // Rings already valid and oriented (outer counter-clockwise, holes clockwise): builds the edges only.
  static World FromOrientedRings(Ring outer, std::vector<Ring> holes, std::string name);

  Ring outer_;
  std::vector<Ring> holes_;
  std::string name_;
  std::string meta_json_ = "{}";
  std::vector<Edge> edges_;
  Eigen::Vector2d min_{0, 0};
  Eigen::Vector2d max_{0, 0};
};

// JSON text of a world file (see above), stable formatting so equal worlds give equal bytes.
std::string WorldToJson(const World& world);
// Parses and validates a world file's text. `source` prefixes error messages (a file name).
StatusOr<World> WorldFromJson(const std::string& text, const std::string& source = "world");
StatusOr<World> LoadWorldJson(const std::string& path);
// Writes atomically (temporary file, then rename).
Status SaveWorldJson(const World& world, const std::string& path);

}  // namespace pace::sim
