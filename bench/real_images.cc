#include "bench/real_images.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

namespace icewatch::bench {

namespace {

namespace fs = std::filesystem;

constexpr double kIceFrameMinShare = 0.90;
constexpr double kWaterFrameMaxShare = 0.02;
constexpr double kLabelledMinIou = 0.85;

std::string OptionalString(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.contains(key)) return "";
  if (!j[key].is_string() || j[key].get<std::string>().empty()) {
    throw ManifestError(where + "." + key + ": must be a non-empty string");
  }
  return j[key].get<std::string>();
}

std::string ResolveFile(const fs::path& base, const std::string& rel, const std::string& where) {
  const fs::path p = fs::path(rel).is_absolute() ? fs::path(rel) : base / rel;
  if (!fs::is_regular_file(p)) {
    throw ManifestError(where + ": file " + p.string() + " does not exist");
  }
  return p.lexically_normal().string();
}

RealFrame ParseFrame(const nlohmann::json& j, const fs::path& base, const std::string& where) {
  if (!j.is_object()) throw ManifestError(where + ": must be an object");
  RealFrame f;
  f.name = OptionalString(j, "name", where);
  if (f.name.empty()) throw ManifestError(where + ".name: missing");
  const std::string image = OptionalString(j, "image", where);
  const std::string roi = OptionalString(j, "roi", where);
  if (image.empty()) throw ManifestError(where + ".image: missing");
  if (roi.empty()) throw ManifestError(where + ".roi: missing");
  f.image_path = ResolveFile(base, image, where + ".image");
  f.roi_path = ResolveFile(base, roi, where + ".roi");
  if (const std::string label = OptionalString(j, "label", where); !label.empty()) {
    f.label_path = ResolveFile(base, label, where + ".label");
  }
  if (const std::string ref = OptionalString(j, "reference", where); !ref.empty()) {
    f.reference_path = ResolveFile(base, ref, where + ".reference");
  }
  f.expect = OptionalString(j, "expect", where);
  if (!f.expect.empty() && f.expect != "ice" && f.expect != "water") {
    throw ManifestError(where + ".expect: must be \"ice\" or \"water\", got \"" + f.expect + "\"");
  }
  if (f.expect.empty() && f.label_path.empty() && f.reference_path.empty()) {
    throw ManifestError(where + ": needs a \"label\", an \"expect\" or a \"reference\"");
  }
  f.note = OptionalString(j, "note", where);
  return f;
}

cv::Mat ReadOrThrow(const std::string& path, int flags, const std::string& what) {
  cv::Mat m = cv::imread(path, flags);
  if (m.empty()) throw ManifestError(what + " " + path + ": cannot read image");
  return m;
}

}  // namespace

