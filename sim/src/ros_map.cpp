#include "pace/sim/ros_map.h"
#include "pace/core/file.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <queue>
#include <set>
#include <sstream>

namespace pace::sim {

namespace {

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

constexpr double kMaxResolutionM = 100.0;
constexpr double kMaxOriginM = 1e6;

bool ParseDouble(const std::string& s, double* out) {
  if (s.empty()) return false;
  char* end = nullptr;
  *out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(*out);
}

}  // namespace

StatusOr<RosMapYaml> ParseMapYaml(const std::string& text, const std::string& source) {
  RosMapYaml y;
  std::set<std::string> seen;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string where = source + ":" + std::to_string(line_no);
    if (const size_t hash = line.find('#'); hash != std::string::npos) line = line.substr(0, hash);
    line = Trim(line);
    if (line.empty()) continue;
    const size_t colon = line.find(':');
    if (colon == std::string::npos) return InvalidArgumentError(where + ": expected \"key: value\"");
    const std::string key = Trim(line.substr(0, colon));
    std::string value = Trim(line.substr(colon + 1));
    if (value.size() >= 2 && (value.front() == '"' || value.front() == '\'') &&
        value.back() == value.front()) {
      value = value.substr(1, value.size() - 2);
    }
    if (!seen.insert(key).second) return InvalidArgumentError(where + ": key \"" + key + "\" given twice");
    double d = 0;
    if (key == "image") {
      if (value.empty()) return InvalidArgumentError(where + ": image is empty");
      y.image = value;
    } else if (key == "resolution") {
      if (!ParseDouble(value, &d) || d <= 0 || d > kMaxResolutionM)
        return InvalidArgumentError(where +
                                    ": resolution must be a number > 0 and <= 100 (metres per pixel)");
      y.resolution = d;
    } else if (key == "origin") {
      if (value.size() < 2 || value.front() != '[' || value.back() != ']') {
        return InvalidArgumentError(where + ": origin must be [x, y, yaw]");
      }
      std::istringstream parts(value.substr(1, value.size() - 2));
      std::string tok;
      int k = 0;
      while (std::getline(parts, tok, ',')) {
        if (k >= 3 || !ParseDouble(Trim(tok), &d))
          return InvalidArgumentError(where + ": origin must be [x, y, yaw]");
        y.origin[k++] = d;
      }
      if (k != 3) return InvalidArgumentError(where + ": origin must have 3 numbers [x, y, yaw]");
      // Far from its origin a map's coordinates lose the precision the wall tracing needs (a fuzzed
      // origin of -2e33 m left no outer boundary); no robot map is a thousand kilometres from its origin.
      if (std::abs(y.origin[0]) > kMaxOriginM || std::abs(y.origin[1]) > kMaxOriginM) {
        return InvalidArgumentError(where + ": origin x and y must be within +-1e6 m");
      }
      if (std::abs(y.origin[2]) > 1000.0)
        return InvalidArgumentError(where + ": origin yaw must be within +-1000 rad");
    } else if (key == "negate") {
      if (value != "0" && value != "1") return InvalidArgumentError(where + ": negate must be 0 or 1");
      y.negate = value == "1";
    } else if (key == "occupied_thresh" || key == "free_thresh") {
      if (!ParseDouble(value, &d) || d < 0 || d > 1)
        return InvalidArgumentError(where + ": " + key + " must be in [0, 1]");
      (key == "free_thresh" ? y.free_thresh : y.occupied_thresh) = d;
    } else if (key == "mode") {
      if (value != "trinary" && value != "scale" && value != "raw") {
        return InvalidArgumentError(where + ": mode must be trinary, scale or raw");
      }
      y.mode = value;
    } else {
      return InvalidArgumentError(where + ": unknown key \"" + key + "\"");
    }
  }
  for (const char* required : {"image", "resolution", "origin", "occupied_thresh", "free_thresh"}) {
    if (!seen.count(required)) return InvalidArgumentError(source + ": missing key \"" + required + "\"");
  }
  if (y.free_thresh >= y.occupied_thresh) {
    return InvalidArgumentError(source + ": free_thresh must be below occupied_thresh");
  }
  return y;
}

