// Segmentation quality on simulated frames against the renderer's truth mask (issue 5).
// For every ice epoch of a scenario, both cameras look at several points of the reservoir at two
// zooms; the ROI is the truth reservoir surface (mask 2 or 3), a stand-in for the projected
// shoreline. Prints per-condition ice IoU, edge distance (median / p95, px) and CPU time.
// With --appearance-seeds (issue 18), the scenario is run again once per seed with every ice
// epoch's appearance replaced by sim::RandomAppearance(seed, epoch surface), and ice IoU is
// reported per appearance class (sim::AppearanceClass) and per part of the class (ice look, sky,
// water tint, atmosphere): median and minimum over all frames of all seeds, with frame counts.
// With --references (issue 18, site memory), every station (camera, target, zoom) of an
// appearance seed first records its open-water reference from the scenario's first epoch
// without ice, rendered under another random open-water look than the judged epochs'; every
// judged frame is then segmented without and with its station's reference, and both tables are
// printed.
// With --model F.onnx (repeatable; issue 18, the learned path), every judged frame of the
// appearance seeds is also segmented by each model through measure::RunSegModel in place of
// SegmentIce (same ROI, same edge refinement and scoring), and a table per model follows the
// classical ones, then one comparing the class medians side by side.
// usage: segmentation_quality [scenario.json] [--json OUT] [--dump DIR] [--no-refine]
//                             [--appearance-seeds LIST] [--references] [--jobs N]
//                             [--cache DIR] [--skip-scenario] [--model F.onnx ...]
//   LIST: "1-20", "3,5,8" or "1-5,9". --jobs: seeds run on N threads. --cache DIR: rendered
//   frames are kept there as PNG and read back on the next run (iterating on the segmentation
//   without rendering again). --skip-scenario: only the appearance seeds. --view-stride N:
//   only the (camera, target) pairs whose index sum is a multiple of N (both zooms).
//   --epochs LIST: only these epochs are judged (the references still come from the first
//   open-water epoch).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <atomic>
#include <map>
#include <thread>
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
#include "measure/seg_model.h"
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

// One view of the evaluation: a camera aimed at a target at a zoom. The (target, zoom) pair is
// the patrol station, revisited at the same pose in every epoch.
struct ViewKey {
  const sim::ScenarioCamera* cam = nullptr;
  size_t target = 0;
  double zoom = 0.0;
  std::string Station() const {
    return "t" + std::to_string(target) + "_z" + std::to_string(static_cast<int>(zoom * 100));
  }
};

sim::TruePointing PointingAt(const sim::Scenario& scenario, const ViewKey& v,
                             const Eigen::Vector2d& target) {
  const Eigen::Vector2d d = target - v.cam->enu.head<2>();
  sim::TruePointing p;
  p.azimuth_deg = std::atan2(d.x(), d.y()) * 180.0 / M_PI;
  p.depression_deg = std::atan2(v.cam->enu.z() - scenario.surface_up_m, d.norm()) * 180.0 / M_PI;
  p.zoom = v.zoom;
  return p;
}

// Renders a view, or reads it from cache_dir (when not empty) under `name`, writing it there
// after a render. The cache only saves rendering time while iterating: PNG is lossless.
sim::RenderedFrame RenderCached(const sim::Renderer& renderer, const sim::Scenario& scenario,
                                const ViewKey& v, const Eigen::Vector2d& target, Clock::time_point t,
                                const std::string& cache_dir, const std::string& name) {
  if (!cache_dir.empty()) {
    const std::string base = cache_dir + "/" + name;
    sim::RenderedFrame f;
    if (std::filesystem::exists(base + "_truth.png")) {
      f.image = cv::imread(base + ".png", cv::IMREAD_COLOR);
      f.truth_mask = cv::imread(base + "_truth.png", cv::IMREAD_GRAYSCALE);
      if (!f.image.empty() && !f.truth_mask.empty()) return f;
    }
  }
  sim::RenderedFrame f = renderer.Render(*v.cam, PointingAt(scenario, v, target), t);
  if (!cache_dir.empty()) {
    const std::string base = cache_dir + "/" + name;
    const std::vector<int> fast{cv::IMWRITE_PNG_COMPRESSION, 1};
    // The truth last: its presence says the pair is complete.
    cv::imwrite(base + ".png", f.image, fast);
    cv::imwrite(base + "_truth.png", f.truth_mask, fast);
  }
  return f;
}

