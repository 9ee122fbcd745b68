// icewatch measure-image: segment ice/water in one real frame (no camera geometry) and print
// JSON; optionally write the label mask, an overlay, and compare with a reference label mask.
#include <cstdio>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>
#include <string>

#include "measure/ice_edge.h"
#include "measure/seg_model.h"
#include "measure/segmentation.h"
#include "tools/common/args.h"
#include "tools/icewatch/commands.h"

namespace icewatch::cli {

namespace {

constexpr const char* kUsage =
    "usage: icewatch measure-image --image F [--roi MASK.png] [--mask-out M.png]\n"
    "                              [--overlay-out O.png|.jpg] [--overlay-width N]\n"
    "                              [--compare REF.png] [--model FILE.onnx]\n"
    "  Segments ice/water inside the ROI (255 = water surface; default: whole frame).\n"
    "  The mask written has 0 = outside ROI/undecided, 1 = water, 2 = ice. --compare takes a\n"
    "  mask with the same codes and reports the agreement on pixels both decide.\n"
    "  --model runs the learned segmentation (e.g. models/ice_seg_small.onnx) instead of the\n"
    "  classical one; pixels it leaves undecided are 0 in the mask.\n";

cv::Mat ReadImage(const std::string& path, int flags, const char* arg) {
  cv::Mat img = cv::imread(path, flags);
  if (img.empty()) {
    throw tools::UsageError(std::string("--") + arg + " " + path +
                            ": cannot read image (missing or not an image)");
  }
  return img;
}

void WriteImage(const std::string& path, const cv::Mat& img, const char* arg) {
  std::vector<int> params;
  const std::string lower = path.size() >= 4 ? path.substr(path.size() - 4) : path;
  if (lower == ".jpg" || lower == "jpeg") params = {cv::IMWRITE_JPEG_QUALITY, 80};
  bool ok = false;
  try {
    ok = cv::imwrite(path, img, params);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) throw std::runtime_error(std::string("--") + arg + " " + path + ": cannot write image");
}

cv::Mat MakeOverlay(const cv::Mat& frame, const cv::Mat1b& roi, const cv::Mat1b& mask,
                    const std::vector<measure::EdgePolyline>& edges, int width) {
  cv::Mat out = frame.clone();
  cv::Mat tint(frame.size(), CV_8UC3, cv::Scalar(255, 0, 255));  // magenta ice
  cv::Mat blended;
  cv::addWeighted(frame, 0.55, tint, 0.45, 0, blended);
  blended.copyTo(out, mask == measure::kSegIce);
  cv::Mat water_tint(frame.size(), CV_8UC3, cv::Scalar(255, 128, 0));
  cv::addWeighted(frame, 0.8, water_tint, 0.2, 0, blended);
  blended.copyTo(out, mask == measure::kSegWater);
  const double s = width > 0 && width < frame.cols ? static_cast<double>(width) / frame.cols : 1.0;
  if (s < 1.0) cv::resize(out, out, cv::Size(), s, s, cv::INTER_AREA);
  const int thick = std::max(1, static_cast<int>(std::lround(2 * std::max(s, 0.5))));
  if (!roi.empty()) {
    cv::Mat1b roi_s;
    cv::resize(roi, roi_s, out.size(), 0, 0, cv::INTER_NEAREST);
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(roi_s, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    cv::drawContours(out, contours, -1, cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
  }
  for (const auto& pl : edges) {
    std::vector<cv::Point> pts;
    for (const auto& p : pl.points)
      pts.emplace_back(cv::Point(static_cast<int>(std::lround(p.x * s)),
                                 static_cast<int>(std::lround(p.y * s))));
    cv::polylines(out, pts, false, cv::Scalar(0, 0, 255), thick, cv::LINE_AA);
  }
  return out;
}

}  // namespace

int RunMeasureImage(const Argv& argv) {
  const tools::Args args(argv, {"help"});
  if (args.HelpRequested()) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  args.RejectUnknown(
      {"help", "image", "roi", "mask-out", "overlay-out", "overlay-width", "compare", "model"});
  const std::string image_path = args.Str("image");
  const cv::Mat frame = ReadImage(image_path, cv::IMREAD_COLOR, "image");
  cv::Mat1b roi;
  if (auto roi_path = args.OptStr("roi")) {
    roi = ReadImage(*roi_path, cv::IMREAD_GRAYSCALE, "roi");
    if (roi.size() != frame.size()) {
      throw tools::UsageError("--roi " + *roi_path + ": size " + std::to_string(roi.cols) + "x" +
                              std::to_string(roi.rows) + " differs from the image's " +
                              std::to_string(frame.cols) + "x" + std::to_string(frame.rows));
    }
  }
  const long overlay_width = args.Int("overlay-width", 0);
  if (overlay_width < 0) throw tools::UsageError("--overlay-width must be >= 0");

  const std::optional<std::string> model_path = args.OptStr("model");
  const measure::SegmentationResult seg =
      model_path ? measure::RunSegModel(measure::LoadSegModel(*model_path), frame, roi)
                 : measure::SegmentIce(frame, roi);
  cv::Mat gray;
  cv::cvtColor(frame, gray, cv::COLOR_BGR2GRAY);
  const auto edges = measure::ExtractIceEdge(seg.mask, gray);

  nlohmann::json j;
  const auto& st = seg.stats;
  j["image"] = image_path;
  j["width"] = frame.cols;
  j["height"] = frame.rows;
  j["ice_fraction"] = st.ice_fraction;
  j["ice_pixels"] = st.ice_pixels;
  j["water_pixels"] = st.water_pixels;
  j["roi_pixels"] = st.roi_pixels;
  j["undecided_pixels"] = st.undecided_pixels;
  j["two_classes"] = st.split;
  j["segmentation"] = model_path ? "model" : "classical";
  if (model_path) j["model"] = *model_path;
  j["decision"] = st.decision;
  j["ice_mean_l"] = st.ice_mean_l;
  j["water_mean_l"] = st.water_mean_l;
  j["separation"] = st.fisher;
  size_t n_points = 0;
  double conf = 0;
  for (const auto& pl : edges) {
    n_points += pl.points.size();
    for (double c : pl.confidence) conf += c;
  }
  j["edge_polylines"] = edges.size();
  j["edge_points"] = n_points;
  j["edge_mean_confidence"] = n_points ? conf / static_cast<double>(n_points) : 0.0;
  j["segmentation_ms"] = st.seconds * 1e3;

  if (auto ref_path = args.OptStr("compare")) {
    cv::Mat1b ref = ReadImage(*ref_path, cv::IMREAD_GRAYSCALE, "compare");
    if (ref.size() != frame.size()) {
      throw tools::UsageError("--compare " + *ref_path + ": size differs from the image's");
    }
    double max_v = 0;
    cv::minMaxLoc(ref, nullptr, &max_v);
    if (max_v > 2) throw tools::UsageError("--compare " + *ref_path + ": values must be 0, 1, 2");
    nlohmann::json c;
    c["file"] = *ref_path;
    c["agreement"] = measure::MaskAgreement(seg.mask, ref);
    cv::Mat1b both = (seg.mask != 0) & (ref != 0);
    c["ice_iou"] = measure::LabelIoU(seg.mask, ref, measure::kSegIce, measure::kSegIce, both);
    c["water_iou"] = measure::LabelIoU(seg.mask, ref, measure::kSegWater, measure::kSegWater, both);
    const long ref_ice = cv::countNonZero(ref == measure::kSegIce);
    const long ref_dec = cv::countNonZero(ref != 0);
    c["reference_ice_fraction"] = ref_dec ? static_cast<double>(ref_ice) / ref_dec : 0.0;
    j["compare"] = c;
  }
  if (auto p = args.OptStr("mask-out")) WriteImage(*p, seg.mask, "mask-out");
  if (auto p = args.OptStr("overlay-out")) {
    WriteImage(*p, MakeOverlay(frame, roi, seg.mask, edges, static_cast<int>(overlay_width)),
               "overlay-out");
  }
  std::printf("%s\n", j.dump(2).c_str());
  return 0;
}

}  // namespace icewatch::cli