std::vector<RealFrame> LoadRealImageManifest(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ManifestError(path + ": cannot open");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw ManifestError(path + ": not valid JSON: " + e.what());
  }
  if (!j.is_object() || j.value("format", "") != "icewatch-real-images/1") {
    throw ManifestError(path + ".format: must be \"icewatch-real-images/1\"");
  }
  fs::path base = fs::path(path).parent_path();
  if (j.contains("base")) {
    if (!j["base"].is_string()) throw ManifestError(path + ".base: must be a string");
    base /= j["base"].get<std::string>();
  }
  if (!j.contains("frames") || !j["frames"].is_array() || j["frames"].empty()) {
    throw ManifestError(path + ".frames: must be a non-empty array");
  }
  std::vector<RealFrame> frames;
  std::set<std::string> names;
  for (size_t i = 0; i < j["frames"].size(); ++i) {
    const std::string where = path + ".frames[" + std::to_string(i) + "]";
    RealFrame f = ParseFrame(j["frames"][i], base, where);
    if (!names.insert(f.name).second) {
      throw ManifestError(where + ".name: \"" + f.name + "\" repeats an earlier frame");
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

RealImagesReport RunRealImages(const std::vector<RealFrame>& frames, const SegmentFn& segment) {
  RealImagesReport report;
  double iou_sum = 0.0;
  int labelled = 0;
  for (const RealFrame& f : frames) {
    const cv::Mat image = ReadOrThrow(f.image_path, cv::IMREAD_COLOR, f.name + ": image");
    cv::Mat1b roi = ReadOrThrow(f.roi_path, cv::IMREAD_GRAYSCALE, f.name + ": roi");
    if (roi.size() != image.size()) {
      throw ManifestError(f.name + ": roi " + f.roi_path + " is not the image's size");
    }
    roi = roi != 0;
    RealFrameResult r;
    r.name = f.name;
    r.expect = f.expect;
    r.note = f.note;
    const measure::SegmentationResult seg = segment(image, roi);
    r.decision = seg.stats.decision;
    r.image = image;
    r.mask = seg.mask;
    r.roi = roi;
    r.roi_pixels = cv::countNonZero(roi);
    const long ice = cv::countNonZero((seg.mask == measure::kSegIce) & roi);
    const long water = cv::countNonZero((seg.mask == measure::kSegWater) & roi);
    const double n = std::max<long>(1, r.roi_pixels);
    r.ice_share = static_cast<double>(ice) / n;
    r.undecided_share = static_cast<double>(r.roi_pixels - ice - water) / n;
    bool pass = true;
    if (f.expect == "ice") pass = pass && r.ice_share >= kIceFrameMinShare;
    if (f.expect == "water") pass = pass && r.ice_share <= kWaterFrameMaxShare;
    if (!f.label_path.empty()) {
      const cv::Mat1b label = ReadOrThrow(f.label_path, cv::IMREAD_GRAYSCALE, f.name + ": label");
      if (label.size() != image.size()) {
        throw ManifestError(f.name + ": label " + f.label_path + " is not the image's size");
      }
      const cv::Mat1b valid = label != 0;
      r.labelled = true;
      r.ice_iou = measure::LabelIoU(seg.mask, label, measure::kSegIce, 2, valid);
      const long label_ice = cv::countNonZero(label == 2);
      r.label_ice_share = static_cast<double>(label_ice) / std::max(1, cv::countNonZero(valid));
      pass = pass && *r.ice_iou >= kLabelledMinIou;
      iou_sum += *r.ice_iou;
      ++labelled;
    }
    if (!f.reference_path.empty()) {
      const cv::Mat1b ref =
          ReadOrThrow(f.reference_path, cv::IMREAD_GRAYSCALE, f.name + ": reference");
      if (ref.size() != image.size()) {
        throw ManifestError(f.name + ": reference " + f.reference_path +
                            " is not the image's size");
      }
      r.reference_agreement = measure::MaskAgreement(seg.mask, ref);
    }
    r.judged = !f.expect.empty() || !f.label_path.empty();
    r.pass = r.judged && pass;
    report.judged += r.judged ? 1 : 0;
    report.passed += r.pass ? 1 : 0;
    report.frames.push_back(std::move(r));
  }
  report.mean_labelled_iou = labelled > 0 ? iou_sum / labelled : 0.0;
  return report;
}

std::string RealImagesTable(const RealImagesReport& report) {
  std::ostringstream out;
  char line[512];
  std::snprintf(line, sizeof(line), "%-34s %-6s %7s %7s %7s %8s %5s  %s\n", "frame", "expect",
                "ice %", "undec %", "IoU", "ref agr", "pass", "decision");
  out << line;
  for (const RealFrameResult& r : report.frames) {
    const std::string expect = !r.expect.empty() ? r.expect : (r.labelled ? "label" : "ref");
    const std::string iou = r.ice_iou ? std::to_string(*r.ice_iou).substr(0, 5) : "-";
    const std::string ref =
        r.reference_agreement ? std::to_string(*r.reference_agreement).substr(0, 5) : "-";
    std::snprintf(line, sizeof(line), "%-34s %-6s %7.1f %7.1f %7s %8s %5s  %s\n", r.name.c_str(),
                  expect.c_str(), 100.0 * r.ice_share, 100.0 * r.undecided_share, iou.c_str(),
                  ref.c_str(), !r.judged ? "-" : (r.pass ? "yes" : "NO"), r.decision.c_str());
    out << line;
  }
  std::snprintf(line, sizeof(line),
                "%d of %d judged frames meet their target (ice >= 90 %%, water <= 2 %%, IoU >= "
                "0.85); mean labelled ice IoU %.3f\n",
                report.passed, report.judged, report.mean_labelled_iou);
  out << line;
  return out.str();
}

nlohmann::json RealImagesJson(const RealImagesReport& report) {
  nlohmann::json frames = nlohmann::json::array();
  for (const RealFrameResult& r : report.frames) {
    nlohmann::json j;
    j["name"] = r.name;
    j["expect"] = r.expect.empty() ? nlohmann::json() : nlohmann::json(r.expect);
    j["decision"] = r.decision;
    j["roi_pixels"] = r.roi_pixels;
    j["ice_share"] = r.ice_share;
    j["undecided_share"] = r.undecided_share;
    j["ice_iou"] = r.ice_iou ? nlohmann::json(*r.ice_iou) : nlohmann::json();
    j["label_ice_share"] =
        r.label_ice_share ? nlohmann::json(*r.label_ice_share) : nlohmann::json();
    j["reference_agreement"] =
        r.reference_agreement ? nlohmann::json(*r.reference_agreement) : nlohmann::json();
    j["pass"] = r.judged ? nlohmann::json(r.pass) : nlohmann::json();
    if (!r.note.empty()) j["note"] = r.note;
    frames.push_back(j);
  }
  return {{"format", "icewatch-real-images-report/1"},
          {"frames", frames},
          {"passed", report.passed},
          {"judged", report.judged},
          {"mean_labelled_ice_iou", report.mean_labelled_iou}};
}

cv::Mat RealFrameOverlay(const RealFrameResult& result, int max_width) {
  const cv::Mat& frame_bgr = result.image;
  cv::Mat out = frame_bgr.clone();
  cv::Mat blended;
  cv::addWeighted(frame_bgr, 0.55, cv::Mat(frame_bgr.size(), CV_8UC3, cv::Scalar(255, 0, 255)),
                  0.45, 0, blended);
  blended.copyTo(out, result.mask == measure::kSegIce);
  cv::addWeighted(frame_bgr, 0.75, cv::Mat(frame_bgr.size(), CV_8UC3, cv::Scalar(255, 128, 0)),
                  0.25, 0, blended);
  blended.copyTo(out, result.mask == measure::kSegWater);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(result.roi.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  const int thick = std::max(1, frame_bgr.cols / 640);
  cv::drawContours(out, contours, -1, cv::Scalar(0, 230, 255), thick);
  if (max_width > 0 && out.cols > max_width) {
    const double s = static_cast<double>(max_width) / out.cols;
    cv::resize(out, out, cv::Size(), s, s, cv::INTER_AREA);
  }
  return out;
}

}  // namespace icewatch::bench
