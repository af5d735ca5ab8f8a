#include "pace/sim/world.h"
#include "internal/json_points.h"
#include "pace/core/file.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

namespace pace::sim {

namespace {

std::string RingName(size_t ring) {
  return ring == 0 ? std::string("outer") : "holes[" + std::to_string(ring - 1) + "]";
}

Status ValidateRing(const Ring& ring, size_t index) {
  const std::string name = RingName(index);
  if (ring.size() < 3) {
    return InvalidArgumentError(name + ": " + std::to_string(ring.size()) +
                                " vertices; a polygon needs at least 3");
  }
  for (size_t i = 0; i < ring.size(); ++i) {
    if (!std::isfinite(ring[i].x()) || !std::isfinite(ring[i].y())) {
      return InvalidArgumentError(name + ": vertex " + std::to_string(i) + " is not finite");
    }
  }
  if (auto bad = FindSelfIntersection(ring)) {
    return InvalidArgumentError(name + ": edges " + std::to_string(bad->first) + " and " +
                                std::to_string(bad->second) + " intersect (the polygon is not simple)");
  }
  if (std::fabs(SignedArea(ring)) < 1e-9) return InvalidArgumentError(name + ": zero area");
  return Status::Ok();
}

}  // namespace

StatusOr<World> World::Create(Ring outer, std::vector<Ring> holes, std::string name) {
  PACE_RETURN_IF_ERROR(ValidateRing(outer, 0));
  for (size_t h = 0; h < holes.size(); ++h) PACE_RETURN_IF_ERROR(ValidateRing(holes[h], h + 1));
  if (SignedArea(outer) < 0) std::reverse(outer.begin(), outer.end());
  for (Ring& hole : holes) {
    if (SignedArea(hole) > 0) std::reverse(hole.begin(), hole.end());
  }
  // Rings must not cross each other; each hole lies inside the outer ring and outside the other holes.
  std::vector<const Ring*> rings = {&outer};
  for (const Ring& h : holes) rings.push_back(&h);
  for (size_t r = 0; r < rings.size(); ++r) {
    for (size_t s = r + 1; s < rings.size(); ++s) {
      const Ring& A = *rings[r];
      const Ring& B = *rings[s];
      for (size_t i = 0; i < A.size(); ++i) {
        for (size_t j = 0; j < B.size(); ++j) {
          if (SegmentsIntersect(A[i], A[(i + 1) % A.size()], B[j], B[(j + 1) % B.size()])) {
            return InvalidArgumentError(RingName(r) + " edge " + std::to_string(i) + " touches " +
                                        RingName(s) + " edge " + std::to_string(j));
          }
        }
      }
      if (r == 0 && !PointInRing(A, B[0])) {
        return InvalidArgumentError(RingName(s) + " lies outside the outer boundary");
      }
      if (r > 0 && (PointInRing(A, B[0]) || PointInRing(B, A[0]))) {
        return InvalidArgumentError(RingName(r) + " and " + RingName(s) + " are nested");
      }
    }
  }
  return FromOrientedRings(std::move(outer), std::move(holes), std::move(name));
}

World World::FromOrientedRings(Ring outer, std::vector<Ring> holes, std::string name) {
  World w;
  w.outer_ = std::move(outer);
  w.holes_ = std::move(holes);
  w.name_ = std::move(name);
  int base = 0;
  for (size_t r = 0; r <= w.holes_.size(); ++r) {
    const Ring& ring = r == 0 ? w.outer_ : w.holes_[r - 1];
    const int n = static_cast<int>(ring.size());
    for (int i = 0; i < n; ++i) {
      Edge e;
      e.a = ring[i];
      e.b = ring[(i + 1) % n];
      e.ring = static_cast<int>(r);
      e.prev = base + (i + n - 1) % n;
      e.next = base + (i + 1) % n;
      w.edges_.push_back(e);
    }
    base += n;
  }
  w.min_ = w.outer_[0];
  w.max_ = w.outer_[0];
  for (const auto& p : w.outer_) {
    w.min_ = w.min_.cwiseMin(p);
    w.max_ = w.max_.cwiseMax(p);
  }
  return w;
}

bool World::Contains(const Eigen::Vector2d& p) const {
  if (!PointInRing(outer_, p)) return false;
  for (const Ring& h : holes_) {
    if (PointInRing(h, p)) return false;
  }
  return true;
}

double World::DistanceToBoundary(const Eigen::Vector2d& p) const {
  double d = std::numeric_limits<double>::infinity();
  for (const Edge& e : edges_) d = std::min(d, DistanceToSegment(p, e.a, e.b));
  return d;
}

bool World::DiscCollides(const Eigen::Vector2d& center, double radius) const {
  return !Contains(center) || DistanceToBoundary(center) <= radius;
}

bool World::SegmentVisible(const Eigen::Vector2d& a, const Eigen::Vector2d& b, int skip_vertex_a,
                           int skip_vertex_b) const {
  for (int i = 0; i < static_cast<int>(edges_.size()); ++i) {
    const Edge& e = edges_[i];
    // Edges incident to an end vertex meet the segment there by construction.
    const bool incident_a = skip_vertex_a >= 0 && (i == skip_vertex_a || e.next == skip_vertex_a);
    const bool incident_b = skip_vertex_b >= 0 && (i == skip_vertex_b || e.next == skip_vertex_b);
    if (incident_a || incident_b) continue;
    if (SegmentsIntersect(a, b, e.a, e.b)) return false;
  }
  return Contains(0.5 * (a + b));
}

std::pair<double, int> World::RayCast(const Eigen::Vector2d& origin, const Eigen::Vector2d& dir) const {
  double best = std::numeric_limits<double>::infinity();
  int best_edge = -1;
  for (int i = 0; i < static_cast<int>(edges_.size()); ++i) {
    if (auto t = RaySegment(origin, dir, edges_[i].a, edges_[i].b); t && *t < best) {
      best = *t;
      best_edge = i;
    }
  }
  return {best, best_edge};
}

namespace internal {

StatusOr<std::vector<Eigen::Vector2d>> PointsFromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array()) return InvalidArgumentError(where + " must be an array of [x, y] pairs");
  std::vector<Eigen::Vector2d> points;
  points.reserve(j.size());
  for (size_t i = 0; i < j.size(); ++i) {
    const auto& p = j[i];
    if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number()) {
      return InvalidArgumentError(where + "[" + std::to_string(i) + "] must be [x, y] with numbers");
    }
    points.emplace_back(p[0].get<double>(), p[1].get<double>());
  }
  return points;
}

}  // namespace internal