StatusOr<PgmImage> ParsePgm(const std::vector<uint8_t>& b, const std::string& source) {
  size_t pos = 0;
  auto next_token = [&]() -> std::string {
    for (;;) {
      while (pos < b.size() && std::isspace(b[pos])) ++pos;
      if (pos < b.size() && b[pos] == '#') {
        while (pos < b.size() && b[pos] != '\n') ++pos;
        continue;
      }
      break;
    }
    std::string t;
    while (pos < b.size() && !std::isspace(b[pos]) && b[pos] != '#') t.push_back(static_cast<char>(b[pos++]));
    return t;
  };
  const std::string magic = next_token();
  if (magic != "P5" && magic != "P2") return InvalidArgumentError(source + ": not a PGM (expected P5 or P2)");
  PgmImage img;
  char* end = nullptr;
  // Header numbers are plain decimal tokens in range; strtol alone would wrap "4294967297" to 1 and read
  // "6x" as 6.
  const auto header_int = [](const std::string& t, long lo, long hi, int* out) {
    if (t.empty() || t.size() > 9 || t.find_first_not_of("0123456789") != std::string::npos) return false;
    const long v = std::strtol(t.c_str(), nullptr, 10);
    if (v < lo || v > hi) return false;
    *out = static_cast<int>(v);
    return true;
  };
  const std::string ws = next_token(), hs = next_token(), ms = next_token();
  if (!header_int(ws, 1, 20000, &img.width) || !header_int(hs, 1, 20000, &img.height)) {
    return InvalidArgumentError(source + ": bad size " + ws + " x " + hs);
  }
  if (!header_int(ms, 1, 65535, &img.maxval)) return InvalidArgumentError(source + ": bad maxval " + ms);
  const size_t n = static_cast<size_t>(img.width) * img.height;
  // The pixels must be there before they are allocated: a 20-byte header may declare 20000 x 20000.
  // Binary: n (or 2n) bytes after the one whitespace; ASCII: at least a digit and a separator per pixel.
  const size_t after = pos + 1 <= b.size() ? b.size() - (pos + 1) : 0;
  const size_t needed = magic == "P5" ? n * (img.maxval > 255 ? 2 : 1) : 2 * n - 1;
  if (after < needed) {
    return InvalidArgumentError(source + ": truncated pixel data (" + ws + " x " + hs + " pixels need " +
                                std::to_string(needed) + " bytes, " + std::to_string(after) + " follow)");
  }
  img.pixels.resize(n);
  if (magic == "P5") {
    ++pos;  // the single whitespace after maxval
    const size_t bytes = img.maxval > 255 ? 2 : 1;
    for (size_t i = 0; i < n; ++i) {
      img.pixels[i] =
          bytes == 1 ? b[pos + i] : static_cast<uint16_t>((b[pos + 2 * i] << 8) | b[pos + 2 * i + 1]);
    }
  } else {
    for (size_t i = 0; i < n; ++i) {
      const std::string t = next_token();
      const long v = std::strtol(t.c_str(), &end, 10);
      if (t.empty() || *end != '\0' || v < 0 || v > img.maxval) {
        return InvalidArgumentError(source + ": bad or missing pixel " + std::to_string(i));
      }
      img.pixels[i] = static_cast<uint16_t>(v);
    }
  }
  for (uint16_t v : img.pixels) {
    if (v > img.maxval) return InvalidArgumentError(source + ": pixel above maxval");
  }
  return img;
}

bool RosMapPixelIsFree(const RosMapYaml& y, int maxval, double v) {
  double p;
  if (y.mode == "raw") {
    if (v > 100) return false;
    p = v / 100.0;
  } else {
    p = y.negate ? v / maxval : (maxval - v) / maxval;
  }
  return p < y.free_thresh;
}

