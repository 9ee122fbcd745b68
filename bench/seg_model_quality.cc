// The learned segmentation (measure/seg_model.h) against the classical one (SegmentIce) on random
// rendered frames (bench/seg_frames.h) drawn with a seed the model's training data did not use.
// The ROI is the truth reservoir surface. Prints per frame class the median and minimum ice IoU
// of both (frames with ice) or their mean ice share (open water), and the model's undecided share,
// first per appearance class, then per ice look (the class's first part: "snow dull", "grey ice
// wet", "open water", ...), which pools the classes of a small run.
// usage: seg_model_quality --model F.onnx [--frames-per-epoch N] [--seed S] [--json OUT]
//                          [scenario.json ...]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/seg_frames.h"
#include "bench/thread_cpu.h"
#include "measure/seg_model.h"
#include "measure/segmentation.h"

namespace {

namespace measure = icewatch::measure;
namespace sim = icewatch::sim;
using icewatch::bench::ThreadCpuMs;

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? NAN : s / static_cast<double>(v.size());
}

struct Scores {
  std::vector<double> iou, ice_share, ms;
};

}  // namespace

int main(int argc, char** argv) {
  icewatch::bench::SegFrameOptions fo;
  fo.seed = 1001;
  fo.frames_per_epoch = 8;
  std::string model_path, json_out;
  std::vector<std::string> scenarios;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--model" && has_value) {
      model_path = argv[++i];
    } else if (a == "--frames-per-epoch" && has_value) {
      fo.frames_per_epoch = std::stoi(argv[++i]);
    } else if (a == "--seed" && has_value) {
      fo.seed = static_cast<unsigned>(std::stoul(argv[++i]));
    } else if (a == "--json" && has_value) {
      json_out = argv[++i];
    } else if (!a.empty() && a[0] != '-') {
      scenarios.push_back(a);
    } else {
      model_path.clear();
      break;
    }
  }
  if (model_path.empty()) {
    std::fprintf(stderr,
                 "usage: seg_model_quality --model F.onnx [--frames-per-epoch N] "
                 "[--seed S] [--json OUT] [scenario.json ...]\n");
    return 2;
  }
  if (scenarios.empty()) {
    scenarios.push_back(std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json");
  }
  cv::setNumThreads(1);
  const cv::dnn::Net net = measure::LoadSegModel(model_path);
  std::map<std::string, Scores> model, classical;
  std::map<std::string, std::vector<double>> undecided;
  nlohmann::json frames = nlohmann::json::array();
  for (const auto& path : scenarios) {
    icewatch::bench::ForEachSegFrame(path, fo, [&](const icewatch::bench::SegFrame& sf) {
      const cv::Mat1b truth = sf.frame->truth_mask;
      const cv::Mat1b roi = (truth == sim::kMaskWater) | (truth == sim::kMaskIce);
      const std::string full = sf.meta["class"];
      nlohmann::json j = sf.meta;
      for (int which = 0; which < 2; ++which) {
        const double c0 = ThreadCpuMs();
        const measure::SegmentationResult seg =
            which == 0 ? measure::RunSegModel(net, sf.frame->image, roi)
                       : measure::SegmentIce(sf.frame->image, roi);
        const double ms = ThreadCpuMs() - c0;
        const double iou = measure::LabelIoU(seg.mask, truth, measure::kSegIce, sim::kMaskIce, roi);
        for (const std::string& cls : {full, "* " + full.substr(0, full.find(','))}) {
          Scores& s = (which == 0 ? model : classical)[cls];
          s.iou.push_back(iou);
          s.ice_share.push_back(seg.stats.ice_fraction);
          s.ms.push_back(ms);
        }
        const char* key = which == 0 ? "model" : "classical";
        j[key] = {{"ice_iou", iou},
                  {"ice_fraction", seg.stats.ice_fraction},
                  {"undecided_share", static_cast<double>(seg.stats.undecided_pixels) /
                                          std::max(1L, seg.stats.roi_pixels)},
                  {"decision", seg.stats.decision},
                  {"cpu_ms", ms}};
        if (which == 0) {
          for (const std::string& cls : {full, "* " + full.substr(0, full.find(','))}) {
            undecided[cls].push_back(static_cast<double>(seg.stats.undecided_pixels) /
                                     std::max(1L, seg.stats.roi_pixels));
          }
        }
      }
      frames.push_back(j);
    });
  }
  std::printf(
      "seg_model_quality: %s vs SegmentIce, seed %u, %d frames per epoch drawn, ROI = "
      "truth reservoir surface, 1 thread\n",
      model_path.c_str(), fo.seed, fo.frames_per_epoch);
  std::printf("(rows starting with '*' pool the classes of one ice look)\n");
  std::printf("%-22s %6s | %-26s | %-26s | %9s | %8s %8s\n", "class", "frames",
              "model IoU median / min", "classical IoU median / min", "undecided", "model ms",
              "class ms");
  nlohmann::json summary = nlohmann::json::array();
  for (const auto& [cls, m] : model) {
    const Scores& c = classical[cls];
    const bool open = cls.find("open water") != std::string::npos;
    char mcol[64], ccol[64];
    if (open) {  // IoU is 0 or 1 there: the mean ice share says more
      std::snprintf(mcol, sizeof(mcol), "ice share mean %.4f", Mean(m.ice_share));
      std::snprintf(ccol, sizeof(ccol), "ice share mean %.4f", Mean(c.ice_share));
    } else {
      std::snprintf(mcol, sizeof(mcol), "%.3f / %.3f", Median(m.iou),
                    *std::min_element(m.iou.begin(), m.iou.end()));
      std::snprintf(ccol, sizeof(ccol), "%.3f / %.3f", Median(c.iou),
                    *std::min_element(c.iou.begin(), c.iou.end()));
    }
    std::printf("%-22s %6zu | %-26s | %-26s | %8.2f%% | %8.1f %8.1f\n", cls.c_str(), m.iou.size(),
                mcol, ccol, 100.0 * Mean(undecided[cls]), Median(m.ms), Median(c.ms));
    summary.push_back({{"class", cls},
                       {"frames", m.iou.size()},
                       {"model_iou_median", Median(m.iou)},
                       {"classical_iou_median", Median(c.iou)},
                       {"model_ice_share_mean", Mean(m.ice_share)},
                       {"classical_ice_share_mean", Mean(c.ice_share)},
                       {"model_undecided_share_mean", Mean(undecided[cls])}});
  }
  if (!json_out.empty()) {
    std::ofstream out(json_out);
    out << nlohmann::json{{"model", model_path},
                          {"seed", fo.seed},
                          {"classes", summary},
                          {"frames", frames}}
               .dump(1)
        << "\n";
    if (!out) {
      std::fprintf(stderr, "seg_model_quality: cannot write %s\n", json_out.c_str());
      return 1;
    }
  }
  return 0;
}
