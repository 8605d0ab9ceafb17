#include "analysis/frontier.h"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <map>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace ems::analysis {

namespace {

std::string FamilyOf(const RunAnalysis& run) {
  static const std::map<std::string, std::string> families = {{"always-fast", "S1 only"},   {"always-slow", "S2 only"},
                                                              {"every-k", "fixed every-k"}, {"random", "random"},
                                                              {"dqn", "EMS-DQN"},           {"iql", "EMS-IQL"}};
  const auto found = families.find(run.switcher);
  return found != families.end() ? found->second : "other";
}

// Fixed schedules: every-k, and its ends S1 only (k = infinity) and S2 only (k = 1).
bool IsFixed(const FrontierPoint& p) {
  return p.family == "fixed every-k" || p.family == "S1 only" || p.family == "S2 only";
}

// The fixed runs' success at `share`, linear between the nearest fixed runs either side.
std::optional<double> FixedFrontierAt(const std::vector<FrontierPoint>& points, double share) {
  std::vector<std::pair<double, double>> fixed;
  for (const FrontierPoint& p : points) {
    if (IsFixed(p)) fixed.emplace_back(p.slow_share, p.success_rate);
  }
  std::sort(fixed.begin(), fixed.end());
  for (size_t i = 0; i + 1 < fixed.size(); ++i) {
    const auto [x0, y0] = fixed[i];
    const auto [x1, y1] = fixed[i + 1];
    if (share < x0 || share > x1) continue;
    return x1 > x0 ? y0 + (y1 - y0) * (share - x0) / (x1 - x0) : std::max(y0, y1);
  }
  return std::nullopt;
}

cv::Scalar ColourOf(const std::string& family) {  // BGR
  static const std::map<std::string, cv::Scalar> colours = {
      {"S1 only", {60, 160, 60}},  {"S2 only", {40, 40, 200}},  {"fixed every-k", {60, 60, 60}},
      {"random", {160, 160, 160}}, {"EMS-DQN", {200, 110, 30}}, {"EMS-IQL", {160, 60, 160}}};
  const auto found = colours.find(family);
  return found != colours.end() ? found->second : cv::Scalar(30, 140, 220);
}

}  // namespace

std::vector<FrontierPoint> Frontier(const std::vector<RunAnalysis>& runs) {
  std::vector<FrontierPoint> points;
  for (const RunAnalysis& run : runs) {
    FrontierPoint p;
    p.label = run.label;
    p.family = FamilyOf(run);
    p.parameter = run.switcher_parameter;
    p.trials = run.overall.trials;
    p.successes = run.overall.successes;
    p.success_rate = run.overall.success_rate;
    p.wilson95 = run.overall.wilson95;
    p.n_slow = run.overall.n_slow;
    p.n_fast = run.overall.n_fast;
    const long long actions = p.n_slow + p.n_fast;
    p.slow_share = actions > 0 ? static_cast<double>(p.n_slow) / static_cast<double>(actions) : 0.0;
    p.rho_sw = run.overall.rho_sw;
    points.push_back(p);
  }
  for (FrontierPoint& p : points) {
    if (!IsFixed(p)) p.fixed_frontier_success = FixedFrontierAt(points, p.slow_share);
  }
  return points;
}

nlohmann::json ToJson(const std::vector<FrontierPoint>& points) {
  nlohmann::json out = nlohmann::json::array();
  for (const FrontierPoint& p : points) {
    nlohmann::json j = {{"label", p.label},
                        {"family", p.family},
                        {"parameter", p.parameter},
                        {"trials", p.trials},
                        {"successes", p.successes},
                        {"success_rate", p.success_rate},
                        {"wilson95", {p.wilson95.low, p.wilson95.high}},
                        {"n_slow", p.n_slow},
                        {"n_fast", p.n_fast},
                        {"slow_share", p.slow_share},
                        {"rho_sw", p.rho_sw ? nlohmann::json(*p.rho_sw) : nlohmann::json(nullptr)},
                        {"fixed_frontier_success", p.fixed_frontier_success ? nlohmann::json(*p.fixed_frontier_success)
                                                                            : nlohmann::json(nullptr)}};
    out.push_back(j);
  }
  return out;
}

namespace {

// Lowest success-rate gridline: 5 % steps under the lowest interval, so a frontier of
// competent systems (all near 90 %) is not squeezed into the top of a 0-100 % axis.
double AxisFloor(const std::vector<FrontierPoint>& points) {
  double lowest = 1.0;
  for (const FrontierPoint& p : points) lowest = std::min(lowest, p.wilson95.low);
  return std::clamp(std::floor((lowest - 0.02) * 20.0) / 20.0, 0.0, 0.9);
}

}  // namespace

