// icewatch pitch-sensitivity: the study's figure of monocular range against depression, and the
// range change per 0.1 deg, as CSV and a plotted PNG (OpenCV drawing, log range axis).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "measure/mono_ranging.h"
#include "measure/ptz_pose.h"
#include "tools/common/args.h"
#include "tools/icewatch/commands.h"

namespace icewatch::cli {
namespace {

using tools::UsageError;

constexpr const char* kHelp =
    R"(usage: icewatch pitch-sensitivity --height H [--from 0.5] [--to 30] [--step 0.1]
                                 [--delta-deg 0.1] [--csv F] [--png F]

Monocular ground distance Y = H / tan(alpha) of the principal ray against the depression alpha
(degrees), and how much Y changes for a pointing error of --delta-deg (dY = Y(alpha) -
Y(alpha + delta)): the study's sensitivity figure. --csv writes depression_deg,
ground_distance_m, dY_m; --png draws both curves on a log axis. JSON summary on stdout.
)";

struct Row {
  double alpha_deg;
  double y_m;
  double dy_m;
};

double RangeAt(double height, double alpha_deg) {
  measure::SeedRangingInput in;
  in.height_m = height;
  in.depression_rad = measure::DegToRad(alpha_deg);
  const measure::MonoRange r = measure::SeedMonoRange(in);
  return r.ok ? r.ground_distance_m : NAN;
}

std::string Fmt(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

void DrawPlot(const std::vector<Row>& rows, double height, double delta_deg,
              const std::string& path) {
  const int w = 1100, h = 700, left = 95, right = 30, top = 60, bottom = 80;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  const double x0 = rows.front().alpha_deg, x1 = rows.back().alpha_deg;
  double vmin = 1e300, vmax = 0;
  for (const auto& r : rows) {
    for (double v : {r.y_m, r.dy_m}) {
      if (v > 0 && std::isfinite(v)) {
        vmin = std::min(vmin, v);
        vmax = std::max(vmax, v);
      }
    }
  }
  const double l0 = std::floor(std::log10(vmin)), l1 = std::ceil(std::log10(vmax));
  auto px = [&](double x) { return left + (x - x0) / (x1 - x0) * (w - left - right); };
  auto py = [&](double v) { return top + (l1 - std::log10(v)) / (l1 - l0) * (h - top - bottom); };
  const cv::Scalar grid(225, 225, 225), axis(0, 0, 0), text(30, 30, 30);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  // Decades and their minor lines.
  for (double l = l0; l <= l1; l += 1.0) {
    for (int m = 1; m <= 9; ++m) {
      const double v = m * std::pow(10.0, l);
      if (v > std::pow(10.0, l1) * 1.0001) break;
      const int y = static_cast<int>(std::lround(py(v)));
      cv::line(img, {left, y}, {w - right, y}, m == 1 ? cv::Scalar(190, 190, 190) : grid, 1);
      if (m == 1) {
        const std::string label = l >= 0 ? Fmt(v, 0) : Fmt(v, static_cast<int>(-l));
        cv::putText(img, label, {left - 12 - 11 * static_cast<int>(label.size()), y + 5}, font, 0.5,
                    text, 1, cv::LINE_AA);
      }
    }
  }
  // X ticks: a step that gives ~10 ticks.
  const double span = x1 - x0;
  double tick = std::pow(10.0, std::floor(std::log10(span / 10.0)));
  if (span / tick > 25)
    tick *= 5;
  else if (span / tick > 12)
    tick *= 2;
  for (double x = std::ceil(x0 / tick) * tick; x <= x1 + 1e-9; x += tick) {
    const int xx = static_cast<int>(std::lround(px(x)));
    cv::line(img, {xx, top}, {xx, h - bottom}, grid, 1);
    cv::line(img, {xx, h - bottom}, {xx, h - bottom + 6}, axis, 1);
    const std::string label = Fmt(x, tick < 1 ? 1 : 0);
    cv::putText(img, label, {xx - 5 * static_cast<int>(label.size()), h - bottom + 24}, font, 0.5,
                text, 1, cv::LINE_AA);
  }
  cv::rectangle(img, {left, top}, {w - right, h - bottom}, axis, 1);
  auto curve = [&](auto value, const cv::Scalar& colour) {
    std::vector<cv::Point> pts;
    for (const auto& r : rows) {
      const double v = value(r);
      if (!(v > 0) || !std::isfinite(v)) continue;
      pts.emplace_back(static_cast<int>(std::lround(px(r.alpha_deg))),
                       static_cast<int>(std::lround(py(v))));
    }
    cv::polylines(img, pts, false, colour, 2, cv::LINE_AA);
  };
  const cv::Scalar blue(180, 90, 20), red(40, 40, 210);
  curve([](const Row& r) { return r.y_m; }, blue);
  curve([](const Row& r) { return r.dy_m; }, red);
  cv::putText(img, "Monocular range vs depression, camera height H = " + Fmt(height, 2) + " m",
              {left, 35}, font, 0.7, axis, 2, cv::LINE_AA);
  cv::putText(img, "optical-axis depression alpha (deg)", {w / 2 - 150, h - 25}, font, 0.6, axis, 1,
              cv::LINE_AA);
  cv::Mat ylab(30, 260, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(ylab, "metres (log scale)", {10, 21}, font, 0.6, axis, 1, cv::LINE_AA);
  cv::rotate(ylab, ylab, cv::ROTATE_90_COUNTERCLOCKWISE);
  ylab.copyTo(img(cv::Rect(8, (h - 260) / 2, 30, 260)));
  // Legend.
  const int lx = w - right - 330, ly = top + 20;
  cv::rectangle(img, {lx - 10, ly - 15}, {w - right - 10, ly + 40}, cv::Scalar(255, 255, 255),
                cv::FILLED);
  cv::rectangle(img, {lx - 10, ly - 15}, {w - right - 10, ly + 40}, cv::Scalar(150, 150, 150), 1);
  cv::line(img, {lx, ly}, {lx + 30, ly}, blue, 2, cv::LINE_AA);
  cv::putText(img, "ground distance Y = H / tan(alpha)", {lx + 38, ly + 5}, font, 0.45, text, 1,
              cv::LINE_AA);
  cv::line(img, {lx, ly + 24}, {lx + 30, ly + 24}, red, 2, cv::LINE_AA);
  cv::putText(img, "dY for a " + Fmt(delta_deg, 2) + " deg pointing error", {lx + 38, ly + 29},
              font, 0.45, text, 1, cv::LINE_AA);
  if (!cv::imwrite(path, img)) throw std::runtime_error("--png: cannot write '" + path + "'");
}

}  // namespace

int RunPitchSensitivity(const Argv& args) {
  const tools::Args a(args, {});
  if (a.HelpRequested()) {
    std::printf("%s", kHelp);
    return 0;
  }
  a.RejectUnknown({"height", "from", "to", "step", "delta-deg", "csv", "png"});
  if (!a.positional().empty()) throw UsageError("unexpected argument '" + a.positional()[0] + "'");
  const double height = a.Num("height");
  if (!(height > 0)) throw UsageError("--height: must be > 0, got " + a.Str("height"));
  const double from = a.Num("from", 0.5), to = a.Num("to", 30.0), step = a.Num("step", 0.1);
  const double delta = a.Num("delta-deg", 0.1);
  if (!(from > 0 && from < 90)) throw UsageError("--from: must be in (0, 90) degrees");
  if (!(to > from && to < 90)) throw UsageError("--to: must be in (--from, 90) degrees");
  if (!(step > 0)) throw UsageError("--step: must be > 0, got " + a.Str("step", ""));
  if (!(delta > 0 && delta < 10)) throw UsageError("--delta-deg: must be in (0, 10) degrees");
  const double count = std::floor((to - from) / step + 1e-9) + 1;
  if (count < 2 || count > 1e6) {
    throw UsageError("--step: gives " + Fmt(count, 0) + " rows; need 2 .. 1e6");
  }
  std::vector<Row> rows;
  for (long i = 0; i < static_cast<long>(count); ++i) {
    const double alpha = from + i * step;
    const double y = RangeAt(height, alpha);
    rows.push_back({alpha, y, y - RangeAt(height, alpha + delta)});
  }
  nlohmann::json out = {{"height_m", height}, {"rows", rows.size()}, {"delta_deg", delta}};
  if (auto csv = a.OptStr("csv")) {
    std::ofstream f(*csv);
    if (!f) throw UsageError("--csv: cannot write '" + *csv + "'");
    f << "depression_deg,ground_distance_m,dY_m\n";
    for (const auto& r : rows) {
      f << Fmt(r.alpha_deg, 6) << "," << Fmt(r.y_m, 4) << "," << Fmt(r.dy_m, 4) << "\n";
    }
    if (!f) throw std::runtime_error("--csv: write failed for '" + *csv + "'");
    out["csv"] = *csv;
  }
  if (auto png = a.OptStr("png")) {
    DrawPlot(rows, height, delta, *png);
    out["png"] = *png;
  }
  nlohmann::json samples = nlohmann::json::array();
  for (double alpha : {1.0, 2.0, 5.0, 10.0, 20.0, 30.0}) {
    if (alpha < from || alpha > to) continue;
    const double y = RangeAt(height, alpha);
    samples.push_back({{"depression_deg", alpha},
                       {"ground_distance_m", std::round(y * 1e4) / 1e4},
                       {"dY_m", std::round((y - RangeAt(height, alpha + delta)) * 1e4) / 1e4}});
  }
  out["samples"] = samples;
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}

}  // namespace icewatch::cli