StatusOr<World> WorldFromRosMap(const RosMapYaml& y, const PgmImage& img, const std::string& name,
                                const RosMapOptions& options, std::vector<std::string>* warnings) {
  const int W = img.width, H = img.height;
  if (options.start && !options.start->allFinite())
    return InvalidArgumentError("ros map: start is not finite");
  if (!(options.start_search_radius_m >= 0) || !std::isfinite(options.start_search_radius_m)) {
    return InvalidArgumentError("ros map: start_search_radius_m must be a finite number >= 0");
  }
  // free[gy * W + gx] with gy = H - 1 - row (gy grows with y).
  std::vector<uint8_t> fr(static_cast<size_t>(W) * H, 0);
  size_t unknown_value_pixels = 0;
  for (int row = 0; row < H; ++row) {
    for (int col = 0; col < W; ++col) {
      const uint16_t v = img.pixels[static_cast<size_t>(row) * W + col];
      if (v == kMapSaverUnknownValue) ++unknown_value_pixels;
      if (RosMapPixelIsFree(y, img.maxval, v)) fr[static_cast<size_t>(H - 1 - row) * W + col] = 1;
    }
  }
  // map_saver's unknown value classified as free: unexplored space becomes free space. Only 8-bit images
  // (map_saver's); raw mode never gets here (205 > 100 is unknown).
  if (warnings != nullptr && img.maxval == 255 && RosMapPixelIsFree(y, img.maxval, kMapSaverUnknownValue)) {
    const double p = y.negate ? kMapSaverUnknownValue / 255.0 : (255.0 - kMapSaverUnknownValue) / 255.0;
    char buf[512];
    std::snprintf(
        buf, sizeof(buf),
        "ros map: free_thresh %g makes pixel value %d (map_saver's unknown) free "
        "(p = %s = %.4f < %g); %zu pixels of that value count as free, so unexplored space joins the "
        "free regions%s",
        y.free_thresh, kMapSaverUnknownValue, y.negate ? "205 / 255" : "(255 - 205) / 255", p, y.free_thresh,
        unknown_value_pixels,
        options.start ? "" : " and the largest one kept may be the outside of the map; give a start");
    warnings->push_back(buf);
  }
  auto at = [&](int gx, int gy) {
    return gx >= 0 && gy >= 0 && gx < W && gy < H && fr[static_cast<size_t>(gy) * W + gx];
  };
  // Open diagonal pinches until none is left (each pass only removes free pixels).
  for (bool changed = true; changed;) {
    changed = false;
    for (int gy = -1; gy < H; ++gy) {
      for (int gx = -1; gx < W; ++gx) {
        const bool a = at(gx, gy), b = at(gx + 1, gy), c = at(gx, gy + 1), d = at(gx + 1, gy + 1);
        if (a && d && !b && !c) {
          fr[static_cast<size_t>(gy + 1) * W + gx + 1] = 0;
          changed = true;
        } else if (b && c && !a && !d) {
          fr[static_cast<size_t>(gy + 1) * W + gx] = 0;
          changed = true;
        }
      }
    }
  }
  // 4-connected free regions; the kept one contains the start, else it is the largest.
  std::vector<int> label(fr.size(), -1);
  int best_label = -1;
  size_t best_size = 0;
  size_t regions = 0;
  for (size_t start = 0; start < fr.size(); ++start) {
    if (!fr[start] || label[start] >= 0) continue;
    const int l = static_cast<int>(start);
    size_t size = 0;
    std::queue<size_t> q;
    q.push(start);
    label[start] = l;
    while (!q.empty()) {
      const size_t i = q.front();
      q.pop();
      ++size;
      const int gx = static_cast<int>(i % W), gy = static_cast<int>(i / W);
      const int nb[4][2] = {{gx - 1, gy}, {gx + 1, gy}, {gx, gy - 1}, {gx, gy + 1}};
      for (const auto& n : nb) {
        if (!at(n[0], n[1])) continue;
        const size_t j = static_cast<size_t>(n[1]) * W + n[0];
        if (label[j] < 0) {
          label[j] = l;
          q.push(j);
        }
      }
    }
    ++regions;
    if (size > best_size) {
      best_size = size;
      best_label = l;
    }
  }
  if (best_label < 0) return InvalidArgumentError("ros map: no free pixels");
  const double c = std::cos(y.origin[2]), s = std::sin(y.origin[2]);
  if (options.start) {
    // The start in pixel units of the unrotated map (gx along the image columns, gy upwards).
    const double dx = options.start->x() - y.origin[0], dy = options.start->y() - y.origin[1];
    const double lx = (c * dx + s * dy) / y.resolution, ly = (-s * dx + c * dy) / y.resolution;
    const double r = options.start_search_radius_m / y.resolution;
    const double fx = std::floor(lx), fy = std::floor(ly);
    size_t found = fr.size();
    if (fx >= 0 && fy >= 0 && fx < W && fy < H && fr[static_cast<size_t>(fy) * W + static_cast<size_t>(fx)]) {
      found = static_cast<size_t>(fy) * W + static_cast<size_t>(fx);
    } else {
      // Nearest free pixel by the distance from the start to the pixel's square; ties: lowest gy, then gx.
      // Pixel window of the search disc, clamped in double first (a far start gives an empty window).
      auto clamped = [](double v, double lo, double hi) { return static_cast<int>(std::clamp(v, lo, hi)); };
      const int x0 = clamped(std::floor(lx - r), 0, W), x1 = clamped(std::floor(lx + r), -1, W - 1);
      const int y0 = clamped(std::floor(ly - r), 0, H), y1 = clamped(std::floor(ly + r), -1, H - 1);
      double best_d2 = r * r;
      for (int gy = y0; gy <= y1; ++gy) {
        for (int gx = x0; gx <= x1; ++gx) {
          const size_t i = static_cast<size_t>(gy) * W + gx;
          if (!fr[i]) continue;
          const double ex = std::max({gx - lx, 0.0, lx - (gx + 1)}),
                       ey = std::max({gy - ly, 0.0, ly - (gy + 1)});
          const double d2 = ex * ex + ey * ey;
          if (d2 <= best_d2 && (found == fr.size() || d2 < best_d2)) {
            best_d2 = d2;
            found = i;
          }
        }
      }
    }
    if (found == fr.size()) {
      char buf[256];
      std::snprintf(buf, sizeof(buf),
                    "ros map: start (%g, %g) is in no free region: no free pixel within %g m of it (%zu free "
                    "regions, largest %zu pixels)",
                    options.start->x(), options.start->y(), options.start_search_radius_m, regions,
                    best_size);
      return InvalidArgumentError(buf);
    }
    best_label = label[found];
  }
  auto in_region = [&](int gx, int gy) {
    return gx >= 0 && gy >= 0 && gx < W && gy < H && label[static_cast<size_t>(gy) * W + gx] == best_label;
  };
  // Directed boundary edges with the region on the left, keyed by their start vertex.
  using V = std::pair<int, int>;
  std::map<V, V> next;
  for (int gy = 0; gy < H; ++gy) {
    for (int gx = 0; gx < W; ++gx) {
      if (!in_region(gx, gy)) continue;
      if (!in_region(gx, gy - 1)) next[{gx, gy}] = {gx + 1, gy};
      if (!in_region(gx + 1, gy)) next[{gx + 1, gy}] = {gx + 1, gy + 1};
      if (!in_region(gx, gy + 1)) next[{gx + 1, gy + 1}] = {gx, gy + 1};
      if (!in_region(gx - 1, gy)) next[{gx, gy + 1}] = {gx, gy};
    }
  }
  auto to_world = [&](const V& v) {
    const double lx = v.first * y.resolution, ly = v.second * y.resolution;
    return Eigen::Vector2d(y.origin[0] + c * lx - s * ly, y.origin[1] + s * lx + c * ly);
  };
  std::vector<Ring> loops;
  while (!next.empty()) {
    const V start = next.begin()->first;
    std::vector<V> loop;
    V v = start;
    for (;;) {
      loop.push_back(v);
      auto it = next.find(v);
      if (it == next.end()) return InternalError("ros map: open boundary loop");
      const V w = it->second;
      next.erase(it);
      v = w;
      if (v == start) break;
    }
    // Merge collinear vertices.
    Ring ring;
    const size_t n = loop.size();
    for (size_t i = 0; i < n; ++i) {
      const V& a = loop[(i + n - 1) % n];
      const V& b = loop[i];
      const V& d = loop[(i + 1) % n];
      const long cross = static_cast<long>(b.first - a.first) * (d.second - b.second) -
                         static_cast<long>(b.second - a.second) * (d.first - b.first);
      if (cross != 0) ring.push_back(to_world(b));
    }
    loops.push_back(std::move(ring));
  }
  // The one counter-clockwise loop is the outer boundary; clockwise loops are obstacles inside it.
  int outer = -1;
  for (size_t i = 0; i < loops.size(); ++i) {
    if (SignedArea(loops[i]) > 0 && (outer < 0 || SignedArea(loops[i]) > SignedArea(loops[outer]))) {
      outer = static_cast<int>(i);
    }
  }
  if (outer < 0) return InternalError("ros map: no outer boundary");
  std::vector<Ring> holes;
  for (size_t i = 0; i < loops.size(); ++i) {
    if (static_cast<int>(i) != outer) holes.push_back(std::move(loops[i]));
  }
  return World::Create(std::move(loops[outer]), std::move(holes), name);
}

StatusOr<World> ImportRosMap(const std::string& yaml_path, const RosMapOptions& options,
                             std::vector<std::string>* warnings) {
  PACE_ASSIGN_OR_RETURN(const std::string yaml_text, ReadFileText("map YAML", yaml_path));
  PACE_ASSIGN_OR_RETURN(RosMapYaml y, ParseMapYaml(yaml_text, yaml_path));
  std::filesystem::path image(y.image);
  if (image.is_relative()) image = std::filesystem::path(yaml_path).parent_path() / image;
  PACE_ASSIGN_OR_RETURN(const std::vector<uint8_t> bytes,
                        ReadFileBytes("map image (named by " + yaml_path + ")", image.string()));
  PACE_ASSIGN_OR_RETURN(PgmImage img, ParsePgm(bytes, image.string()));
  std::vector<std::string> found;
  StatusOr<World> w =
      WorldFromRosMap(y, img, std::filesystem::path(yaml_path).stem().string(), options, &found);
  if (warnings != nullptr) {
    for (const std::string& m : found) warnings->push_back(yaml_path + ": " + m);
  }
  if (!w.ok()) return w.status().WithPrefix(yaml_path);
  return w;
}

}  // namespace pace::sim
