// One station through ProcessStation against the simulator: frames rendered at known true poses,
// the heads reporting poses 0.04-0.06 deg off, no keyframes. Each frame's own shoreline fit must
// make its pose absolute (and so exempt from the stereo depression correction) and bring the
// depression back to the truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <string>

#include "measure/patrol_plan.h"
#include "measure/sim_camera_testing.h"
#include "measure/station_pipeline.h"
#include "sim/renderer.h"
#include "sim/scenario.h"

namespace icewatch::measure {
namespace {

const std::string kScenario = std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json";

// The measuring side's camera with the scenario's true installation as its calibration, so the
// true pose is the right answer.
PipelineCamera TrueCamera(const sim::ScenarioCamera& c) {
  PipelineCamera pc;
  pc.id = c.id;
  pc.center_in_enu = c.enu;
  pc.lens = testing::LensOf(c);
  pc.calibration = testing::TrueCalibration(c);
  pc.error.bearing_deg = 0.015;
  pc.error.depression_deg = 0.05;
  return pc;
}

struct Station {
  std::vector<PipelineCamera> cameras;
  std::vector<StationFrame> frames;
  std::vector<double> true_depression_deg;
  Ring2 shoreline;
  double surface_up_m = 0.0;
};

// Both cameras aimed at `target` in the snow epoch; reported pan/tilt off by (dpan, dtilt).
Station RenderStation(const Eigen::Vector2d& target, double dpan, double dtilt) {
  const sim::Scenario scenario = sim::LoadScenario(kScenario);
  sim::RenderOptions ro;
  ro.noise_seed = 3;
  ro.truth_mask = false;
  const sim::Renderer renderer(scenario, ro);
  Station st;
  st.surface_up_m = scenario.surface_up_m;
  for (const auto& p : scenario.reservoir) st.shoreline.push_back(p);
  const auto t = scenario.ice.at(2).from + std::chrono::hours(6);
  for (std::size_t k = 0; k < scenario.cameras.size(); ++k) {
    const sim::ScenarioCamera& c = scenario.cameras[k];
    const PipelineCamera pc = TrueCamera(c);
    const AimResult aim =
        AimAtGroundPoint(c.enu, pc.calibration.mount, pc.lens, pc.calibration.LensAt(0.0),
                         {target.x(), target.y(), st.surface_up_m}, 0.06);
    const CameraView truth =
        ViewFromCalibration(c.enu, pc.lens, pc.calibration, aim.pan_deg, aim.tilt_deg, aim.zoom);
    sim::TruePointing tp;
    tp.azimuth_deg = RadToDeg(truth.angles.azimuth_rad);
    tp.depression_deg = RadToDeg(truth.angles.depression_rad);
    tp.roll_deg = RadToDeg(truth.angles.roll_rad);
    tp.zoom = aim.zoom;
    const sim::RenderedFrame f = renderer.Render(c, tp, t);
    st.cameras.push_back(pc);
    st.frames.push_back(
        {static_cast<int>(k), f.image, aim.pan_deg + dpan, aim.tilt_deg + dtilt, aim.zoom});
    st.true_depression_deg.push_back(tp.depression_deg);
  }
  return st;
}

// Distance (m) from p to the ring's nearest side.
double DistanceToShore(const Ring2& ring, const Eigen::Vector2d& p) {
  double best = 1e300;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const Eigen::Vector2d a = ring[i], b = ring[(i + 1) % ring.size()];
    const double t =
        std::clamp((p - a).dot(b - a) / std::max((b - a).squaredNorm(), 1e-12), 0.0, 1.0);
    best = std::min(best, (a + t * (b - a) - p).norm());
  }
  return best;
}

// ReservoirMasks splits the grid into blocks and casts only the nodes near the shoreline; its
// masks must be those of casting every node, in wide and zoomed views, with and without sky.
TEST(StationPipelineSim, ReservoirMasksEqualCastingEveryNode) {
  const sim::Scenario scenario = sim::LoadScenario(kScenario);
  Ring2 surveyed;
  for (const auto& p : scenario.reservoir) surveyed.push_back(p);
  // And the shoreline with a thin spike (12 m long, 1 m wide) out of every side longer than
  // 40 m: detail smaller than a block, which only the clearance rule catches.
  Ring2 spiky;
  for (std::size_t i = 0; i < surveyed.size(); ++i) {
    const Eigen::Vector2d a = surveyed[i], b = surveyed[(i + 1) % surveyed.size()];
    spiky.push_back(a);
    if ((b - a).norm() < 40.0) continue;
    const Eigen::Vector2d u = (b - a).normalized(), mid = 0.5 * (a + b);
    Eigen::Vector2d out(u.y(), -u.x());
    if (PointInRing(surveyed, mid + 0.5 * out)) out = -out;
    spiky.push_back(mid - 0.5 * u);
    spiky.push_back(mid + 12.0 * out - 0.5 * u);
    spiky.push_back(mid + 12.0 * out + 0.5 * u);
    spiky.push_back(mid + 0.5 * u);
  }
  const int step = 4;
  const double margin = 3.0;
  long roi_pixels = 0, land_pixels = 0, neither_pixels = 0;
  for (const Ring2& shore : {surveyed, spiky}) {
    for (const auto& c : scenario.cameras) {
      const PipelineCamera pc = TrueCamera(c);
      for (const double pan : {0.0, 120.0, 240.0}) {
        for (const double tilt : {-1.0, 0.5, 3.0}) {
          for (const double zoom : {0.0, 0.6}) {
            const CameraView view =
                ViewFromCalibration(c.enu, pc.lens, pc.calibration, pan, tilt, zoom);
            cv::Mat1b roi, land;
            ReservoirMasks(view, shore, scenario.surface_up_m, step, margin, &roi, &land);
            const int w = view.intrinsics.width, h = view.intrinsics.height;
            const int gw = (w + step - 1) / step, gh = (h + step - 1) / step;
            cv::Mat1b grid(gh, gw, static_cast<unsigned char>(0));
            for (int r = 0; r < gh; ++r) {
              for (int col = 0; col < gw; ++col) {
                const Eigen::Vector2d px(std::min(col * step + 0.5 * (step - 1), w - 1.0),
                                         std::min(r * step + 0.5 * (step - 1), h - 1.0));
                const GroundHit hit = IntersectSurface(
                    view.center_in_enu, EnuRayFromPixel(view, px), scenario.surface_up_m);
                if (!hit.ok()) continue;
                const Eigen::Vector2d en = hit.point_in_enu.head<2>();
                grid(r, col) = PointInRing(shore, en)                ? 1
                               : DistanceToShore(shore, en) > margin ? 2
                                                                     : 0;
              }
            }
            cv::Mat1b expected;
            cv::resize(grid, expected, roi.size(), 0, 0, cv::INTER_NEAREST);
            const long roi_diff = cv::countNonZero(roi != (expected == 1));
            const long land_diff = cv::countNonZero(land != (expected == 2));
            EXPECT_EQ(roi_diff, 0)
                << c.id << " pan " << pan << " tilt " << tilt << " zoom " << zoom;
            EXPECT_EQ(land_diff, 0)
                << c.id << " pan " << pan << " tilt " << tilt << " zoom " << zoom;
            roi_pixels += cv::countNonZero(roi);
            land_pixels += cv::countNonZero(land);
            neither_pixels += static_cast<long>(roi.total()) - cv::countNonZero(roi | land);
          }
        }
      }
    }
  }
  // The views show all three codes, so the comparison is not between empty masks.
  EXPECT_GT(roi_pixels, 0);
  EXPECT_GT(land_pixels, 0);
  EXPECT_GT(neither_pixels, 0);
}

TEST(StationPipelineSim, FramesWithoutKeyframesAreFittedToTheShoreline) {
  const Station st = RenderStation({0.0, -20.0}, 0.04, -0.06);
  StationPipelineOptions options;  // stereo-refined, frame_shoreline_fit on
  const StationResult with_fit =
      ProcessStation("s", st.frames, st.cameras, st.shoreline, st.surface_up_m, nullptr, options);
  options.frame_shoreline_fit = false;
  const StationResult without =
      ProcessStation("s", st.frames, st.cameras, st.shoreline, st.surface_up_m, nullptr, options);
  ASSERT_EQ(with_fit.cameras.size(), 2u);
  std::printf("refinement stage (both frames' shoreline fits): %.1f ms wall\n",
              1e3 * with_fit.timings.refinement_s);
  for (std::size_t k = 0; k < 2; ++k) {
    SCOPED_TRACE(st.cameras[k].id);
    const StationCameraResult& c = with_fit.cameras[k];
    ASSERT_TRUE(c.shoreline_fit.has_value());
    ASSERT_TRUE(c.shoreline_fit->accepted) << c.shoreline_fit->reason;
    EXPECT_GT(c.absolute_depression_sigma_deg, 0.0);
    EXPECT_EQ(c.depression_correction_deg, 0.0);  // an absolute pose is not corrected
    EXPECT_LT(ErrorOf(st.cameras[k], c).depression_deg, st.cameras[k].error.depression_deg);
    const double err = RadToDeg(c.view.angles.depression_rad) - st.true_depression_deg[k];
    const double err_without =
        RadToDeg(without.cameras[k].view.angles.depression_rad) - st.true_depression_deg[k];
    std::printf(
        "%s: depression error %+.4f deg with the frame's shoreline fit (%d samples), "
        "%+.4f without (stereo correction %+.4f deg)\n",
        st.cameras[k].id.c_str(), err, c.shoreline_fit->samples, err_without,
        without.cameras[k].depression_correction_deg);
    // The reported depression was 0.06 deg off; on snow the fit is ~0.3 px (0.003-0.005 deg)
    // off (shoreline_fit_sim_test). Near stations like this one the anchors do as well; far
    // ones they do not (bench/ACCURACY_NOTES.md finding 16).
    EXPECT_LT(std::abs(err), 0.006);
    EXPECT_FALSE(without.cameras[k].shoreline_fit.has_value());
    EXPECT_EQ(without.cameras[k].absolute_depression_sigma_deg, 0.0);
  }
}

// A frame that does not register (here: a keyframe of noise) starts from its reported pose shifted
// as its station's keyframe was: the keyframe's fit found the calibration 0.08 deg off in azimuth
// at this pose, so the frame is too.
TEST(StationPipelineSim, AFrameThatDoesNotRegisterStartsFromItsKeyframesOffset) {
  const Station st = RenderStation({0.0, -20.0}, 0.0, 0.0);
  KeyframeStore keyframes;
  cv::Mat noise(st.frames[0].image.size(), CV_8U);
  cv::randu(noise, 0, 255);
  for (std::size_t k = 0; k < st.cameras.size(); ++k) {
    const PipelineCamera& c = st.cameras[k];
    const StationFrame& f = st.frames[k];
    const CameraView v =
        ViewFromCalibration(c.center_in_enu, c.lens, c.calibration, f.pan_deg, f.tilt_deg, f.zoom);
    KeyframeStore::Keyframe key;
    key.gray = noise;
    key.land_mask = cv::Mat(noise.size(), CV_8U, cv::Scalar(255));
    key.intrinsics = {v.intrinsics.fx, v.intrinsics.fy, v.intrinsics.cx, v.intrinsics.cy};
    const Pointing reported{RadToDeg(v.angles.azimuth_rad), RadToDeg(v.angles.depression_rad),
                            RadToDeg(v.angles.roll_rad)};
    key.reported_pointing = reported;
    key.pointing = {reported.azimuth_deg + 0.08, reported.depression_deg - 0.03,
                    reported.roll_deg + 0.02};
    keyframes.Set("s", c.id, key);
  }
  StationPipelineOptions options;
  options.frame_shoreline_fit = false;
  options.marker_anchor = false;
  const StationResult shifted = ProcessStation("s", st.frames, st.cameras, st.shoreline,
                                               st.surface_up_m, &keyframes, options);
  options.unregistered_from_keyframe = false;
  const StationResult plain = ProcessStation("s", st.frames, st.cameras, st.shoreline,
                                             st.surface_up_m, &keyframes, options);
  for (std::size_t k = 0; k < st.cameras.size(); ++k) {
    SCOPED_TRACE(st.cameras[k].id);
    const StationCameraResult& c = shifted.cameras[k];
    ASSERT_TRUE(c.refinement.has_value());
    EXPECT_FALSE(c.refinement->accepted);
    const double daz = RadToDeg(c.view.angles.azimuth_rad - c.reported_view.angles.azimuth_rad);
    const double droll = RadToDeg(c.view.angles.roll_rad - c.reported_view.angles.roll_rad);
    EXPECT_NEAR(daz, 0.08, 1e-9);
    EXPECT_NEAR(droll, 0.02, 1e-9);
    const StationCameraResult& p = plain.cameras[k];
    EXPECT_NEAR(RadToDeg(p.view.angles.azimuth_rad - p.reported_view.angles.azimuth_rad), 0.0,
                1e-12);
  }
}

// A keyframe from several captures of one pose whose reported pans differ (the head's per-move
// noise) and with no absolute fit: its pointing is the captures' mean, and so is its reported
// pointing, so a frame that does not register later is not shifted by capture 0's own noise.
TEST(StationPipelineSim, AnUnfittedKeyframeFromSeveralCapturesShiftsNothing) {
  const Station a = RenderStation({0.0, -20.0}, 0.0, 0.0);
  const Station b = RenderStation({0.0, -20.0}, 0.06, 0.0);  // same true view, pan read 0.06 high
  StationPipelineOptions options;
  options.keyframe_shoreline_fit = false;
  options.marker_anchor = false;
  const auto key =
      BuildKeyframe({a.frames[0], b.frames[0]}, a.cameras[0], a.shoreline, a.surface_up_m, options);
  ASSERT_TRUE(key);
  ASSERT_TRUE(key->reported_pointing);
  const CameraView v0 = ViewFromCalibration(a.cameras[0].center_in_enu, a.cameras[0].lens,
                                            a.cameras[0].calibration, a.frames[0].pan_deg,
                                            a.frames[0].tilt_deg, a.frames[0].zoom);
  // Both captures registered: the pointing sits between the two reported pans.
  EXPECT_NEAR(std::remainder(key->pointing.azimuth_deg - RadToDeg(v0.angles.azimuth_rad), 360.0),
              0.03, 0.005);
  EXPECT_NEAR(key->pointing.azimuth_deg, key->reported_pointing->azimuth_deg, 1e-12);
  EXPECT_NEAR(key->pointing.depression_deg, key->reported_pointing->depression_deg, 1e-12);
  EXPECT_NEAR(key->pointing.roll_deg, key->reported_pointing->roll_deg, 1e-12);
}

// A keyframe's shoreline fit is kept only when its residual is small: with a limit below every
// real fit's residual, the fit is reported as not used and the keyframe keeps its captures' pose.
TEST(StationPipelineSim, AKeyframeFitWithALargeResidualIsNotUsed) {
  const Station st = RenderStation({0.0, -20.0}, 0.04, -0.06);
  StationPipelineOptions options;
  options.marker_anchor = false;
  ShorelineFitResult fit;
  const auto fitted =
      BuildKeyframe({st.frames[0]}, st.cameras[0], st.shoreline, st.surface_up_m, options, &fit);
  ASSERT_TRUE(fitted);
  ASSERT_TRUE(fit.accepted) << fit.reason;
  ASSERT_LT(fit.rms_px, options.keyframe_fit_max_rms_px);
  // The fit moved the pose off the reported one (0.06 deg of tilt error).
  ASSERT_TRUE(fitted->reported_pointing);
  EXPECT_GT(std::abs(fitted->pointing.depression_deg - fitted->reported_pointing->depression_deg),
            0.02);
  options.keyframe_fit_max_rms_px = 0.01;
  const auto unfitted =
      BuildKeyframe({st.frames[0]}, st.cameras[0], st.shoreline, st.surface_up_m, options, &fit);
  ASSERT_TRUE(unfitted);
  EXPECT_FALSE(fit.accepted);
  EXPECT_NE(fit.reason.find("keyframe_fit_max_rms_px"), std::string::npos) << fit.reason;
  EXPECT_DOUBLE_EQ(unfitted->pointing.depression_deg, unfitted->reported_pointing->depression_deg);
  EXPECT_DOUBLE_EQ(unfitted->pointing.azimuth_deg, unfitted->reported_pointing->azimuth_deg);
  EXPECT_EQ(unfitted->absolute_depression_sigma_deg, 0.0);
}

// The keyframe's land for the registration stays keyframe_land_margin_deg (in pixels: times fy)
// clear of the shoreline as its reported pose projects it, on top of land_margin_m: that pose is
// off by the head's pointing, and the surface's first rows change with the ice.
TEST(StationPipelineSim, TheKeyframesLandKeepsClearOfTheShorelineByThePointingMargin) {
  const Station st = RenderStation({0.0, -20.0}, 0.04, -0.06);
  const StationFrame& f = st.frames[0];
  const PipelineCamera& cam = st.cameras[0];
  StationPipelineOptions options;
  const CameraView v0 = ViewFromCalibration(cam.center_in_enu, cam.lens, cam.calibration, f.pan_deg,
                                            f.tilt_deg, f.zoom);
  cv::Mat1b cast;
  ReservoirMasks(v0, st.shoreline, st.surface_up_m, options.roi_step_px, options.land_margin_m,
                 nullptr, &cast);
  cv::Mat1f dist;
  cv::distanceTransform(cast, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  const double margin_px = DegToRad(options.keyframe_land_margin_deg) * v0.intrinsics.fy;
  ASSERT_GT(margin_px, 2.0);
  ASSERT_GT(cv::countNonZero(cast & (dist <= margin_px)), 1000) << "land near the shoreline";

  const auto key = BuildKeyframe({f}, cam, st.shoreline, st.surface_up_m, options);
  ASSERT_TRUE(key);
  const cv::Mat1b land = key->land_mask != 0;
  EXPECT_GT(cv::countNonZero(land), cv::countNonZero(cast) / 2);
  EXPECT_EQ(cv::countNonZero(land & (cast == 0)), 0) << "land the cast does not have";
  EXPECT_EQ(cv::countNonZero(land & (dist <= margin_px)), 0) << "land within the margin";

  options.keyframe_land_margin_deg = 0.0;
  const auto plain = BuildKeyframe({f}, cam, st.shoreline, st.surface_up_m, options);
  ASSERT_TRUE(plain);
  EXPECT_EQ(cv::countNonZero((plain->land_mask != 0) != (cast != 0)), 0);
  options.keyframe_land_margin_deg = -0.1;
  EXPECT_THROW(options.Check(), std::invalid_argument);
}

}  // namespace
}  // namespace icewatch::measure