// Scores one segmented frame against its truth.
FrameResult Score(const sim::RenderedFrame& f, const cv::Mat1b& roi,
                  measure::SegmentationResult seg, bool refine,
                  const measure::MaskEdgeRefineOptions& refine_options, double c0) {
  const long roi_px = cv::countNonZero(roi);
  cv::Mat gray;
  cv::cvtColor(f.image, gray, cv::COLOR_BGR2GRAY);
  if (refine) seg.mask = measure::RefineMaskEdge(f.image, seg.mask, refine_options);
  const double c1 = ThreadCpuMs();
  const auto edges = measure::ExtractIceEdge(seg.mask, gray);
  const double c2 = ThreadCpuMs();
  const cv::Mat1b truth = f.truth_mask;
  const double iou = measure::LabelIoU(seg.mask, truth, measure::kSegIce, sim::kMaskIce, roi);
  const auto dist = measure::EdgeDistancesToMask(edges, truth, sim::kMaskIce, sim::kMaskWater);
  const long truth_ice = cv::countNonZero(truth == sim::kMaskIce);
  // Signed edge offset in pixels (+: the mask's ice reaches past the true edge): net false ice
  // over the length of the true ice/water boundary inside the ROI.
  cv::Mat1b ice_t = truth == sim::kMaskIce, water_t = truth == sim::kMaskWater, grown;
  cv::dilate(water_t, grown, cv::Mat());
  const long boundary_px = cv::countNonZero(ice_t & grown & roi);
  const long false_ice = cv::countNonZero((seg.mask == measure::kSegIce) & water_t);
  const long missed_ice = cv::countNonZero((seg.mask == measure::kSegWater) & ice_t);
  const double bias_px = boundary_px > 50 ? static_cast<double>(false_ice - missed_ice) /
                                                static_cast<double>(boundary_px)
                                          : NAN;
  FrameResult r;
  r.iou = iou;
  r.edge_px = dist;
  r.segment_ms = c1 - c0;
  r.bias_px = bias_px;
  nlohmann::json& j = r.json;
  j["truth_ice_fraction"] = static_cast<double>(truth_ice) / roi_px;
  const long truth_water = cv::countNonZero(water_t & roi);
  j["false_ice_share_of_water"] =
      truth_water > 0 ? static_cast<double>(false_ice) / truth_water : 0.0;
  j["ice_fraction"] = seg.stats.ice_fraction;
  j["undecided_share"] =
      roi_px > 0 ? static_cast<double>(seg.stats.undecided_pixels) / roi_px : 0.0;
  j["ice_iou"] = iou;
  j["decision"] = seg.stats.decision;
  j["edge_points"] = dist.size();
  j["edge_bias_px"] = std::isfinite(bias_px) ? bias_px : 0.0;
  j["edge_median_px"] = dist.empty() ? -1.0 : Percentile(dist, 0.5);
  j["edge_p95_px"] = dist.empty() ? -1.0 : Percentile(dist, 0.95);
  j["segment_cpu_ms"] = c1 - c0;
  j["edge_cpu_ms"] = c2 - c1;
  return r;
}

