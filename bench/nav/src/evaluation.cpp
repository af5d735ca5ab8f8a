#include "pace/nav/evaluation.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>
#include <tuple>

#include <nlohmann/json.hpp>

#include "internal/eval_internal.h"
#include "pace/core/config.h"
#include "pace/core/file.h"
#include "pace/sim/random.h"
#include "pace/sim/render.h"
#include "pace/sim/ros_map.h"
#include "pace/sim/world_generator.h"

namespace pace::nav {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

Status EvalConfig::Validate() const {
  if (out_dir.empty()) return InvalidArgumentError("out_dir: empty (--out DIR is required)");
  if (cases.empty()) return InvalidArgumentError("cases: empty");
  for (char c : cases) PACE_RETURN_IF_ERROR(CaseFromLetter(c).status().WithPrefix("cases"));
  if (speeds.empty()) return InvalidArgumentError("speeds: empty");
  for (double s : speeds) PACE_RETURN_IF_ERROR(CheckInRange("speeds", s, 0.1, 20.0));
  if (world_file.empty()) {
    if (link_diameters.empty()) return InvalidArgumentError("link_diameters: empty");
    for (int l : link_diameters) PACE_RETURN_IF_ERROR(CheckCount("link_diameters", l, 1, 50));
  } else if (!start || !goal) {
    return InvalidArgumentError("world_file: an external world needs --start x,y and --goal x,y");
  }
  PACE_RETURN_IF_ERROR(CheckCount("episodes", episodes, 1, 1000000));
  PACE_RETURN_IF_ERROR(CheckCount("worlds_per_link_diameter", worlds_per_link_diameter, 1, 100000));
  PACE_RETURN_IF_ERROR(CheckCount("threads", threads, 0, 1024));
  PACE_RETURN_IF_ERROR(CheckCount("gallery_max", gallery_max, 0, 100000));
  PACE_RETURN_IF_ERROR(episode.Validate());
  return Status::Ok();
}

// ---------------------------------------------------------------------------------------------- CSV
std::string LegacyEpisodeCsvHeader() {
  return "case,speed,link_diameter,episode,success,collided,timed_out,time_s,time_limit_s,path_length_m,"
         "progress_m,final_distance_m,forecasts,world,reversed,seed,wall_s";
}

std::string EpisodeCsvHeader() { return LegacyEpisodeCsvHeader() + ",driven_m"; }

std::string EpisodeCsvLine(const EpisodeRow& r) {
  char driven[32] = "nan";
  if (std::isfinite(r.driven_m)) std::snprintf(driven, sizeof(driven), "%.3f", r.driven_m);
  char buf[512];
  std::snprintf(buf, sizeof(buf), "%c,%g,%d,%d,%d,%d,%d,%.2f,%.2f,%.3f,%.3f,%.3f,%d,%s,%d,%llu,%.3f,%s",
                r.nav_case, r.speed, r.link_diameter, r.episode, r.success ? 1 : 0, r.collided ? 1 : 0,
                r.timed_out ? 1 : 0, r.time_s, r.time_limit_s, r.path_length_m, r.progress_m,
                r.final_distance_m, r.forecasts, r.world.c_str(), r.reversed ? 1 : 0,
                static_cast<unsigned long long>(r.seed), r.wall_s, driven);
  return buf;
}

StatusOr<std::vector<EpisodeRow>> ReadEpisodeCsv(const std::string& path) {
  constexpr size_t kLegacyFields = 17, kFields = 18;
  std::vector<EpisodeRow> rows;
  std::ifstream in(path);
  if (!in) return rows;  // no file yet: nothing done
  std::string line;
  int line_no = 0;
  size_t fields = kFields;
  while (std::getline(in, line)) {
    ++line_no;
    // Every row is written with its newline: a line that ends the file without one was cut short.
    const bool unterminated = in.eof();
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line_no == 1) {
      if (line == EpisodeCsvHeader()) {
        fields = kFields;
      } else if (line == LegacyEpisodeCsvHeader()) {
        fields = kLegacyFields;  // before driven_m: it stays NaN
      } else {
        return InvalidArgumentError(path + ":1: unexpected header (written by another version?)");
      }
      continue;
    }
    if (unterminated) break;
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    // A line cut short by an interrupted write is dropped (it is rerun), anything else malformed is an error.
    if (f.size() != fields) {
      if (in.peek() == EOF) break;
      return InvalidArgumentError(path + ":" + std::to_string(line_no) + ": expected " +
                                  std::to_string(fields) + " fields");
    }
    try {
      EpisodeRow r;
      r.nav_case = f[0].empty() ? '?' : f[0][0];
      r.speed = std::stod(f[1]);
      r.link_diameter = std::stoi(f[2]);
      r.episode = std::stoi(f[3]);
      r.success = f[4] == "1";
      r.collided = f[5] == "1";
      r.timed_out = f[6] == "1";
      r.time_s = std::stod(f[7]);
      r.time_limit_s = std::stod(f[8]);
      r.path_length_m = std::stod(f[9]);
      r.progress_m = std::stod(f[10]);
      r.final_distance_m = std::stod(f[11]);
      r.forecasts = std::stoi(f[12]);
      r.world = f[13];
      r.reversed = f[14] == "1";
      r.seed = std::stoull(f[15]);
      r.wall_s = std::stod(f[16]);
      if (fields == kFields) {
        const std::string& d = f[17];
        r.driven_m = d == "nan" || d == "-nan" ? std::numeric_limits<double>::quiet_NaN() : std::stod(d);
      }
      rows.push_back(r);
    } catch (const std::exception&) {
      return InvalidArgumentError(path + ":" + std::to_string(line_no) + ": unreadable number");
    }
  }
  return rows;
}