void WriteFrontierPng(const std::vector<FrontierPoint>& points, const std::string& path) {
  const int width = 1000, height = 600, left = 80, right = 330, top = 40, bottom = 70;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const double floor_rate = AxisFloor(points);
  const auto x_of = [&](double share) { return left + static_cast<int>(share * (width - left - right)); };
  const auto y_of = [&](double rate) {
    return height - bottom - static_cast<int>((rate - floor_rate) / (1.0 - floor_rate) * (height - top - bottom));
  };
  const cv::Scalar axis(0, 0, 0), grid(225, 225, 225);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  char text[128];
  for (int i = 0; i <= 10; ++i) {
    const double v = i / 10.0;
    cv::line(image, {x_of(v), y_of(floor_rate)}, {x_of(v), y_of(1)}, grid, 1);
    std::snprintf(text, sizeof(text), "%.1f", v);
    cv::putText(image, text, {x_of(v) - 10, y_of(floor_rate) + 20}, font, 0.45, axis, 1, cv::LINE_AA);
  }
  const double step = 1.0 - floor_rate <= 0.3 ? 0.05 : 0.1;
  for (double v = floor_rate; v <= 1.0 + 1e-9; v += step) {
    cv::line(image, {x_of(0), y_of(v)}, {x_of(1), y_of(v)}, grid, 1);
    std::snprintf(text, sizeof(text), "%d %%", static_cast<int>(std::lround(v * 100)));
    cv::putText(image, text, {left - 50, y_of(v) + 5}, font, 0.45, axis, 1, cv::LINE_AA);
  }
  cv::rectangle(image, {x_of(0), y_of(1)}, {x_of(1), y_of(floor_rate)}, axis, 1);
  cv::putText(image, "slow share of executed actions  N_slow / (N_slow + N_fast)", {left + 60, height - 25}, font, 0.5,
              axis, 1, cv::LINE_AA);
  cv::putText(image, "success rate (Wilson 95 %)", {10, 25}, font, 0.5, axis, 1, cv::LINE_AA);
  // The fixed schedules, joined in order of their share.
  std::vector<const FrontierPoint*> fixed;
  for (const FrontierPoint& p : points) {
    if (IsFixed(p)) fixed.push_back(&p);
  }
  std::sort(fixed.begin(), fixed.end(), [](const auto* a, const auto* b) { return a->slow_share < b->slow_share; });
  for (size_t i = 0; i + 1 < fixed.size(); ++i) {
    cv::line(image, {x_of(fixed[i]->slow_share), y_of(fixed[i]->success_rate)},
             {x_of(fixed[i + 1]->slow_share), y_of(fixed[i + 1]->success_rate)}, ColourOf("fixed every-k"), 1,
             cv::LINE_AA);
  }
  // Each point is numbered beside its marker; the key on the right names it, with its
  // rho_sw and S.R. (labels written beside close points would overlap).
  int legend_y = top + 10;
  std::map<std::string, bool> in_legend;
  for (const FrontierPoint& p : points) {
    if (in_legend[p.family]) continue;
    in_legend[p.family] = true;
    cv::circle(image, {width - right + 25, legend_y - 4}, 5, ColourOf(p.family), cv::FILLED, cv::LINE_AA);
    cv::putText(image, p.family, {width - right + 37, legend_y}, font, 0.5, ColourOf(p.family), 1, cv::LINE_AA);
    legend_y += 20;
  }
  legend_y += 12;
  for (size_t i = 0; i < points.size(); ++i) {
    const FrontierPoint& p = points[i];
    const cv::Scalar colour = ColourOf(p.family);
    const int x = x_of(p.slow_share), y = y_of(p.success_rate);
    cv::line(image, {x, y_of(p.wilson95.low)}, {x, y_of(p.wilson95.high)}, colour, 1, cv::LINE_AA);
    cv::line(image, {x - 4, y_of(p.wilson95.low)}, {x + 4, y_of(p.wilson95.low)}, colour, 1);
    cv::line(image, {x - 4, y_of(p.wilson95.high)}, {x + 4, y_of(p.wilson95.high)}, colour, 1);
    cv::circle(image, {x, y}, 5, colour, cv::FILLED, cv::LINE_AA);
    const std::string number = std::to_string(i + 1);
    const int text_x = x + 7 + 14 > x_of(1) ? x - 7 - 14 : x + 7;  // inside the plot
    cv::putText(image, number, {text_x, y - 7}, font, 0.4, colour, 1, cv::LINE_AA);
    const std::string rho = p.rho_sw ? [&] {
      char value[16];
      std::snprintf(value, sizeof(value), "%.3f", *p.rho_sw);
      return std::string(value);
    }() : std::string("inf");
    std::snprintf(text, sizeof(text), "%zu %s  %.1f %% at %s", i + 1, p.label.c_str(), 100 * p.success_rate,
                  rho.c_str());
    cv::putText(image, text, {width - right + 15, legend_y}, font, 0.38, colour, 1, cv::LINE_AA);
    legend_y += 16;
  }
  cv::putText(image, "n label  S.R. at rho_sw", {width - right + 15, legend_y + 8}, font, 0.4, axis, 1, cv::LINE_AA);
  if (!cv::imwrite(path, image)) throw std::runtime_error("cannot write " + path);
}

}  // namespace ems::analysis
