#include "bench/speed.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

#include "bench/sim_calibration.h"
#include "bench/site_knowledge.h"
#include "bench/thread_cpu.h"
#include "measure/patrol_plan.h"
#include "measure/station_pipeline.h"

namespace icewatch::bench {

namespace {
double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

measure::Pointing PointingOf(const measure::ViewAngles& a) {
  return {measure::RadToDeg(a.azimuth_rad), measure::RadToDeg(a.depression_rad),
          measure::RadToDeg(a.roll_rad)};
}

cv::Mat ToGray(const cv::Mat& image) {
  cv::Mat gray;
  cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  return gray;
}

struct StageMs {
  double roi = 0, refinement = 0, segmentation = 0, mask_edge = 0, edge = 0, correspondence = 0;
};

// Re-runs each stage of ProcessStation on the inputs it saw (its result holds the views, ROI
// and masks), timing each with the thread CPU clock. The stereo loop is timed with the final
// views: the work per call does not depend on them.
StageMs TimeStages(const std::string& station, const std::vector<measure::StationFrame>& frames,
                   const std::vector<measure::PipelineCamera>& cams, const measure::Ring2& shore,
                   double surface_up_m, const measure::KeyframeStore& keys,
                   const measure::StationPipelineOptions& o, const measure::StationResult& res) {
  StageMs ms;
  for (std::size_t i = 0; i < frames.size() && i < res.cameras.size(); ++i) {
    const measure::StationFrame& f = frames[i];
    const measure::StationCameraResult& cr = res.cameras[i];
    const cv::Mat gray = ToGray(f.image);
    double t = ThreadCpuMs();
    if (o.method == measure::PipelineMethod::kStereoRefined) {
      (void)keys.Refine(station, cams[f.camera].id, gray, PointingOf(cr.reported_view.angles),
                        o.registration);
    }
    ms.refinement += ThreadCpuMs() - t;
    t = ThreadCpuMs();
    cv::Mat1b roi;
    measure::ReservoirMasks(cr.view, shore, surface_up_m, o.roi_step_px, o.land_margin_m, &roi,
                            nullptr);
    if (o.roi_erode_px > 0.0) {
      const int k = static_cast<int>(std::ceil(o.roi_erode_px));
      cv::erode(roi, roi,
                cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * k + 1, 2 * k + 1)));
    }
    ms.roi += ThreadCpuMs() - t;
    t = ThreadCpuMs();
    const measure::SegmentationResult seg = measure::SegmentIce(f.image, cr.roi, o.segmentation);
    ms.segmentation += ThreadCpuMs() - t;
    t = ThreadCpuMs();
    if (o.refine_mask_edge && seg.stats.split) {
      (void)measure::RefineMaskEdge(f.image, seg.mask, o.mask_edge);
    }
    ms.mask_edge += ThreadCpuMs() - t;
    t = ThreadCpuMs();
    (void)measure::ExtractIceEdge(cr.mask, gray, o.edge);
    ms.edge += ThreadCpuMs() - t;
  }
  if (o.method != measure::PipelineMethod::kMono && res.cameras.size() >= 2) {
    const double t = ThreadCpuMs();
    // As CorrectDepressionFromStereo: each mask's indicator once, then the rounds.
    std::vector<measure::MaskIndicator> indicators;
    for (const auto& c : res.cameras) indicators.emplace_back(c.mask, o.triangulation);
    for (int it = 0; it < o.stereo_iterations; ++it) {
      for (std::size_t a = 0; a < res.cameras.size(); ++a) {
        const std::size_t b = (a + 1) % res.cameras.size();
        const auto& ra = res.cameras[a];
        const auto& rb = res.cameras[b];
        (void)measure::TriangulateEdge(ra.edges, ra.view, cams[ra.camera].error, rb.view,
                                       cams[rb.camera].error, indicators[b], surface_up_m,
                                       o.triangulation);
      }
    }
    ms.correspondence = ThreadCpuMs() - t;
  }
  return ms;
}
}  // namespace

