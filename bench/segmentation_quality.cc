// Segmentation quality on simulated frames against the renderer's truth mask (issue 5).
// For every ice epoch of a scenario, both cameras look at several points of the reservoir at two
// zooms; the ROI is the truth reservoir surface (mask 2 or 3), a stand-in for the projected
// shoreline. Prints per-condition ice IoU, edge distance (median / p95, px) and CPU time.
// With --appearance-seeds (issue 18), the scenario is run again once per seed with every ice
// epoch's appearance replaced by sim::RandomAppearance(seed, epoch surface), and ice IoU is
// reported per appearance class (sim::AppearanceClass) and per part of the class (ice look, sky,
// water tint, atmosphere): median and minimum over all frames of all seeds, with frame counts.
// usage: segmentation_quality [scenario.json] [--json OUT] [--dump DIR] [--no-refine]
//                             [--appearance-seeds LIST]   LIST: "1-20", "3,5,8" or "1-5,9"
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "bench/thread_cpu.h"
#include "measure/ice_edge.h"
#include "measure/mask_edge_refine.h"
#include "measure/registration.h"
#include "measure/segmentation.h"
#include "sim/appearance_random.h"
#include "sim/renderer.h"
#include "sim/scenario.h"

namespace {

using icewatch::sim::Clock;
namespace measure = icewatch::measure;
namespace sim = icewatch::sim;

using icewatch::bench::ThreadCpuMs;

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5));
  return v[i];
}

std::string Condition(const sim::IceEpoch& e) {
  static const char* kSurf[] = {"clear", "grey", "snow"};
  std::string s = kSurf[static_cast<int>(e.surface)];
  const auto& a = e.appearance;
  if (a.fog_visibility_m < 2000) s += " fog" + std::to_string(static_cast<int>(a.fog_visibility_m));
  if (a.glare) s += " glare";
  if (a.sun_elevation_deg < 12) s += " low-sun";
  return s;
}

// Ground targets: the reservoir's vertex centroid and points two thirds of the way to every
// other shoreline vertex.
std::vector<Eigen::Vector2d> Targets(const sim::Scenario& s) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& p : s.reservoir) c += p;
  c /= static_cast<double>(s.reservoir.size());
  std::vector<Eigen::Vector2d> t{c};
  for (size_t i = 0; i < s.reservoir.size(); i += 3) t.push_back(c + 0.66 * (s.reservoir[i] - c));
  return t;
}


// One evaluated frame.
struct FrameResult {
  std::string condition;
  double iou = 0.0;
  std::vector<double> edge_px;
  double segment_ms = 0.0;
  double bias_px = NAN;
  nlohmann::json json;
};