namespace {

bool Interrupted(const EvalConfig& c) { return c.interrupt != nullptr && c.interrupt->load(); }

// ------------------------------------------------------------------------------------------- worlds
struct EvalWorld {
  sim::World world;
  std::string name;
  int link_diameter = 0;
  sim::Path path[2];  // [0] start -> goal, [1] goal -> start
  sim::PathTurns turns[2];
};

StatusOr<sim::Path> ReversedPath(const sim::Path& p) {
  std::vector<Eigen::Vector2d> pts(p.points().rbegin(), p.points().rend());
  return sim::Path::FromPoints(std::move(pts));
}

Status FinishWorld(EvalWorld& w, const sim::Path& forward, const sim::OracleConfig& oracle) {
  w.path[0] = forward;
  StatusOr<sim::Path> back = ReversedPath(forward);
  if (!back.ok()) return back.status().WithPrefix(w.name);
  w.path[1] = *std::move(back);
  for (int d = 0; d < 2; ++d) w.turns[d] = sim::DetectTurns(w.path[d], oracle);
  return Status::Ok();
}

// Test-split worlds of the dataset, grouped by link diameter.
StatusOr<std::map<int, std::vector<EvalWorld>>> LoadDatasetWorlds(const EvalConfig& config) {
  const std::string manifest_path = (fs::path(config.data_dir) / "manifest.json").string();
  PACE_ASSIGN_OR_RETURN(const std::string text, ReadFileText("dataset manifest", manifest_path));
  nlohmann::json manifest = nlohmann::json::parse(text, nullptr, false);
  if (manifest.is_discarded() || !manifest.contains("splits") || !manifest["splits"].contains("test")) {
    return InvalidArgumentError(manifest_path + ": not a pace dataset manifest (no splits.test)");
  }
  const std::set<int> wanted(config.link_diameters.begin(), config.link_diameters.end());
  std::map<int, std::vector<EvalWorld>> out;
  std::vector<int64_t> ids = manifest["splits"]["test"]["world_ids"].get<std::vector<int64_t>>();
  std::sort(ids.begin(), ids.end());
  for (int64_t id : ids) {
    char name[32];
    std::snprintf(name, sizeof(name), "worlds/%06lld.json", static_cast<long long>(id));
    const std::string file = (fs::path(config.data_dir) / name).string();
    PACE_ASSIGN_OR_RETURN(sim::World world, sim::LoadWorldJson(file));
    nlohmann::json meta = nlohmann::json::parse(world.meta_json(), nullptr, false);
    if (meta.is_discarded() || !meta.contains("link_diameter")) {
      return InvalidArgumentError(file + ": meta.link_diameter missing");
    }
    if (meta.value("split", std::string("test")) != "test") {
      return InvalidArgumentError(file + ": listed as test but meta.split is " + meta["split"].dump());
    }
    const int ld = meta["link_diameter"].get<int>();
    if (!wanted.count(ld)) continue;
    EvalWorld w;
    w.name = "test/" + std::to_string(id);
    w.link_diameter = ld;
    w.world = std::move(world);
    StatusOr<sim::Path> path = sim::MissionPath(w.world);
    if (!path.ok()) return path.status().WithPrefix(file);
    PACE_RETURN_IF_ERROR(FinishWorld(w, *path, config.episode.oracle));
    out[ld].push_back(std::move(w));
  }
  for (int ld : config.link_diameters) {
    if (out[ld].empty()) {
      return NotFoundError(config.data_dir + ": no test world with link diameter " + std::to_string(ld));
    }
  }
  return out;
}

// Fresh worlds from the generator (VisDiff recipe), world_seed of their own, generated in parallel.
StatusOr<std::map<int, std::vector<EvalWorld>>> GenerateWorlds(const EvalConfig& config, int threads) {
  struct Item {
    int ld;
    int k;
  };
  std::vector<Item> items;
  const int per_ld = std::min(config.worlds_per_link_diameter, config.episodes);
  for (int ld : config.link_diameters)
    for (int k = 0; k < per_ld; ++k) items.push_back({ld, k});
  std::vector<std::optional<EvalWorld>> made(items.size());
  std::vector<Status> errors(items.size());
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i = next++; i < items.size(); i = next++) {
      sim::GeneratorConfig gc;
      gc.min_link_diameter = gc.max_link_diameter = items[i].ld;
      StatusOr<sim::GeneratedWorld> g =
          sim::GenerateWorld(gc, config.world_seed, items[i].ld * 100000 + items[i].k);
      if (!g.ok()) {
        errors[i] = g.status();
        continue;
      }
      EvalWorld w;
      w.name = "gen" + std::to_string(config.world_seed) + "/" + std::to_string(items[i].ld) + "-" +
               std::to_string(items[i].k);
      w.link_diameter = items[i].ld;
      w.world = std::move(g->world);
      errors[i] = FinishWorld(w, g->plan.path, config.episode.oracle);
      if (errors[i].ok()) made[i] = std::move(w);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(work);
  for (auto& th : pool) th.join();
  std::map<int, std::vector<EvalWorld>> out;
  for (size_t i = 0; i < items.size(); ++i) {
    if (!errors[i].ok()) return errors[i].WithPrefix("generating worlds");
    out[items[i].ld].push_back(std::move(*made[i]));
  }
  return out;
}

StatusOr<std::map<int, std::vector<EvalWorld>>> LoadExternalWorld(const EvalConfig& config) {
  const std::string& f = config.world_file;
  const std::string ext = fs::path(f).extension().string();
  // A ROS map keeps the free region that contains --start; its warnings go to stderr.
  sim::RosMapOptions ros_options;
  ros_options.start = config.start;
  std::vector<std::string> warnings;
  StatusOr<sim::World> world = (ext == ".yaml" || ext == ".yml")
                                   ? sim::ImportRosMap(f, ros_options, &warnings)
                                   : sim::LoadWorldJson(f);
  for (const std::string& m : warnings) std::fprintf(stderr, "warning: %s\n", m.c_str());
  if (!world.ok()) return world.status();
  StatusOr<sim::PlannedPath> plan = sim::PlanMedialAxisPath(*world, *config.start, *config.goal, {});
  if (!plan.ok()) return plan.status().WithPrefix(f + ": no path from --start to --goal");
  EvalWorld w;
  w.name = fs::path(f).filename().string();
  w.world = *std::move(world);
  PACE_RETURN_IF_ERROR(FinishWorld(w, plan->path, config.episode.oracle));
  std::map<int, std::vector<EvalWorld>> out;
  out[0].push_back(std::move(w));
  return out;
}

// ------------------------------------------------------------------------------------------ settings
nlohmann::json SettingsJson(const EvalConfig& c) {
  const EpisodeConfig& e = c.episode;
  nlohmann::json j;
  j["format"] = "pace.eval_nav";
  j["version"] = 1;
  j["seed"] = c.seed;
  j["data_dir"] = c.data_dir;
  j["world_seed"] =
      c.data_dir.empty() && c.world_file.empty() ? nlohmann::json(c.world_seed) : nlohmann::json();
  j["worlds_per_link_diameter"] = c.worlds_per_link_diameter;
  j["world_file"] = c.world_file;
  if (c.start) j["start"] = {c.start->x(), c.start->y()};
  if (c.goal) j["goal"] = {c.goal->x(), c.goal->y()};
  j["forecaster"] = c.forecaster_name;
  j["episode"] = {
      {"goal_tolerance_m", e.goal_tolerance_m},
      {"robot_radius_m", e.robot_radius_m},
      {"time_limit_factor", e.time_limit_factor},
      {"time_limit_margin_s", e.time_limit_margin_s},
      {"control_period_s", e.control_period_s},
      {"substeps", e.substeps},
      {"level2_period_steps", e.level2_period_steps},
      {"num_rollouts", e.num_rollouts},
      {"robot", e.robot.name},
      {"lethal_margin_cells",
       e.lethal_margin_cells >= 0.0 ? e.lethal_margin_cells : e.robot.lethal_margin_cells},
      {"actuation_delay_s", e.actuation_delay_s},
      {"braking_weight", e.braking_weight},
      {"horizon_steps", e.horizon_steps},
      {"goal_metric", e.goal_metric == planner::GoalMetric::kGeodesic ? "geodesic" : "euclidean"}};
  // Only when set, so that runs from before the option still resume.
  if (e.collision_horizon_steps != 0) j["episode"]["collision_horizon_steps"] = e.collision_horizon_steps;
  // The effective value, the preset's unless overridden: the car presets' default changed (0 -> 20), and a
  // run made before must not resume with it. Left out when 0, as every run before the option was.
  if (const int a = e.avoidable_after_steps >= 0 ? e.avoidable_after_steps : e.robot.avoidable_after_steps;
      a != 0)
    j["episode"]["avoidable_after_steps"] = a;
  if (e.stall_free_horizon_steps >= 0) j["episode"]["stall_free_horizon_steps"] = e.stall_free_horizon_steps;
  if (e.stall_free_rollouts >= 0) j["episode"]["stall_free_rollouts"] = e.stall_free_rollouts;
  if (e.reverse_max_mps >= 0.0) j["episode"]["reverse_max_mps"] = e.reverse_max_mps;
  if (e.noise_std_v >= 0.0) j["episode"]["noise_std_v"] = e.noise_std_v;
  if (e.noise_std_steer >= 0.0) j["episode"]["noise_std_steer"] = e.noise_std_steer;
  // The effective value, as for avoidable_after_steps: left out when 1, as every run before the option was.
  if (const double k = e.goal_cost_factor >= 0.0 ? e.goal_cost_factor : e.robot.goal_cost_factor; k != 1.0)
    j["episode"]["goal_cost_factor"] = k;
  if (!e.costmap.extend_observed_obstacles) j["episode"]["extend_observed_obstacles"] = false;
  return j;
}

Status CheckOrWriteSettings(const EvalConfig& c) {
  const std::string path = (fs::path(c.out_dir) / "settings.json").string();
  const nlohmann::json now = SettingsJson(c);
  if (fs::exists(path)) {
    PACE_ASSIGN_OR_RETURN(const std::string text, ReadFileText("evaluation settings", path));
    nlohmann::json before = nlohmann::json::parse(text, nullptr, false);
    if (before != now) {
      return FailedPreconditionError(path + ": this directory holds a run with other settings (" +
                                     before.dump() + "); use another --out or the same settings");
    }
    return Status::Ok();
  }
  std::ofstream out(path);
  out << now.dump(2) << "\n";
  if (!out) return InternalError(path + ": cannot write");
  return Status::Ok();
}

// ------------------------------------------------------------------------------------------- gallery
Status DrawFailure(const EvalWorld& w, const sim::Path& path, const EpisodeResult& r, const std::string& file,
                   const std::string& caption) {
  sim::RenderScene scene;
  scene.world = &w.world;
  scene.path = &path;
  scene.robot = r.last_pose;
  scene.level1 = r.last_level1.cells().empty() ? nullptr : &r.last_level1;
  scene.level2 = r.last_level2.cells().empty() ? nullptr : &r.last_level2;
  scene.g1 = r.last_g1_world;
  scene.g2 = r.last_g2_world;
  sim::RenderOptions options;
  PACE_RETURN_IF_ERROR(sim::RenderPng(scene, options, file));
  return internal::OverlayTrajectory(file, w.world, options, r.trajectory, caption);
}

std::string FormatDuration(double s) {
  char buf[32];
  if (!std::isfinite(s) || s < 0) return "--";
  const long t = std::lround(s);
  if (t >= 3600)
    std::snprintf(buf, sizeof(buf), "%ldh%02ldm", t / 3600, (t / 60) % 60);
  else
    std::snprintf(buf, sizeof(buf), "%ldm%02lds", t / 60, t % 60);
  return buf;
}

}  // namespace

