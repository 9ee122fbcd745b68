// Training data for the learned segmentation (issue 18, tools/segnet/train.py): frames of one or
// more scenarios drawn by bench/seg_frames.h (random pointings, zooms, appearances and surfaces
// over the ice epochs), written downscaled to the model's work resolution with the renderer's
// truth as a label.
//
// Output, per kept frame k of scenario s: DIR/<s>_<k>.png (BGR, work_width wide) and
// DIR/<s>_<k>_label.png (CV_8U: 0 outside the reservoir surface, 1 water, 2 ice; the codes of
// ../shared/ice-images/*_label.png), and one JSON line per frame in DIR/index.jsonl.
// A work pixel is inside when over half of its area is water or ice, and is ice when ice covers
// more of it than water does.
//
// usage: seg_dataset --out DIR [--frames-per-epoch N] [--seed S] [--work-width W]
//                    [--surface-swap P] [scenario.json ...]
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "bench/seg_frames.h"
#include "bench/thread_cpu.h"

namespace {

namespace sim = icewatch::sim;

// The truth mask at the output size: 0 outside, 1 water, 2 ice (see the file comment).
cv::Mat1b DownscaleLabel(const cv::Mat1b& truth, cv::Size size) {
  cv::Mat1f ice, water;
  cv::Mat1b(truth == sim::kMaskIce).convertTo(ice, CV_32F, 1.0 / 255.0);
  cv::Mat1b(truth == sim::kMaskWater).convertTo(water, CV_32F, 1.0 / 255.0);
  cv::resize(ice, ice, size, 0, 0, cv::INTER_AREA);
  cv::resize(water, water, size, 0, 0, cv::INTER_AREA);
  cv::Mat1b label(size, 0);
  for (int r = 0; r < size.height; ++r) {
    for (int c = 0; c < size.width; ++c) {
      const float i = ice(r, c), w = water(r, c);
      if (i + w > 0.5f) label(r, c) = i > w ? 2 : 1;
    }
  }
  return label;
}

int Usage() {
  std::fprintf(stderr,
               "usage: seg_dataset --out DIR [--frames-per-epoch N] [--seed S] [--work-width W]\n"
               "                   [--surface-swap P] [scenario.json ...]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  icewatch::bench::SegFrameOptions fo;
  std::string out_dir;
  std::vector<std::string> scenarios;
  int work_width = 480;  // output width in pixels (the model's work resolution)
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--out" && has_value) {
      out_dir = argv[++i];
    } else if (a == "--frames-per-epoch" && has_value) {
      fo.frames_per_epoch = std::stoi(argv[++i]);
    } else if (a == "--seed" && has_value) {
      fo.seed = static_cast<unsigned>(std::stoul(argv[++i]));
    } else if (a == "--work-width" && has_value) {
      work_width = std::stoi(argv[++i]);
    } else if (a == "--surface-swap" && has_value) {
      fo.surface_swap = std::stod(argv[++i]);
    } else if (!a.empty() && a[0] != '-') {
      scenarios.push_back(a);
    } else {
      return Usage();
    }
  }
  if (out_dir.empty()) return Usage();
  if (fo.frames_per_epoch < 1 || work_width < 32 || fo.surface_swap < 0 || fo.surface_swap > 1) {
    std::fprintf(stderr,
                 "seg_dataset: needs --frames-per-epoch >= 1, --work-width >= 32, "
                 "--surface-swap in [0, 1]\n");
    return 2;
  }
  if (scenarios.empty()) {
    scenarios.push_back(std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json");
  }
  cv::setNumThreads(1);
  std::filesystem::create_directories(out_dir);
  std::ofstream index(out_dir + "/index.jsonl");
  if (!index) {
    std::fprintf(stderr, "seg_dataset: cannot write %s/index.jsonl\n", out_dir.c_str());
    return 1;
  }
  int written = 0, skipped = 0;
  bool write_failed = false;
  const double c0 = icewatch::bench::ThreadCpuMs();
  for (const std::string& path : scenarios) {
    skipped += icewatch::bench::ForEachSegFrame(path, fo, [&](const icewatch::bench::SegFrame& sf) {
      if (write_failed) return;
      const cv::Mat& img = sf.frame->image;
      const cv::Size size(work_width, static_cast<int>(std::lround(static_cast<double>(work_width) *
                                                                   img.rows / img.cols)));
      cv::Mat small;
      cv::resize(img, small, size, 0, 0, cv::INTER_AREA);
      const cv::Mat1b label = DownscaleLabel(sf.frame->truth_mask, size);
      char num[16];
      std::snprintf(num, sizeof(num), "_%05d", sf.index);
      const std::string base = sf.scenario + num;
      if (!cv::imwrite(out_dir + "/" + base + ".png", small) ||
          !cv::imwrite(out_dir + "/" + base + "_label.png", label)) {
        std::fprintf(stderr, "seg_dataset: cannot write %s/%s.png\n", out_dir.c_str(),
                     base.c_str());
        write_failed = true;
        return;
      }
      nlohmann::json j = sf.meta;
      j["image"] = base + ".png";
      j["label"] = base + "_label.png";
      index << j.dump() << "\n";
      ++written;
    });
    if (write_failed) return 1;
  }
  std::printf(
      "seg_dataset: %d frames written to %s (%d skipped: reservoir under %.0f %% of the "
      "frame), %.1f s CPU\n",
      written, out_dir.c_str(), skipped, 100.0 * fo.min_roi_share,
      (icewatch::bench::ThreadCpuMs() - c0) * 1e-3);
  return index ? 0 : 1;
}
