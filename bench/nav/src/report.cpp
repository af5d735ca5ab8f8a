// results.md, success.png and the gallery overlay.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "internal/eval_internal.h"
#include "pace/nav/evaluation.h"

namespace pace::nav {
namespace internal {

std::optional<double> PaperSuccess(char nav_case, int link_diameter, double speed) {
  // Rows a..e; columns LD4 2, LD4 3, LD5 2, LD5 3, LD6 2, LD6 3, LD7 2, LD7 3.
  static const double kTable[5][8] = {
      {0.92, 0.84, 0.96, 0.86, 0.84, 0.52, 0.80, 0.42},
      {0.96, 0.94, 1.00, 1.00, 0.92, 0.90, 0.88, 0.88},
      {0.96, 0.96, 1.00, 1.00, 0.86, 0.90, 0.82, 0.74},
      {0.94, 0.94, 1.00, 0.90, 0.96, 0.90, 0.92, 0.82},
      {0.92, 0.94, 0.98, 1.00, 0.84, 0.90, 0.82, 0.78},
  };
  const int row = nav_case - 'a';
  const int s = std::fabs(speed - 2.0) < 1e-9 ? 0 : (std::fabs(speed - 3.0) < 1e-9 ? 1 : -1);
  if (row < 0 || row > 4 || link_diameter < 4 || link_diameter > 7 || s < 0) return std::nullopt;
  return kTable[row][(link_diameter - 4) * 2 + s];
}

Status OverlayTrajectory(const std::string& png, const sim::World& world, const sim::RenderOptions& options,
                         const std::vector<Pose2D>& trajectory, const std::string& caption) {
  cv::Mat img = cv::imread(png, cv::IMREAD_COLOR);
  if (img.empty()) return InternalError(png + ": cannot read back");
  const Eigen::Vector2d lo = world.min_corner() - Eigen::Vector2d::Constant(options.margin_m);
  const Eigen::Vector2d hi = world.max_corner() + Eigen::Vector2d::Constant(options.margin_m);
  const double ppm = options.pixels_per_meter;
  auto px = [&](const Pose2D& p) {
    return cv::Point(static_cast<int>(std::lround((p.x - lo.x()) * ppm)),
                     static_cast<int>(std::lround((hi.y() - p.y) * ppm)));
  };
  for (size_t i = 1; i < trajectory.size(); ++i) {
    cv::line(img, px(trajectory[i - 1]), px(trajectory[i]), cv::Scalar(0, 0, 0), 2, cv::LINE_AA);
  }
  if (!trajectory.empty()) cv::circle(img, px(trajectory.back()), 5, cv::Scalar(0, 0, 220), cv::FILLED, cv::LINE_AA);
  cv::putText(img, caption, cv::Point(8, 22), cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  if (!cv::imwrite(png, img)) return InternalError(png + ": cannot write");
  return Status::Ok();
}

}  // namespace internal

namespace {

struct Cell {
  int n = 0, success = 0, collided = 0, timed_out = 0;
  double time_sum = 0.0;  // over successes
  double rate() const { return n ? static_cast<double>(success) / n : NAN; }
};

std::string Fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof(b), f, v);
  return b;
}

Status WritePlot(const std::string& file, const std::map<std::tuple<char, double, int>, Cell>& cells,
                 const std::vector<char>& cases, const std::vector<double>& speeds, const std::vector<int>& lds) {
  const int pw = 420, ph = 320, ml = 50, mr = 10, mt = 30, mb = 40;
  cv::Mat img(ph, pw * static_cast<int>(speeds.size()), CV_8UC3, cv::Scalar(255, 255, 255));
  static const cv::Scalar kColours[5] = {cv::Scalar(40, 40, 200), cv::Scalar(200, 120, 30), cv::Scalar(40, 160, 40),
                                         cv::Scalar(160, 40, 160), cv::Scalar(20, 20, 20)};
  const int lo = *std::min_element(lds.begin(), lds.end()), hi = *std::max_element(lds.begin(), lds.end());
  for (size_t si = 0; si < speeds.size(); ++si) {
    const int ox = static_cast<int>(si) * pw;
    auto X = [&](double ld) {
      return ox + ml + static_cast<int>((hi == lo ? 0.5 : (ld - lo) / (hi - lo)) * (pw - ml - mr - 20)) + 10;
    };
    auto Y = [&](double s) { return mt + static_cast<int>((1.0 - s) * (ph - mt - mb)); };
    cv::rectangle(img, cv::Point(ox + ml, mt), cv::Point(ox + pw - mr, ph - mb), cv::Scalar(0, 0, 0), 1);
    for (int k = 0; k <= 5; ++k) {
      const double s = k / 5.0;
      cv::line(img, cv::Point(ox + ml, Y(s)), cv::Point(ox + pw - mr, Y(s)), cv::Scalar(225, 225, 225), 1);
      cv::putText(img, Fmt("%.1f", s), cv::Point(ox + 14, Y(s) + 4), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                  cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
    for (int ld : lds) {
      cv::putText(img, std::to_string(ld), cv::Point(X(ld) - 4, ph - mb + 16), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                  cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
    cv::putText(img, "link diameter", cv::Point(ox + pw / 2 - 40, ph - 8), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    cv::putText(img, "success, max speed " + Fmt("%g", speeds[si]) + " m/s (x: paper)", cv::Point(ox + ml, 20),
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    for (size_t ci = 0; ci < cases.size(); ++ci) {
      const cv::Scalar col = kColours[(cases[ci] - 'a') % 5];
      std::optional<cv::Point> prev;
      for (int ld : lds) {
        auto it = cells.find({cases[ci], speeds[si], ld});
        if (it != cells.end() && it->second.n > 0) {
          const cv::Point p(X(ld), Y(it->second.rate()));
          if (prev) cv::line(img, *prev, p, col, 2, cv::LINE_AA);
          cv::circle(img, p, 4, col, cv::FILLED, cv::LINE_AA);
          prev = p;
        }
        if (auto paper = internal::PaperSuccess(cases[ci], ld, speeds[si])) {
          const cv::Point q(X(ld), Y(*paper));
          cv::drawMarker(img, q, col, cv::MARKER_TILTED_CROSS, 8, 1, cv::LINE_AA);
        }
      }
      cv::putText(img, std::string("(") + cases[ci] + ")", cv::Point(ox + ml + 8 + static_cast<int>(ci) * 40, ph - mb - 8),
                  cv::FONT_HERSHEY_SIMPLEX, 0.5, col, 2, cv::LINE_AA);
    }
  }
  if (!cv::imwrite(file, img)) return InternalError(file + ": cannot write");
  return Status::Ok();
}

}  // namespace

Status WriteReport(const EvalConfig& config, const std::vector<EpisodeRow>& rows, double wall_s) {
  std::map<std::tuple<char, double, int>, Cell> cells;
  std::set<char> case_set;
  std::set<double> speed_set;
  std::set<int> ld_set;
  double episode_wall = 0.0;
  for (const EpisodeRow& r : rows) {
    Cell& c = cells[{r.nav_case, r.speed, r.link_diameter}];
    ++c.n;
    c.success += r.success;
    c.collided += r.collided;
    c.timed_out += r.timed_out;
    if (r.success) c.time_sum += r.time_s;
    case_set.insert(r.nav_case);
    speed_set.insert(r.speed);
    ld_set.insert(r.link_diameter);
    episode_wall += r.wall_s;
  }
  const std::vector<char> cases(case_set.begin(), case_set.end());
  const std::vector<double> speeds(speed_set.begin(), speed_set.end());
  const std::vector<int> lds(ld_set.begin(), ld_set.end());
  const EpisodeConfig& e = config.episode;

  std::ostringstream md;
  md << "# Navigation evaluation (pace-eval-nav)\n\n";
  md << "Success rate per case, link diameter (LD) and maximum speed: **ours** / paper (Table I). "
     << "n = episodes per cell. Success = within " << e.goal_tolerance_m << " m of the goal, no contact of the "
     << e.robot_radius_m << " m disc with the true world, within " << e.time_limit_factor
     << " x path length / max speed + " << e.time_limit_margin_s << " s. Level-2 refresh every "
     << e.level2_period_steps << " control period(s) of " << e.control_period_s << " s.\n\n";
  md << "Worlds: "
     << (!config.world_file.empty() ? "external " + config.world_file
         : config.data_dir.empty() ? "freshly generated (world seed " + std::to_string(config.world_seed) + ")"
                                   : "test split of the dataset")
     << ". Forecaster: " << (config.forecaster_name.empty() ? "none" : config.forecaster_name) << ".\n\n";

  md << "| case | L1 | L2 map | L2 subgoal |";
  for (int ld : lds) for (double s : speeds) md << " LD" << ld << " " << Fmt("%g", s) << " m/s |";
  md << "\n|---|---|---|---|";
  for (size_t i = 0; i < lds.size() * speeds.size(); ++i) md << "---|";
  md << "\n";
  static const char* kMap[5] = {"-", "GT", "Pred", "GT", "Pred"};
  static const char* kGoal[5] = {"-", "GT", "GT", "Pred", "Pred"};
  for (char c : cases) {
    const int k = std::clamp(c - 'a', 0, 4);
    md << "| (" << c << ") | GT | " << kMap[k] << " | " << kGoal[k] << " |";
    for (int ld : lds) {
      for (double s : speeds) {
        auto it = cells.find({c, s, ld});
        md << " ";
        if (it == cells.end()) md << "-";
        else md << "**" << Fmt("%.2f", it->second.rate()) << "**";
        if (auto p = internal::PaperSuccess(c, ld, s)) md << " / " << Fmt("%.2f", *p);
        if (it != cells.end()) md << " (n " << it->second.n << ")";
        md << " |";
      }
    }
    md << "\n";
  }

  // Means over link diameters per case and speed, and the relative gain of each case over (a).
  md << "\n## Mean success over the link diameters shown\n\n| case |";
  for (double s : speeds) md << " " << Fmt("%g", s) << " m/s ours | paper | gain over (a) ours | paper |";
  md << "\n|---|";
  for (size_t i = 0; i < speeds.size(); ++i) md << "---|---|---|---|";
  md << "\n";
  auto mean_of = [&](char c, double s, bool paper) -> std::optional<double> {
    double sum = 0;
    int n = 0;
    for (int ld : lds) {
      if (paper) {
        auto p = internal::PaperSuccess(c, ld, s);
        if (!p) return std::nullopt;
        sum += *p;
        ++n;
      } else {
        auto it = cells.find({c, s, ld});
        if (it == cells.end() || it->second.n == 0) return std::nullopt;
        sum += it->second.rate();
        ++n;
      }
    }
    if (n == 0) return std::nullopt;
    return sum / n;
  };
  auto opt = [](std::optional<double> v, const char* f) { return v ? Fmt(f, *v) : std::string("-"); };
  for (char c : cases) {
    md << "| (" << c << ") |";
    for (double s : speeds) {
      const auto ours = mean_of(c, s, false), paper = mean_of(c, s, true);
      const auto a_ours = mean_of('a', s, false), a_paper = mean_of('a', s, true);
      std::optional<double> g_ours, g_paper;
      if (ours && a_ours && *a_ours > 0) g_ours = (*ours / *a_ours - 1.0) * 100.0;
      if (paper && a_paper && *a_paper > 0) g_paper = (*paper / *a_paper - 1.0) * 100.0;
      md << " " << opt(ours, "%.3f") << " | " << opt(paper, "%.3f") << " | " << opt(g_ours, "%+.0f%%") << " | "
         << opt(g_paper, "%+.0f%%") << " |";
    }
    md << "\n";
  }

  md << "\n## Outcomes per cell\n\ncollisions / time-outs / mean time to goal of the successful episodes (s)\n\n";
  md << "| case | speed | LD | n | success | collided | timed out | mean time to goal s |\n"
        "|---|---|---|---|---|---|---|---|\n";
  for (char c : cases)
    for (double s : speeds)
      for (int ld : lds) {
        auto it = cells.find({c, s, ld});
        if (it == cells.end()) continue;
        const Cell& x = it->second;
        md << "| (" << c << ") | " << Fmt("%g", s) << " | " << ld << " | " << x.n << " | " << x.success << " | "
           << x.collided << " | " << x.timed_out << " | "
           << (x.success ? Fmt("%.1f", x.time_sum / x.success) : std::string("-")) << " |\n";
      }
  md << "\nEpisodes: " << rows.size() << "; wall time of the last invocation " << Fmt("%.0f", wall_s)
     << " s; summed episode wall time " << Fmt("%.0f", episode_wall) << " s";
  if (episode_wall > 0) md << " (" << Fmt("%.3f", rows.size() / episode_wall) << " episodes per worker-second)";
  md << ".\n\nPlot: success.png (dots ours, crosses the paper). Failed episodes: gallery/.\n";

  const std::string path = (std::filesystem::path(config.out_dir) / "results.md").string();
  std::ofstream out(path);
  out << md.str();
  if (!out) return InternalError(path + ": cannot write");
  if (cases.empty()) return Status::Ok();
  return WritePlot((std::filesystem::path(config.out_dir) / "success.png").string(), cells, cases, speeds, lds);
}

}  // namespace pace::nav