// Renders every ice epoch of the scenario from both cameras at every target and two zooms,
// segments each frame and hands the scores to sink. label: prefixed to the condition and dump
// names ("" for the scenario as written, "s7 " for appearance seed 7).
template <typename Sink>
void EvaluateEpochs(const sim::Scenario& scenario, const sim::Renderer& renderer,
                    const std::vector<Eigen::Vector2d>& targets, bool refine,
                    const measure::MaskEdgeRefineOptions& refine_options,
                    const std::string& dump_dir, const std::string& label, Sink&& sink) {
  for (size_t ei = 0; ei < scenario.ice.size(); ++ei) {
    const sim::IceEpoch& epoch = scenario.ice[ei];
    const std::string cond = label + std::to_string(ei) + " " + Condition(epoch);
    const Clock::time_point t = epoch.from + std::chrono::hours(12);
    for (const auto& cam : scenario.cameras) {
      for (size_t ti = 0; ti < targets.size(); ++ti) {
        for (double zoom : {0.0, 0.25}) {
          const Eigen::Vector2d d = targets[ti] - cam.enu.head<2>();
          sim::TruePointing p;
          p.azimuth_deg = std::atan2(d.x(), d.y()) * 180.0 / M_PI;
          p.depression_deg =
              std::atan2(cam.enu.z() - scenario.surface_up_m, d.norm()) * 180.0 / M_PI;
          p.zoom = zoom;
          const sim::RenderedFrame f = renderer.Render(cam, p, t);
          cv::Mat1b roi = (f.truth_mask == sim::kMaskWater) | (f.truth_mask == sim::kMaskIce);
          const long roi_px = cv::countNonZero(roi);
          if (roi_px < 0.05 * roi.total()) continue;
          const double c0 = ThreadCpuMs();
          auto seg = measure::SegmentIce(f.image, roi);
          cv::Mat gray;
          cv::cvtColor(f.image, gray, cv::COLOR_BGR2GRAY);
          if (refine) seg.mask = measure::RefineMaskEdge(f.image, seg.mask, refine_options);
          const double c1 = ThreadCpuMs();
          const auto edges = measure::ExtractIceEdge(seg.mask, gray);
          const double c2 = ThreadCpuMs();
          const cv::Mat1b truth = f.truth_mask;
          const double iou =
              measure::LabelIoU(seg.mask, truth, measure::kSegIce, sim::kMaskIce, roi);
          const auto dist =
              measure::EdgeDistancesToMask(edges, truth, sim::kMaskIce, sim::kMaskWater);
          const long truth_ice = cv::countNonZero(truth == sim::kMaskIce);
          // Signed edge offset in pixels (+: the mask's ice reaches past the true edge): net
          // false ice over the length of the true ice/water boundary inside the ROI.
          cv::Mat1b ice_t = truth == sim::kMaskIce, water_t = truth == sim::kMaskWater, grown;
          cv::dilate(water_t, grown, cv::Mat());
          const long boundary_px = cv::countNonZero(ice_t & grown & roi);
          const long false_ice = cv::countNonZero((seg.mask == measure::kSegIce) & water_t);
          const long missed_ice = cv::countNonZero((seg.mask == measure::kSegWater) & ice_t);
          const double bias_px = boundary_px > 50 ? static_cast<double>(false_ice - missed_ice) /
                                                        static_cast<double>(boundary_px)
                                                  : NAN;
          FrameResult r;
          r.condition = cond;
          r.iou = iou;
          r.edge_px = dist;
          r.segment_ms = c1 - c0;
          r.bias_px = bias_px;
          nlohmann::json& j = r.json;
          j["epoch"] = ei;
          j["condition"] = cond;
          j["camera"] = cam.id;
          j["target"] = ti;
          j["zoom"] = zoom;
          j["truth_ice_fraction"] = static_cast<double>(truth_ice) / roi_px;
          const long truth_water = cv::countNonZero(water_t & roi);
          j["false_ice_share_of_water"] =
              truth_water > 0 ? static_cast<double>(false_ice) / truth_water : 0.0;
          j["ice_fraction"] = seg.stats.ice_fraction;
          j["ice_iou"] = iou;
          j["decision"] = seg.stats.decision;
          j["edge_points"] = dist.size();
          j["edge_bias_px"] = std::isfinite(bias_px) ? bias_px : 0.0;
          j["edge_median_px"] = dist.empty() ? -1.0 : Percentile(dist, 0.5);
          j["edge_p95_px"] = dist.empty() ? -1.0 : Percentile(dist, 0.95);
          j["segment_cpu_ms"] = c1 - c0;
          j["edge_cpu_ms"] = c2 - c1;
          sink(r);
          if (!dump_dir.empty()) {
            std::string tag = label;
            std::replace(tag.begin(), tag.end(), ' ', '_');
            const std::string base = dump_dir + "/" + tag + "e" + std::to_string(ei) + "_" +
                                     cam.id + "_t" + std::to_string(ti) + "_z" +
                                     std::to_string(static_cast<int>(zoom * 100));
            cv::Mat small;
            cv::resize(f.image, small, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
            cv::imwrite(base + ".png", small);
            cv::Mat vis(seg.mask.size(), CV_8UC3, cv::Scalar(0, 0, 0));
            vis.setTo(cv::Scalar(255, 128, 0), seg.mask == measure::kSegWater);
            vis.setTo(cv::Scalar(255, 255, 255), seg.mask == measure::kSegIce);
            vis.setTo(cv::Scalar(0, 0, 255),
                      (seg.mask == measure::kSegIce) & (truth != sim::kMaskIce));
            vis.setTo(cv::Scalar(0, 255, 0),
                      (seg.mask == measure::kSegWater) & (truth == sim::kMaskIce));
            cv::resize(vis, small, cv::Size(), 0.5, 0.5, cv::INTER_NEAREST);
            cv::imwrite(base + "_seg.png", small);
            cv::resize(truth, small, cv::Size(), 0.5, 0.5, cv::INTER_NEAREST);
            cv::imwrite(base + "_truth.png", small);
          }
        }
      }
    }
  }
}

// "1-20", "3,5,8", "1-5,9" -> the seeds in order; throws std::invalid_argument naming the bad
// item.
std::vector<unsigned> ParseSeedList(const std::string& list) {
  std::vector<unsigned> seeds;
  std::stringstream in(list);
  std::string item;
  while (std::getline(in, item, ',')) {
    unsigned long a = 0, b = 0;
    char dash = 0;
    std::istringstream is(item);
    if (!(is >> a)) throw std::invalid_argument("--appearance-seeds: bad item '" + item + "'");
    b = a;
    if (is >> dash) {
      if (dash != '-' || !(is >> b)) {
        throw std::invalid_argument("--appearance-seeds: bad item '" + item + "'");
      }
    }
    std::string rest;
    if (is >> rest || b < a || b > 0xffffffffUL || b - a > 100000) {
      throw std::invalid_argument("--appearance-seeds: bad item '" + item + "'");
    }
    for (unsigned long k = a; k <= b; ++k) seeds.push_back(static_cast<unsigned>(k));
  }
  if (seeds.empty()) throw std::invalid_argument("--appearance-seeds: empty list");
  return seeds;
}


// The --appearance-seeds pass: per seed a copy of the scenario whose every ice epoch has the
// appearance sim::RandomAppearance(seed, surface); ice IoU per appearance class and per class
// part (median and minimum over the frames of all seeds). Frame records are appended to frames.
nlohmann::json EvaluateAppearanceSeeds(const sim::Scenario& base,
                                       const std::vector<unsigned>& seeds,
                                       const std::vector<Eigen::Vector2d>& targets, bool refine,
                                       const measure::MaskEdgeRefineOptions& refine_options,
                                       const std::string& dump_dir, nlohmann::json* frames) {
  struct Group {
    std::vector<double> iou, false_ice;
    std::set<unsigned> seeds;
  };
  std::map<std::string, Group> by_class, by_part;
  std::string seed_text;
  for (unsigned seed : seeds) seed_text += (seed_text.empty() ? "" : ",") + std::to_string(seed);
  std::printf("\nappearance seeds: %s (each epoch: RandomAppearance(seed, its surface))\n",
              seed_text.c_str());
  for (unsigned seed : seeds) {
    sim::Scenario sc = base;
    std::vector<std::string> classes;
    for (auto& epoch : sc.ice) {
      epoch.appearance = sim::RandomAppearance(seed, epoch.surface);
      std::string cls = sim::AppearanceClass(epoch.appearance, epoch.surface);
      // An epoch without polygons is open water: its ice look is not seen.
      if (epoch.polygons.empty()) cls = "no ice" + cls.substr(cls.find(','));
      classes.push_back(cls);
    }
    const sim::Renderer renderer(sc, sim::RenderOptions{});
    const std::string label = "s" + std::to_string(seed) + " ";
    std::vector<double> seed_iou;
    EvaluateEpochs(sc, renderer, targets, refine, refine_options, dump_dir, label,
                   [&](const FrameResult& r) {
                     const size_t ei = r.json["epoch"].get<size_t>();
                     const std::string& cls = classes[ei];
                     const double false_ice = r.json["false_ice_share_of_water"].get<double>();
                     by_class[cls].iou.push_back(r.iou);
                     by_class[cls].false_ice.push_back(false_ice);
                     by_class[cls].seeds.insert(seed);
                     std::stringstream parts(cls);
                     std::string part;
                     while (std::getline(parts, part, ',')) {
                       if (!part.empty() && part[0] == ' ') part.erase(0, 1);
                       by_part[part].iou.push_back(r.iou);
                       by_part[part].false_ice.push_back(false_ice);
                       by_part[part].seeds.insert(seed);
                     }
                     seed_iou.push_back(r.iou);
                     nlohmann::json j = r.json;
                     j["appearance_seed"] = seed;
                     j["appearance_class"] = cls;
                     frames->push_back(j);
                   });
    std::printf("  seed %u: %zu frames, ice IoU median %.3f min %.3f; epochs:", seed,
                seed_iou.size(), Percentile(seed_iou, 0.5),
                seed_iou.empty() ? NAN : *std::min_element(seed_iou.begin(), seed_iou.end()));
    for (size_t ei = 0; ei < classes.size(); ++ei) {
      std::printf(" [%zu] %s;", ei, classes[ei].c_str());
    }
    std::printf("\n");
  }
  nlohmann::json out;
  out["seeds"] = seeds;
  const auto table = [&](const char* title, const std::map<std::string, Group>& groups,
                         const char* key) {
    std::printf(
        "\nice IoU per %s over seeds %s (target: median >= 0.95 per class; frames without true "
        "ice score 1 or 0; false ice %% = median share of the true water called ice)\n",
        title, seed_text.c_str());
    std::printf("%-58s %6s %6s %8s %8s %8s %11s\n", title, "frames", "seeds", "IoU med",
                "IoU p10", "IoU min", "false ice %");
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& [name, g] : groups) {
      const double mn = *std::min_element(g.iou.begin(), g.iou.end());
      std::printf("%-58s %6zu %6zu %8.3f %8.3f %8.3f %11.1f\n", name.c_str(), g.iou.size(),
                  g.seeds.size(), Percentile(g.iou, 0.5), Percentile(g.iou, 0.1), mn,
                  100.0 * Percentile(g.false_ice, 0.5));
      rows.push_back({{key, name},
                      {"frames", g.iou.size()},
                      {"seeds", g.seeds.size()},
                      {"iou_median", Percentile(g.iou, 0.5)},
                      {"iou_p10", Percentile(g.iou, 0.1)},
                      {"iou_min", mn},
                      {"false_ice_share_of_water_median", Percentile(g.false_ice, 0.5)}});
    }
    return rows;
  };
  out["parts"] = table("class part", by_part, "part");
  out["classes"] = table("appearance class", by_class, "class");
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string path = std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json";
  std::string json_out, dump_dir;
  bool refine = true;
  measure::MaskEdgeRefineOptions refine_options;
  std::vector<unsigned> appearance_seeds;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--json" && i + 1 < argc) {
      json_out = argv[++i];
    } else if (a == "--refine-share" && i + 1 < argc) {
      refine_options.ice_share = std::stod(argv[++i]);
    } else if (a == "--refine-band" && i + 1 < argc) {
      refine_options.band_px = std::stoi(argv[++i]);
    } else if (a == "--no-refine") {
      refine = false;
    } else if (a == "--dump" && i + 1 < argc) {
      dump_dir = argv[++i];
    } else if (a == "--appearance-seeds" && i + 1 < argc) {
      try {
        appearance_seeds = ParseSeedList(argv[++i]);
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "segmentation_quality: %s\n", e.what());
        return 2;
      }
    } else if (!a.empty() && a[0] != '-') {
      path = a;
    } else {
      std::fprintf(stderr,
                   "usage: segmentation_quality [scenario.json] [--json OUT] [--dump DIR] "
                   "[--no-refine] [--appearance-seeds 1-20]\n");
      return 2;
    }
  }
  cv::setNumThreads(1);
  const sim::Scenario scenario = sim::LoadScenario(path);
  sim::RenderOptions ro;
  const sim::Renderer renderer(scenario, ro);
  const auto targets = Targets(scenario);

  struct Acc {
    std::vector<double> iou, edge, ms, fp_water, bias;
    int frames = 0;
  };
  std::map<std::string, Acc> by_cond;
  std::vector<std::string> order;
  nlohmann::json frames = nlohmann::json::array();
  const auto add = [&](const FrameResult& r) {
    Acc& acc = by_cond[r.condition];
    if (std::isfinite(r.bias_px)) acc.bias.push_back(r.bias_px);
    acc.iou.push_back(r.iou);
    for (double x : r.edge_px) acc.edge.push_back(x);
    acc.ms.push_back(r.segment_ms);
    ++acc.frames;
    frames.push_back(r.json);
  };
  for (size_t ei = 0; ei < scenario.ice.size(); ++ei) {
    order.push_back(std::to_string(ei) + " " + Condition(scenario.ice[ei]));
  }
  EvaluateEpochs(scenario, renderer, targets, refine, refine_options, dump_dir, "", add);
  std::printf("segmentation_quality: %s (%s), ROI = truth reservoir surface, 1 thread\n",
              scenario.name.c_str(), path.c_str());
  std::printf("%-26s %6s %9s %9s %11s %10s %8s %9s\n", "condition", "frames", "IoU mean",
              "IoU min", "edge med px", "edge p95 px", "bias px", "seg ms");
  nlohmann::json summary = nlohmann::json::array();
  for (const auto& cond : order) {
    const Acc& a = by_cond[cond];
    if (a.frames == 0) continue;
    double mean = 0;
    for (double x : a.iou) mean += x;
    mean /= a.frames;
    const double mn = *std::min_element(a.iou.begin(), a.iou.end());
    std::printf("%-26s %6d %9.3f %9.3f %11.2f %10.2f %8.2f %9.1f\n", cond.c_str(), a.frames,
                mean, mn, Percentile(a.edge, 0.5), Percentile(a.edge, 0.95),
                Percentile(a.bias, 0.5), Percentile(a.ms, 0.5));
    summary.push_back({{"condition", cond},
                       {"frames", a.frames},
                       {"iou_mean", mean},
                       {"iou_min", mn},
                       {"edge_median_px", Percentile(a.edge, 0.5)},
                       {"edge_p95_px", Percentile(a.edge, 0.95)},
                       {"edge_bias_px_median", Percentile(a.bias, 0.5)},
                       {"segment_cpu_ms_median", Percentile(a.ms, 0.5)}});
  }
  nlohmann::json appearance_json;
  if (!appearance_seeds.empty()) {
    appearance_json = EvaluateAppearanceSeeds(scenario, appearance_seeds, targets, refine,
                                              refine_options, dump_dir, &frames);
  }
  // Registration cost for one 1080p frame pair on the land (ECC, the default options).
  {
    const auto& cam = scenario.cameras.front();
    const Eigen::Vector2d d = -cam.enu.head<2>();
    sim::TruePointing p;
    p.azimuth_deg = std::atan2(d.x(), d.y()) * 180.0 / M_PI;
    p.depression_deg =
        std::atan2(cam.enu.z() - scenario.surface_up_m, 1.6 * d.norm()) * 180.0 / M_PI;
    p.zoom = 0.25;
    const Clock::time_point t =
        scenario.ice.empty() ? Clock::time_point() : scenario.ice.front().from;
    const auto key = renderer.Render(cam, p, t);
    p.azimuth_deg += 0.05;
    const auto frame = renderer.Render(cam, p, t);
    cv::Mat kg, fg;
    cv::cvtColor(key.image, kg, cv::COLOR_BGR2GRAY);
    cv::cvtColor(frame.image, fg, cv::COLOR_BGR2GRAY);
    cv::Mat1b land = key.truth_mask == sim::kMaskLand;
    const auto k = sim::TrueIntrinsicsAt(cam, p.zoom);
    std::vector<double> ms;
    measure::ImageMotion m;
    for (int i = 0; i < 3; ++i) {
      const double c0 = ThreadCpuMs();
      m = measure::EstimateImageMotion(kg, fg, land, {k.f_px, k.f_px, k.cx, k.cy});
      ms.push_back(ThreadCpuMs() - c0);
    }
    std::printf(
        "registration (%s, %dx%d, land %.0f %% of frame): %.1f ms CPU median of 3, "
        "finest level 0; pan step 0.05 deg -> dx %.2f px\n",
        m.ok ? m.method.c_str() : "failed", kg.cols, kg.rows,
        100.0 * cv::countNonZero(land) / land.total(), Percentile(ms, 0.5), m.dx_px);
    measure::RegistrationOptions half;
    half.finest_level = 1;
    const double c0 = ThreadCpuMs();
    m = measure::EstimateImageMotion(kg, fg, land, {k.f_px, k.f_px, k.cx, k.cy}, half);
    std::printf("registration finest level 1 (half resolution): %.1f ms CPU\n", ThreadCpuMs() - c0);
  }
  if (!json_out.empty()) {
    std::ofstream out(json_out);
    nlohmann::json doc{{"scenario", path}, {"conditions", summary}, {"frames", frames}};
    if (!appearance_json.is_null()) doc["appearance"] = appearance_json;
    out << doc.dump(2) << "\n";
    if (!out) {
      std::fprintf(stderr, "cannot write %s\n", json_out.c_str());
      return 1;
    }
  }
  return 0;
}