namespace {

using internal::PointsFromJson;

}  // namespace

std::string WorldToJson(const World& world) {
  nlohmann::ordered_json j;
  j["format"] = "pace.world";
  j["version"] = 1;
  j["name"] = world.name();
  nlohmann::ordered_json outer = nlohmann::ordered_json::array();
  for (const auto& p : world.outer()) outer.push_back({p.x(), p.y()});
  j["outer"] = outer;
  nlohmann::ordered_json holes = nlohmann::ordered_json::array();
  for (const auto& h : world.holes()) {
    nlohmann::ordered_json ring = nlohmann::ordered_json::array();
    for (const auto& p : h) ring.push_back({p.x(), p.y()});
    holes.push_back(ring);
  }
  j["holes"] = holes;
  j["meta"] = nlohmann::ordered_json::parse(world.meta_json());
  return j.dump(1) + "\n";
}

StatusOr<World> WorldFromJson(const std::string& text, const std::string& source) {
  nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return InvalidArgumentError(source + ": not valid JSON");
  if (!j.is_object()) return InvalidArgumentError(source + ": expected a JSON object");
  // Checked by type before reading: json::value() throws when the key holds another type (found by the
  // world fuzz target: {"format": {...}} terminated the process).
  if (!j.contains("format") || !j["format"].is_string() || j["format"].get<std::string>() != "pace.world") {
    return InvalidArgumentError(source + ": \"format\" must be \"pace.world\"");
  }
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != 1) {
    return InvalidArgumentError(source + ": unsupported \"version\" (this reader knows version 1)");
  }
  if (!j.contains("outer")) return InvalidArgumentError(source + ": missing \"outer\"");
  StatusOr<Ring> outer = PointsFromJson(j["outer"], "outer");
  if (!outer.ok()) return outer.status().WithPrefix(source);
  std::vector<Ring> holes;
  if (j.contains("holes")) {
    if (!j["holes"].is_array()) return InvalidArgumentError(source + ": \"holes\" must be an array of rings");
    for (size_t h = 0; h < j["holes"].size(); ++h) {
      StatusOr<Ring> ring = PointsFromJson(j["holes"][h], "holes[" + std::to_string(h) + "]");
      if (!ring.ok()) return ring.status().WithPrefix(source);
      holes.push_back(std::move(*ring));
    }
  }
  std::string name = j.contains("name") && j["name"].is_string() ? j["name"].get<std::string>() : "";
  StatusOr<World> w = World::Create(std::move(*outer), std::move(holes), name);
  if (!w.ok()) return w.status().WithPrefix(source);
  if (j.contains("meta")) w->set_meta_json(j["meta"].dump());
  return w;
}

StatusOr<World> LoadWorldJson(const std::string& path) {
  PACE_ASSIGN_OR_RETURN(const std::string text, ReadFileText("world file", path));
  return WorldFromJson(text, path);
}

Status SaveWorldJson(const World& world, const std::string& path) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return UnavailableError(tmp + ": cannot write");
    out << WorldToJson(world);
    if (!out) return UnavailableError(tmp + ": write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) return UnavailableError(path + ": rename failed");
  return Status::Ok();
}

}  // namespace pace::sim
