// CPU time per call of SegmentIce and of registration (EstimateImageMotion +
// MotionToPoseCorrection) on 1080p frames rendered by the sim renderer, single thread, plus the
// accuracy of each call (registration error against the known pointing change, ice IoU against
// the renderer's truth) so before/after runs compare speed and numerics together.
// usage: refine_speed [scenario.json] [N] [all|seg|reg]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "bench/thread_cpu.h"
#include "measure/registration.h"
#include "measure/segmentation.h"
#include "sim/renderer.h"
#include "sim/scenario.h"

namespace {

namespace measure = icewatch::measure;
namespace sim = icewatch::sim;

using icewatch::bench::ThreadCpuMs;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct RegCase {
  int camera;
  double zoom, dpan, dtilt, droll;
};

}  // namespace

int main(int argc, char** argv) {
  const std::string path =
      argc > 1 ? argv[1] : std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json";
  const int n = argc > 2 ? std::max(1, std::atoi(argv[2])) : 5;
  const std::string only = argc > 3 ? argv[3] : "all";
  cv::setNumThreads(1);
  const sim::Scenario s = sim::LoadScenario(path);
  sim::RenderOptions ro;
  ro.noise_seed = 5;
  const sim::Renderer renderer(s, ro);
  std::printf("refine_speed: %s, %d runs, thread CPU ms per call (median)\n", s.name.c_str(), n);

  // Registration: the registration_sim_test stations plus larger motions.
  const std::vector<RegCase> cases = {{0, 0.25, 0.06, -0.035, 0.0},
                                      {1, 0.5, -0.04, 0.025, 0.01},
                                      {0, 0.0, 0.3, 0.2, -0.05},
                                      {1, 0.25, -0.2, -0.15, 0.03}};
  std::vector<double> all_reg;
  for (const RegCase& c : cases) {
    if (only == "seg") break;
    const auto& cam = s.cameras.at(static_cast<size_t>(c.camera));
    const Eigen::Vector2d d = -cam.enu.head<2>();
    sim::TruePointing key_true;
    key_true.azimuth_deg = std::atan2(d.x(), d.y()) * 180.0 / M_PI;
    key_true.depression_deg =
        std::atan2(cam.enu.z() - s.surface_up_m, 1.6 * d.norm()) * 180.0 / M_PI;
    key_true.roll_deg = cam.truth.roll_deg;
    key_true.zoom = c.zoom;
    sim::TruePointing frame_true = key_true;
    frame_true.azimuth_deg += c.dpan;
    frame_true.depression_deg += c.dtilt;
    frame_true.roll_deg += c.droll;
    const auto t = s.ice.at(2).from + std::chrono::hours(12);
    const auto key = renderer.Render(cam, key_true, t);
    const auto frame = renderer.Render(cam, frame_true, t + std::chrono::seconds(40));
    cv::Mat kg, fg;
    cv::cvtColor(key.image, kg, cv::COLOR_BGR2GRAY);
    cv::cvtColor(frame.image, fg, cv::COLOR_BGR2GRAY);
    cv::Mat1b land = key.truth_mask == sim::kMaskLand;
    cv::erode(land, land, cv::Mat(), cv::Point(-1, -1), 4);
    const auto k = sim::TrueIntrinsicsAt(cam, c.zoom);
    const measure::PinholeIntrinsics pin{k.f_px, k.f_px, k.cx, k.cy};
    const measure::Pointing kp{key_true.azimuth_deg, key_true.depression_deg, key_true.roll_deg};
    std::vector<double> ms;
    measure::PoseCorrection corr;
    for (int i = 0; i < n; ++i) {
      const double c0 = ThreadCpuMs();
      const measure::ImageMotion m = measure::EstimateImageMotion(kg, fg, land, pin);
      corr = measure::MotionToPoseCorrection(m, pin, kp, kp);
      ms.push_back(ThreadCpuMs() - c0);
    }
    all_reg.push_back(Median(ms));
    std::printf(
        "registration cam %d zoom %.2f d(%.3f %.3f %.3f) land %4.1f%%: %7.1f ms  %s %s err "
        "pan %.4f tilt %.4f roll %.4f mdeg q %.3f\n",
        c.camera, c.zoom, c.dpan, c.dtilt, c.droll, 100.0 * cv::countNonZero(land) / land.total(),
        Median(ms), corr.accepted ? "ok" : corr.reason.c_str(), corr.motion.method.c_str(),
        1e3 * (corr.dpan_deg - c.dpan), 1e3 * (corr.dtilt_deg - c.dtilt),
        1e3 * (corr.droll_deg - c.droll), corr.quality);
  }
  if (!all_reg.empty()) std::printf("registration median over cases: %.1f ms\n", Median(all_reg));

  // Segmentation: each camera towards the reservoir centre, every ice epoch.
  std::vector<double> split_ms, one_ms;
  for (size_t ei = 0; ei < s.ice.size() && only != "reg"; ++ei) {
    for (const auto& cam : s.cameras) {
      const Eigen::Vector2d d = -cam.enu.head<2>();
      sim::TruePointing p;
      p.azimuth_deg = std::atan2(d.x(), d.y()) * 180.0 / M_PI;
      p.depression_deg = std::atan2(cam.enu.z() - s.surface_up_m, d.norm()) * 180.0 / M_PI;
      p.zoom = 0.0;
      const auto f = renderer.Render(cam, p, s.ice[ei].from + std::chrono::hours(12));
      const cv::Mat1b roi = (f.truth_mask == sim::kMaskWater) | (f.truth_mask == sim::kMaskIce);
      std::vector<double> ms;
      measure::SegmentationResult seg;
      for (int i = 0; i < n; ++i) {
        const double c0 = ThreadCpuMs();
        seg = measure::SegmentIce(f.image, roi);
        ms.push_back(ThreadCpuMs() - c0);
      }
      const cv::Mat1b truth = f.truth_mask;
      const double iou = measure::LabelIoU(seg.mask, truth, measure::kSegIce, sim::kMaskIce, roi);
      (seg.stats.split ? split_ms : one_ms).push_back(Median(ms));
      std::printf("segmentation epoch %zu %s: %6.1f ms  split %d ice %.4f IoU %.4f (%s)\n", ei,
                  cam.id.c_str(), Median(ms), seg.stats.split ? 1 : 0, seg.stats.ice_fraction,
                  iou, seg.stats.decision.c_str());
    }
  }
  if (!split_ms.empty()) std::printf("segmentation two-class median: %.1f ms\n", Median(split_ms));
  if (!one_ms.empty()) std::printf("segmentation one-class median: %.1f ms\n", Median(one_ms));
  return 0;
}