void DumpFrame(const std::string& base, const sim::RenderedFrame& f, const cv::Mat1b& mask) {
  cv::Mat small;
  cv::resize(f.image, small, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
  cv::imwrite(base + ".png", small);
  const cv::Mat1b truth = f.truth_mask;
  cv::Mat vis(mask.size(), CV_8UC3, cv::Scalar(0, 0, 0));
  vis.setTo(cv::Scalar(255, 128, 0), mask == measure::kSegWater);
  vis.setTo(cv::Scalar(255, 255, 255), mask == measure::kSegIce);
  vis.setTo(cv::Scalar(0, 0, 255), (mask == measure::kSegIce) & (truth != sim::kMaskIce));
  vis.setTo(cv::Scalar(0, 255, 0), (mask == measure::kSegWater) & (truth == sim::kMaskIce));
  cv::resize(vis, small, cv::Size(), 0.5, 0.5, cv::INTER_NEAREST);
  cv::imwrite(base + "_seg.png", small);
  cv::resize(truth, small, cv::Size(), 0.5, 0.5, cv::INTER_NEAREST);
  cv::imwrite(base + "_truth.png", small);
}

// What EvaluateEpochs does besides rendering and scoring.
struct EvalSetup {
  bool refine = true;
  measure::MaskEdgeRefineOptions refine_options;
  std::string dump_dir, cache_dir;
  // label: prefixed to the condition, dump and cache names ("" for the scenario as written,
  // "s7 " for appearance seed 7).
  std::string label;
  // When set, every frame is segmented a second time with its station's open-water reference
  // (if the store has one) and the second result goes to sink_ref.
  const measure::AppearanceStore* references = nullptr;
  // Views kept: (camera index + target index) % view_stride == 0, both zooms (1: all).
  int view_stride = 1;
  // Epochs judged (empty: all).
  std::set<size_t> epochs;
  // When not null, every frame is also segmented by each of these networks (RunSegModel) and the
  // results go to sink_model(k, result) for network k. Not shared between threads.
  std::vector<cv::dnn::Net>* models = nullptr;
};

// Every (camera, target, zoom) view whose reservoir surface covers at least 5 % of the frame.
// With stride > 1 only the (camera, target) pairs whose index sum is a multiple of it.
template <typename Visit>
void ForEachView(const sim::Scenario& scenario, const std::vector<Eigen::Vector2d>& targets,
                 int stride, Visit&& visit) {
  for (size_t ci = 0; ci < scenario.cameras.size(); ++ci) {
    for (size_t ti = 0; ti < targets.size(); ++ti) {
      if ((ci + ti) % static_cast<size_t>(stride) != 0) continue;
      for (double zoom : {0.0, 0.25}) visit(ViewKey{&scenario.cameras[ci], ti, zoom});
    }
  }
}

std::string CacheName(const std::string& label, size_t ei, const ViewKey& v) {
  std::string tag = label;
  std::replace(tag.begin(), tag.end(), ' ', '_');
  return tag + "e" + std::to_string(ei) + "_" + v.cam->id + "_" + v.Station();
}

// Renders every ice epoch of the scenario from both cameras at every target and two zooms,
// segments each frame and hands the scores to sink (and, with setup.references, the scores with
// the station's reference to sink_ref).
template <typename Sink, typename SinkRef, typename SinkModel>
void EvaluateEpochs(const sim::Scenario& scenario, const sim::Renderer& renderer,
                    const std::vector<Eigen::Vector2d>& targets, const EvalSetup& setup,
                    Sink&& sink, SinkRef&& sink_ref, SinkModel&& sink_model) {
  for (size_t ei = 0; ei < scenario.ice.size(); ++ei) {
    if (!setup.epochs.empty() && setup.epochs.count(ei) == 0) continue;
    const sim::IceEpoch& epoch = scenario.ice[ei];
    const std::string cond = setup.label + std::to_string(ei) + " " + Condition(epoch);
    const Clock::time_point t = epoch.from + std::chrono::hours(12);
    ForEachView(scenario, targets, setup.view_stride, [&](const ViewKey& v) {
      const std::string name = CacheName(setup.label, ei, v);
      const sim::RenderedFrame f =
          RenderCached(renderer, scenario, v, targets[v.target], t, setup.cache_dir, name);
      cv::Mat1b roi = (f.truth_mask == sim::kMaskWater) | (f.truth_mask == sim::kMaskIce);
      if (cv::countNonZero(roi) < 0.05 * roi.total()) return;
      const auto annotate = [&](FrameResult& r) {
        r.condition = cond;
        r.json["epoch"] = ei;
        r.json["condition"] = cond;
        r.json["camera"] = v.cam->id;
        r.json["target"] = v.target;
        r.json["zoom"] = v.zoom;
      };
      double c0 = ThreadCpuMs();
      auto seg = measure::SegmentIce(f.image, roi);
      const cv::Mat1b plain_mask = seg.mask.clone();
      FrameResult r = Score(f, roi, std::move(seg), setup.refine, setup.refine_options, c0);
      annotate(r);
      sink(r);
      if (!setup.dump_dir.empty()) DumpFrame(setup.dump_dir + "/" + name, f, plain_mask);
      if (setup.models != nullptr) {
        for (size_t k = 0; k < setup.models->size(); ++k) {
          c0 = ThreadCpuMs();
          auto seg_model = measure::RunSegModel((*setup.models)[k], f.image, roi);
          const cv::Mat1b model_mask = seg_model.mask.clone();
          FrameResult rm =
              Score(f, roi, std::move(seg_model), setup.refine, setup.refine_options, c0);
          annotate(rm);
          rm.json["model"] = k;
          sink_model(k, rm);
          if (!setup.dump_dir.empty()) {
            DumpFrame(setup.dump_dir + "/" + name + "_model" + std::to_string(k), f, model_mask);
          }
        }
      }
      if (setup.references != nullptr) {
        const measure::AppearanceReference* ref =
            setup.references->Find(v.Station(), v.cam->id);
        c0 = ThreadCpuMs();
        auto seg_ref = measure::SegmentIce(f.image, roi, {}, ref);
        const cv::Mat1b ref_mask = seg_ref.mask.clone();
        FrameResult rr =
            Score(f, roi, std::move(seg_ref), setup.refine, setup.refine_options, c0);
        annotate(rr);
        rr.json["reference"] = ref != nullptr;
        sink_ref(rr);
        if (!setup.dump_dir.empty()) DumpFrame(setup.dump_dir + "/" + name + "_ref", f, ref_mask);
      }
    });
  }
}

// The commissioning pass of --references: every station (target, zoom) of every camera
// records its open-water reference from the scenario's first epoch without ice, rendered with
// `open_water_look` (the surface statistics of the whole ROI: the operator knows it is open
// water then, as the daemon's RecordOpenWater does after commissioning).
measure::AppearanceStore RecordReferences(const sim::Scenario& base,
                                          const sim::Appearance& open_water_look,
                                          const std::vector<Eigen::Vector2d>& targets,
                                          const EvalSetup& setup) {
  measure::AppearanceStore store;
  size_t ow = base.ice.size();
  for (size_t ei = 0; ei < base.ice.size(); ++ei) {
    if (base.ice[ei].polygons.empty()) {
      ow = ei;
      break;
    }
  }
  if (ow == base.ice.size()) return store;  // no open-water epoch: no references
  sim::Scenario sc = base;
  sc.ice[ow].appearance = open_water_look;
  const sim::Renderer renderer(sc, sim::RenderOptions{});
  const Clock::time_point t = sc.ice[ow].from + std::chrono::hours(12);
  ForEachView(sc, targets, setup.view_stride, [&](const ViewKey& v) {
    const sim::RenderedFrame f = RenderCached(renderer, sc, v, targets[v.target], t,
                                              setup.cache_dir,
                                              CacheName(setup.label + "ref ", ow, v));
    cv::Mat1b roi = (f.truth_mask == sim::kMaskWater) | (f.truth_mask == sim::kMaskIce);
    if (cv::countNonZero(roi) < 0.05 * roi.total()) return;
    const auto seg = measure::SegmentIce(f.image, roi);
    store.AddOpenWater(v.Station(), v.cam->id, seg.stats.surface);
  });
  return store;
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


// The seed of an appearance seed's open-water commissioning look: another draw than any judged
// epoch's (judged epochs use the seed itself).
unsigned OpenWaterLookSeed(unsigned seed) { return seed ^ 0x5EED0A1Eu; }

// The frames of one appearance seed, without and with the station references.
struct SeedRun {
  std::vector<std::string> classes;  // per epoch
  std::vector<std::string> land;     // per epoch: "land snowy" | "land bare"
  std::vector<FrameResult> plain, with_ref;
  std::vector<std::vector<FrameResult>> model;  // per --model
  std::string reference_look;  // the open-water look's class (references mode)
};

SeedRun RunSeed(const sim::Scenario& base, unsigned seed,
                const std::vector<Eigen::Vector2d>& targets, EvalSetup setup, bool references,
                const std::vector<std::string>& model_paths) {
  SeedRun run;
  // One copy of every network per seed run: a cv::dnn::Net must not run on two threads at once.
  std::vector<cv::dnn::Net> nets;
  for (const auto& mp : model_paths) nets.push_back(measure::LoadSegModel(mp));
  run.model.resize(nets.size());
  if (!nets.empty()) setup.models = &nets;
  sim::Scenario sc = base;
  for (auto& epoch : sc.ice) {
    const bool ice = !epoch.polygons.empty();
    epoch.appearance = sim::RandomAppearance(seed, epoch.surface, ice);
    std::string cls = sim::AppearanceClass(epoch.appearance, epoch.surface);
    // An epoch without polygons is open water: its ice look is not seen.
    if (!ice) cls = "no ice" + cls.substr(cls.find(','));
    run.classes.push_back(cls);
    run.land.push_back(epoch.appearance.land_snow >= 0.5 ? "land snowy" : "land bare");
  }
  setup.label = "s" + std::to_string(seed) + " ";
  measure::AppearanceStore store;
  if (references) {
    const sim::Appearance look =
        sim::RandomAppearance(OpenWaterLookSeed(seed), sim::IceSurface::kClear, false);
    run.reference_look = sim::AppearanceClass(look, sim::IceSurface::kClear);
    run.reference_look = "no ice" + run.reference_look.substr(run.reference_look.find(','));
    store = RecordReferences(base, look, targets, setup);
    setup.references = &store;
  }
  const sim::Renderer renderer(sc, sim::RenderOptions{});
  EvaluateEpochs(
      sc, renderer, targets, setup, [&](const FrameResult& r) { run.plain.push_back(r); },
      [&](const FrameResult& r) { run.with_ref.push_back(r); },
      [&](size_t k, const FrameResult& r) { run.model[k].push_back(r); });
  return run;
}

// The --appearance-seeds pass: per seed a copy of the scenario whose every ice epoch has the
// appearance sim::RandomAppearance(seed, surface, ice present); ice IoU per appearance class and
// per class part (median and minimum over the frames of all seeds). With references, every
// station first records its open-water reference (RecordReferences) and every frame is judged
// without and with it. Seeds run on `jobs` threads. Frame records are appended to frames.
nlohmann::json EvaluateAppearanceSeeds(const sim::Scenario& base,
                                       const std::vector<unsigned>& seeds,
                                       const std::vector<Eigen::Vector2d>& targets,
                                       const EvalSetup& setup, bool references, int jobs,
                                       const std::vector<std::string>& model_paths,
                                       nlohmann::json* frames) {
  struct Group {
    std::vector<double> iou, false_ice, undecided;
    std::set<unsigned> seeds;
  };
  std::string seed_text;
  for (unsigned seed : seeds) seed_text += (seed_text.empty() ? "" : ",") + std::to_string(seed);
  std::printf("\nappearance seeds: %s (each epoch: RandomAppearance(seed, its surface))%s\n",
              seed_text.c_str(),
              references ? "; references: each station's open water recorded first under "
                           "RandomAppearance(seed ^ 0x5EED0A1E, clear, no ice)"
                         : "");
  std::vector<SeedRun> runs(seeds.size());
  std::atomic<size_t> next{0};
  std::vector<std::thread> pool;
  for (int j = 0; j < std::max(1, jobs); ++j) {
    pool.emplace_back([&] {
      cv::setNumThreads(1);
      for (size_t i = next++; i < seeds.size(); i = next++) {
        runs[i] = RunSeed(base, seeds[i], targets, setup, references, model_paths);
      }
    });
  }
  for (auto& t : pool) t.join();

  std::map<std::string, Group> by_class, by_part, by_class_ref, by_part_ref;
  std::vector<std::map<std::string, Group>> by_class_model(model_paths.size()),
      by_part_model(model_paths.size());
  const auto add = [](Group& g, const FrameResult& r, unsigned seed) {
    g.iou.push_back(r.iou);
    g.false_ice.push_back(r.json["false_ice_share_of_water"].get<double>());
    g.undecided.push_back(r.json["undecided_share"].get<double>());
    g.seeds.insert(seed);
  };
  const auto file = [&](std::map<std::string, Group>& classes, std::map<std::string, Group>& parts,
                        const SeedRun& run, const FrameResult& r, unsigned seed, bool ref) {
    const size_t ei = r.json["epoch"].get<size_t>();
    const std::string& cls = run.classes[ei];
    add(classes[cls], r, seed);
    std::stringstream ps(cls + ", " + run.land[ei]);
    std::string part;
    while (std::getline(ps, part, ',')) {
      if (!part.empty() && part[0] == ' ') part.erase(0, 1);
      add(parts[part], r, seed);
    }
    nlohmann::json j = r.json;
    j["appearance_seed"] = seed;
    j["appearance_class"] = cls;
    j["land"] = run.land[ei];
    j["with_reference"] = ref;
    frames->push_back(j);
  };
  for (size_t i = 0; i < seeds.size(); ++i) {
    const SeedRun& run = runs[i];
    std::vector<double> seed_iou, seed_iou_ref;
    for (const auto& r : run.plain) {
      file(by_class, by_part, run, r, seeds[i], false);
      seed_iou.push_back(r.iou);
    }
    for (const auto& r : run.with_ref) {
      file(by_class_ref, by_part_ref, run, r, seeds[i], true);
      seed_iou_ref.push_back(r.iou);
    }
    for (size_t k = 0; k < run.model.size(); ++k) {
      for (const auto& r : run.model[k]) {
        file(by_class_model[k], by_part_model[k], run, r, seeds[i], false);
      }
    }
    std::printf("  seed %u: %zu frames, ice IoU median %.3f min %.3f", seeds[i], seed_iou.size(),
                Percentile(seed_iou, 0.5),
                seed_iou.empty() ? NAN : *std::min_element(seed_iou.begin(), seed_iou.end()));
    if (references) {
      std::printf(" (with references %.3f min %.3f; reference look: %s)",
                  Percentile(seed_iou_ref, 0.5),
                  seed_iou_ref.empty()
                      ? NAN
                      : *std::min_element(seed_iou_ref.begin(), seed_iou_ref.end()),
                  run.reference_look.c_str());
    }
    std::printf("; epochs:");
    for (size_t ei = 0; ei < run.classes.size(); ++ei) {
      std::printf(" [%zu] %s, %s;", ei, run.classes[ei].c_str(), run.land[ei].c_str());
    }
    std::printf("\n");
  }
  nlohmann::json out;
  out["seeds"] = seeds;
  out["references"] = references;
  const auto table = [&](const std::string& title, const std::map<std::string, Group>& groups,
                         const char* key) {
    std::printf(
        "\nice IoU per %s over seeds %s (target: median >= 0.95 per class; frames without true "
        "ice score 1 or 0; false ice %% = median share of the true water called ice; undecided "
        "%% = mean share of the ROI left undecided)\n",
        title.c_str(), seed_text.c_str());
    std::printf("%-62s %6s %6s %8s %8s %8s %11s %8s\n", title.c_str(), "frames", "seeds",
                "IoU med", "IoU p10", "IoU min", "false ice %", "undec %");
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& [name, g] : groups) {
      const double mn = *std::min_element(g.iou.begin(), g.iou.end());
      double undec = 0.0;
      for (double u : g.undecided) undec += u;
      undec /= static_cast<double>(g.undecided.size());
      std::printf("%-62s %6zu %6zu %8.3f %8.3f %8.3f %11.1f %8.1f\n", name.c_str(), g.iou.size(),
                  g.seeds.size(), Percentile(g.iou, 0.5), Percentile(g.iou, 0.1), mn,
                  100.0 * Percentile(g.false_ice, 0.5), 100.0 * undec);
      rows.push_back({{key, name},
                      {"frames", g.iou.size()},
                      {"seeds", g.seeds.size()},
                      {"iou_median", Percentile(g.iou, 0.5)},
                      {"iou_p10", Percentile(g.iou, 0.1)},
                      {"iou_min", mn},
                      {"false_ice_share_of_water_median", Percentile(g.false_ice, 0.5)},
                      {"undecided_share_mean", undec}});
    }
    return rows;
  };
  out["parts"] = table("class part", by_part, "part");
  out["classes"] = table("appearance class", by_class, "class");
  if (references) {
    out["parts_with_references"] = table("class part, with references", by_part_ref, "part");
    out["classes_with_references"] =
        table("appearance class, with references", by_class_ref, "class");
  }
  if (model_paths.empty()) return out;
  out["models"] = nlohmann::json::array();
  for (size_t k = 0; k < model_paths.size(); ++k) {
    const std::string tag = "model " + std::to_string(k) + " (" + model_paths[k] + ")";
    nlohmann::json m{{"model", model_paths[k]}};
    m["parts"] = table("class part, " + tag, by_part_model[k], "part");
    m["classes"] = table("appearance class, " + tag, by_class_model[k], "class");
    out["models"].push_back(m);
  }
  // Side by side: the median ice IoU of the classical path and of each model, per class part and
  // per appearance class.
  const auto compare = [&](const std::string& title, const std::map<std::string, Group>& classical,
                           const std::vector<std::map<std::string, Group>>& models) {
    std::printf("\nice IoU median per %s over seeds %s: classical vs each model", title.c_str(),
                seed_text.c_str());
    for (size_t k = 0; k < model_paths.size(); ++k) {
      std::printf("; model %zu = %s", k, model_paths[k].c_str());
    }
    std::printf("\n%-62s %6s %9s", title.c_str(), "frames", "classical");
    for (size_t k = 0; k < model_paths.size(); ++k) std::printf("  model %zu", k);
    std::printf("\n");
    for (const auto& [name, g] : classical) {
      std::printf("%-62s %6zu %9.3f", name.c_str(), g.iou.size(), Percentile(g.iou, 0.5));
      for (const auto& m : models) {
        const auto it = m.find(name);
        std::printf(" %8.3f", it == m.end() ? NAN : Percentile(it->second.iou, 0.5));
      }
      std::printf("\n");
    }
  };
  compare("class part", by_part, by_part_model);
  compare("appearance class", by_class, by_class_model);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string path = std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json";
  std::string json_out, dump_dir, cache_dir;
  bool refine = true, references = false, skip_scenario = false;
  int jobs = 1, view_stride = 1;
  std::set<size_t> epochs;
  measure::MaskEdgeRefineOptions refine_options;
  std::vector<unsigned> appearance_seeds;
  std::vector<std::string> model_paths;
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
    } else if (a == "--references") {
      references = true;
    } else if (a == "--view-stride" && i + 1 < argc) {
      view_stride = std::stoi(argv[++i]);
      if (view_stride < 1) {
        std::fprintf(stderr, "segmentation_quality: --view-stride %d: must be >= 1\n",
                     view_stride);
        return 2;
      }
    } else if (a == "--epochs" && i + 1 < argc) {
      try {
        for (unsigned e : ParseSeedList(argv[++i])) epochs.insert(e);
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "segmentation_quality: --epochs: %s\n", e.what());
        return 2;
      }
    } else if (a == "--model" && i + 1 < argc) {
      model_paths.push_back(argv[++i]);
    } else if (a == "--skip-scenario") {
      skip_scenario = true;
    } else if (a == "--cache" && i + 1 < argc) {
      cache_dir = argv[++i];
    } else if (a == "--jobs" && i + 1 < argc) {
      jobs = std::stoi(argv[++i]);
      if (jobs < 1 || jobs > 64) {
        std::fprintf(stderr, "segmentation_quality: --jobs %d: must be in [1, 64]\n", jobs);
        return 2;
      }
    } else if (!a.empty() && a[0] != '-') {
      path = a;
    } else {
      std::fprintf(stderr,
                   "usage: segmentation_quality [scenario.json] [--json OUT] [--dump DIR] "
                   "[--no-refine] [--appearance-seeds 1-20] [--references] [--jobs N] "
                   "[--cache DIR] [--skip-scenario] [--view-stride N] [--epochs LIST] "
                   "[--model F.onnx ...]\n");
      return 2;
    }
  }
  if (!model_paths.empty() && appearance_seeds.empty()) {
    std::fprintf(stderr, "segmentation_quality: --model needs --appearance-seeds\n");
    return 2;
  }
  for (const auto& mp : model_paths) {
    try {
      measure::LoadSegModel(mp);  // fail before rendering anything
    } catch (const std::runtime_error& e) {
      std::fprintf(stderr, "segmentation_quality: --model %s: %s\n", mp.c_str(), e.what());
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
  EvalSetup setup;
  setup.refine = refine;
  setup.refine_options = refine_options;
  setup.dump_dir = dump_dir;
  setup.cache_dir = cache_dir;
  setup.view_stride = view_stride;
  setup.epochs = epochs;
  if (!skip_scenario) {
    EvaluateEpochs(scenario, renderer, targets, setup, add, [](const FrameResult&) {},
                   [](size_t, const FrameResult&) {});
  }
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
    appearance_json = EvaluateAppearanceSeeds(scenario, appearance_seeds, targets, setup,
                                              references, jobs, model_paths, &frames);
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