// ------------------------------------------------------------------------------------------------ run
Status RunEvaluation(const EvalConfig& config_in, ForecastSource* forecaster) {
  EvalConfig config = config_in;
  PACE_RETURN_IF_ERROR(config.Validate());
  const bool external = !config.world_file.empty();
  if (external) config.link_diameters = {0};
  std::vector<NavCase> cases;
  for (char c : config.cases) {
    NavCase nc = *CaseFromLetter(c);
    if (std::find(cases.begin(), cases.end(), nc) == cases.end()) cases.push_back(nc);
  }
  for (NavCase c : cases) {
    if (UsesForecast(c) && forecaster == nullptr) {
      return FailedPreconditionError(std::string("case ") + CaseLetter(c) +
                                     " needs forecasts: give --model DIR (in-process) or --server HOST:PORT");
    }
  }
  const int threads = config.threads > 0 ? config.threads : std::max(1u, std::thread::hardware_concurrency());

  std::error_code ec;
  fs::create_directories(fs::path(config.out_dir) / "gallery", ec);
  if (ec) return InternalError(config.out_dir + ": cannot create (" + ec.message() + ")");
  PACE_RETURN_IF_ERROR(CheckOrWriteSettings(config));

  StatusOr<std::map<int, std::vector<EvalWorld>>> worlds =
      external ? LoadExternalWorld(config)
               : (config.data_dir.empty() ? GenerateWorlds(config, threads) : LoadDatasetWorlds(config));
  if (!worlds.ok()) return worlds.status();

  const std::string csv_path = (fs::path(config.out_dir) / "episodes.csv").string();
  PACE_ASSIGN_OR_RETURN(std::vector<EpisodeRow> previous, ReadEpisodeCsv(csv_path));
  std::set<std::tuple<char, std::string, int, int>> done_keys;
  auto speed_key = [](double s) {
    char b[32];
    std::snprintf(b, sizeof(b), "%g", s);
    return std::string(b);
  };
  for (const EpisodeRow& r : previous)
    done_keys.insert({r.nav_case, speed_key(r.speed), r.link_diameter, r.episode});

  struct Job {
    NavCase nav_case;
    double speed;
    int ld;
    int episode;
  };
  std::vector<Job> jobs;
  // Episode index outermost: an interrupted run has filled every cell about evenly.
  for (int i = 0; i < config.episodes; ++i)
    for (int ld : config.link_diameters)
      for (double speed : config.speeds)
        for (NavCase c : cases)
          if (!done_keys.count({CaseLetter(c), speed_key(speed), ld, i})) jobs.push_back({c, speed, ld, i});

  // Rewrite the file when it was empty or its last line was cut short, so new rows start on a fresh line.
  {
    std::ofstream out(csv_path, std::ios::trunc);
    out << EpisodeCsvHeader() << "\n";
    for (const EpisodeRow& r : previous) out << EpisodeCsvLine(r) << "\n";
    if (!out) return InternalError(csv_path + ": cannot write");
  }
  std::ofstream csv(csv_path, std::ios::app);

  std::mutex mu;
  std::condition_variable cv;
  std::vector<EpisodeRow> rows = previous;
  Status first_error;
  std::atomic<size_t> next{0};
  std::atomic<int> finished{0};
  std::atomic<int> gallery_used{0};
  std::atomic<bool> stop{false};
  const auto t_start = Clock::now();

  auto worker = [&] {
    for (size_t j = next++; j < jobs.size() && !stop && !Interrupted(config); j = next++) {
      const Job& job = jobs[j];
      const std::vector<EvalWorld>& set = (*worlds).at(job.ld);
      const EvalWorld& w = set[job.episode % set.size()];
      const int dir = static_cast<int>((job.episode / set.size()) % 2);
      EpisodeConfig ec = config.episode;
      ec.max_speed_mps = job.speed;
      const uint64_t seed =
          sim::StreamSeed(config.seed, static_cast<uint64_t>(job.ld), static_cast<uint64_t>(job.episode));
      EpisodeSpec spec{
          &w.world,
          &w.path[dir],
          &w.turns[dir],
          job.nav_case,
          seed,
          std::to_string(job.speed) + "," + std::to_string(job.ld) + "," + std::to_string(job.episode)};
      const auto t0 = Clock::now();
      StatusOr<EpisodeResult> r = RunEpisode(spec, ec, forecaster);
      const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
      if (!r.ok()) {
        std::lock_guard<std::mutex> lock(mu);
        if (first_error.ok()) first_error = r.status().WithPrefix(w.name);
        stop = true;
        cv.notify_all();
        return;
      }
      EpisodeRow row;
      row.nav_case = CaseLetter(job.nav_case);
      row.speed = job.speed;
      row.link_diameter = job.ld;
      row.episode = job.episode;
      row.success = r->success;
      row.collided = r->collided;
      row.timed_out = r->timed_out;
      row.time_s = r->time_s;
      row.time_limit_s = r->time_limit_s;
      row.path_length_m = r->path_length_m;
      row.progress_m = r->progress_m;
      row.final_distance_m = r->final_distance_m;
      row.forecasts = r->forecasts;
      row.world = w.name;
      row.reversed = dir == 1;
      row.seed = seed;
      row.wall_s = wall;
      row.driven_m = r->driven_m;
      if (!r->success && gallery_used++ < config.gallery_max) {
        char name[128];
        std::snprintf(name, sizeof(name), "%c_%gmps_ld%d_ep%03d.png", row.nav_case, row.speed,
                      row.link_diameter, row.episode);
        const std::string caption = std::string("case ") + row.nav_case + "  " + speed_key(row.speed) +
                                    " m/s  " + w.name + (dir ? " (reversed)" : "") + "  " +
                                    (r->collided ? "collision" : "time-out") + " at " + speed_key(r->time_s) +
                                    " s";
        Status drawn =
            DrawFailure(w, w.path[dir], *r, (fs::path(config.out_dir) / "gallery" / name).string(), caption);
        (void)drawn;  // a picture that cannot be drawn does not invalidate the episode
      }
      std::lock_guard<std::mutex> lock(mu);
      csv << EpisodeCsvLine(row) << "\n";
      csv.flush();
      rows.push_back(row);
      ++finished;
      cv.notify_all();
    }
  };

  std::thread progress;
  if (config.progress) {
    progress = std::thread([&] {
      std::unique_lock<std::mutex> lock(mu);
      const int total = static_cast<int>(jobs.size());
      while (true) {
        const int n = finished;
        const double el = std::chrono::duration<double>(Clock::now() - t_start).count();
        const double rate = el > 0 ? n / el : 0.0;
        const double eta = n > 0 ? (total - n) / rate : NAN;
        const int width = 30;
        const int fill = total > 0 ? n * width / total : width;
        std::fprintf(stderr, "\r[%s%s] %d/%d episodes  %.2f ep/s  elapsed %s  ETA %s   ",
                     std::string(fill, '#').c_str(), std::string(width - fill, '.').c_str(), n, total, rate,
                     FormatDuration(el).c_str(), FormatDuration(eta).c_str());
        std::fflush(stderr);
        if (n >= total || stop || Interrupted(config)) break;
        cv.wait_for(lock, std::chrono::milliseconds(500));
      }
      std::fprintf(stderr, "\n");
    });
  }
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (auto& th : pool) th.join();
  {
    std::lock_guard<std::mutex> lock(mu);
    if (!first_error.ok()) stop = true;
    cv.notify_all();
  }
  if (progress.joinable()) progress.join();
  if (!first_error.ok()) return first_error;
  const double wall = std::chrono::duration<double>(Clock::now() - t_start).count();
  return WriteReport(config, rows, wall);
}

}  // namespace pace::nav