SpeedReport RunSpeed(const sim::Scenario& scenario, const SpeedOptions& options) {
  if (options.repeats < 1) throw std::invalid_argument("SpeedOptions.repeats: must be >= 1");
  if (scenario.ice.empty() || scenario.cameras.size() < 2) {
    throw std::invalid_argument("scenario " + scenario.name +
                                ": the speed benchmark needs ice[] and two cameras");
  }
  const SiteKnowledge site = SiteKnowledgeFromScenario(scenario);
  SpeedReport rep;
  rep.scenario = scenario.name;
  rep.repeats = options.repeats;
  // A representative epoch: the one whose truth area is nearest half the reservoir (an edge in
  // view). The truth only selects the frame; nothing measured depends on it.
  std::size_t epoch = 0;
  for (std::size_t e = 0; e < scenario.ice.size(); ++e) {
    const double half = 0.5 * site.reservoir_area_m2;
    if (std::abs(scenario.ice[e].truth_area_m2 - half) <
        std::abs(scenario.ice[epoch].truth_area_m2 - half)) {
      epoch = e;
    }
  }
  rep.epoch = scenario.ice[epoch].from_iso;
  sim::RenderOptions render;
  render.truth_mask = false;
  const sim::Renderer renderer(scenario, render);
  std::vector<SimCamera> cams;
  for (std::size_t i = 0; i < 2; ++i) {
    cams.emplace_back(scenario.cameras[i], renderer, options.seed + 17u * i,
                      sim::PtzMechanics::Options{}, scenario.ice[epoch].from);
  }
  SiteKnowledge two = site;
  two.cameras.resize(2);
  SimCalibrationOptions cal;
  cal.frame_offsets = {{0, 0}, {0.6, 0.5}, {-0.6, -0.5}};
  const auto calibrations = CalibrateSimCameras(two, cams, cal);
  std::vector<measure::PatrolCamera> pcams;
  std::vector<measure::PipelineCamera> pipe;
  for (std::size_t i = 0; i < 2; ++i) {
    measure::PatrolCamera pc;
    pc.id = two.cameras[i].id;
    pc.center_in_enu = two.cameras[i].center_in_enu;
    pc.lens = two.cameras[i].lens;
    pc.calibration = calibrations[i].calibration;
    pc.tilt_min_deg = two.cameras[i].tilt_min_deg;
    pc.tilt_max_deg = two.cameras[i].tilt_max_deg;
    pcams.push_back(pc);
    measure::PipelineCamera pl;
    pl.id = pc.id;
    pl.center_in_enu = pc.center_in_enu;
    pl.lens = pc.lens;
    pl.calibration = pc.calibration;
    pipe.push_back(pl);
  }
  measure::PatrolPlanOptions po;
  po.gsd_m = options.gsd_m;
  const measure::PatrolPlan plan = measure::PlanPatrol(two.shoreline, two.surface_up_m, pcams, po);
  if (plan.stations.empty()) throw std::runtime_error("speed: the patrol plan has no station");
  rep.stations = static_cast<int>(plan.stations.size());
  measure::StationPipelineOptions popt;
  measure::KeyframeStore keys;
  std::vector<std::vector<measure::StationFrame>> all_frames;
  for (const auto& st : plan.stations) {
    std::vector<measure::StationFrame> frames;
    for (const auto& p : st.poses) {
      std::vector<measure::StationFrame> ref;
      for (int k = 0; k < 2; ++k) {
        const Capture c = cams[p.camera].MoveAndCapture({p.pan_deg, p.tilt_deg, p.zoom}, render);
        ref.push_back({p.camera, c.frame.image, c.reported.pan_deg, c.reported.tilt_deg,
                       c.reported.zoom});
      }
      auto key = measure::BuildKeyframe({ref.front()}, pipe[p.camera], two.shoreline,
                                        two.surface_up_m, popt);
      if (key) keys.Set(st.name, pipe[p.camera].id, std::move(*key));
      frames.push_back(ref.back());
    }
    all_frames.push_back(std::move(frames));
  }
  // The station timed: the middle one of the patrol.
  const std::size_t s = plan.stations.size() / 2;
  rep.station = plan.stations[s].name;
  std::vector<double> roi, ref, seg, mask_edge, edge, corr, total, merge;
  std::vector<measure::StationResult> results(plan.stations.size());
  for (std::size_t i = 0; i < plan.stations.size(); ++i) {
    results[i] = measure::ProcessStation(plan.stations[i].name, all_frames[i], pipe,
                                         two.shoreline, two.surface_up_m, &keys, popt);
  }
  for (int r = 0; r < options.repeats; ++r) {
    const double c0 = ThreadCpuMs();
    const measure::StationResult res = measure::ProcessStation(
        plan.stations[s].name, all_frames[s], pipe, two.shoreline, two.surface_up_m, &keys, popt);
    total.push_back(ThreadCpuMs() - c0);
    const StageMs ms = TimeStages(plan.stations[s].name, all_frames[s], pipe, two.shoreline,
                                  two.surface_up_m, keys, popt, res);
    roi.push_back(ms.roi);
    ref.push_back(ms.refinement);
    seg.push_back(ms.segmentation);
    mask_edge.push_back(ms.mask_edge);
    edge.push_back(ms.edge);
    corr.push_back(ms.correspondence);
    const double c1 = ThreadCpuMs();
    measure::MergePatrol(results, pipe, two.shoreline, two.surface_up_m);
    merge.push_back(ThreadCpuMs() - c1);
  }
  rep.roi_ms = Median(roi);
  rep.refinement_ms = Median(ref);
  rep.segmentation_ms = Median(seg);
  rep.mask_edge_ms = Median(mask_edge);
  rep.edge_ms = Median(edge);
  rep.correspondence_ms = Median(corr);
  rep.station_ms = Median(total);
  rep.merge_ms = Median(merge);
  return rep;
}

std::string SpeedTable(const SpeedReport& r) {
  char buf[1024];
  std::snprintf(buf, sizeof(buf),
                "scenario %s, epoch %s, station %s of %d, median of %d runs, one thread\n"
                "stage (both cameras)   thread CPU ms\n"
                "roi (shoreline projection) %8.1f\n"
                "refinement (registration)  %8.1f\n"
                "segmentation               %8.1f\n"
                "mask edge refinement       %8.1f\n"
                "ice edge (sub-pixel)       %8.1f\n"
                "correspondence+triangulate %8.1f\n"
                "station total              %8.1f\n"
                "patrol merge (%2d stations) %8.1f\n",
                r.scenario.c_str(), r.epoch.c_str(), r.station.c_str(), r.stations, r.repeats,
                r.roi_ms, r.refinement_ms, r.segmentation_ms, r.mask_edge_ms, r.edge_ms,
                r.correspondence_ms, r.station_ms, r.stations, r.merge_ms);
  return buf;
}

nlohmann::json SpeedJson(const SpeedReport& r) {
  return {{"scenario", r.scenario},         {"epoch", r.epoch},
          {"station", r.station},           {"stations", r.stations},
          {"repeats", r.repeats},           {"roi_ms", r.roi_ms},
          {"refinement_ms", r.refinement_ms}, {"segmentation_ms", r.segmentation_ms},
          {"mask_edge_ms", r.mask_edge_ms},
          {"edge_ms", r.edge_ms},           {"correspondence_ms", r.correspondence_ms},
          {"station_ms", r.station_ms},     {"merge_ms", r.merge_ms}};
}

}  // namespace icewatch::bench
