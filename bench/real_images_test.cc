#include "bench/real_images.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tests/command_testing.h"

namespace icewatch::bench {
namespace {

namespace fs = std::filesystem;

class RealImagesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() /
        ("real_images_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "img");
    // A 40x20 frame: left half bright, right half dark; the ROI is all but the top 4 rows.
    cv::Mat frame(20, 40, CV_8UC3, cv::Scalar(60, 60, 60));
    frame(cv::Rect(0, 0, 20, 20)).setTo(cv::Scalar(220, 220, 220));
    cv::imwrite((dir_ / "img/f.png").string(), frame);
    cv::Mat1b roi(20, 40, 255);
    roi(cv::Rect(0, 0, 40, 4)).setTo(0);
    cv::imwrite((dir_ / "img/f_roi.png").string(), roi);
    cv::Mat1b label(20, 40, 1);
    label(cv::Rect(0, 0, 20, 20)).setTo(2);
    label.setTo(0, roi == 0);
    cv::imwrite((dir_ / "img/f_label.png").string(), label);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string WriteManifest(const std::string& frames) {
    const std::string path = (dir_ / "m.json").string();
    std::ofstream(path) << R"({"format": "icewatch-real-images/1", "base": "img", "frames": )"
                        << frames << "}";
    return path;
  }

  fs::path dir_;
};

// Every ROI pixel one class.
SegmentFn Uniform(measure::SegLabel label) {
  return [label](const cv::Mat& frame, const cv::Mat1b& roi) {
    measure::SegmentationResult r;
    r.mask = cv::Mat1b(frame.size(), static_cast<unsigned char>(measure::kSegOutside));
    r.mask.setTo(static_cast<unsigned char>(label), roi);
    r.stats.decision = "uniform";
    return r;
  };
}

// Ice where the frame is bright.
measure::SegmentationResult Threshold(const cv::Mat& frame, const cv::Mat1b& roi) {
  measure::SegmentationResult r;
  cv::Mat gray;
  cv::cvtColor(frame, gray, cv::COLOR_BGR2GRAY);
  r.mask = cv::Mat1b(frame.size(), static_cast<unsigned char>(measure::kSegOutside));
  r.mask.setTo(static_cast<unsigned char>(measure::kSegWater), roi);
  r.mask.setTo(static_cast<unsigned char>(measure::kSegIce), (gray > 128) & roi);
  return r;
}

TEST_F(RealImagesTest, AnExpectationIsJudgedOnTheIceShareOfTheRoi) {
  const auto frames = LoadRealImageManifest(WriteManifest(
      R"([{"name": "snow", "image": "f.png", "roi": "f_roi.png", "expect": "ice"},
          {"name": "open", "image": "f.png", "roi": "f_roi.png", "expect": "water"}])"));
  ASSERT_EQ(frames.size(), 2u);
  const RealImagesReport ice = RunRealImages(frames, Uniform(measure::kSegIce));
  EXPECT_TRUE(ice.frames[0].pass);
  EXPECT_FALSE(ice.frames[1].pass);
  EXPECT_DOUBLE_EQ(ice.frames[0].ice_share, 1.0);
  const RealImagesReport water = RunRealImages(frames, Uniform(measure::kSegWater));
  EXPECT_FALSE(water.frames[0].pass);
  EXPECT_TRUE(water.frames[1].pass);
  // Undecided is not ice: an ice frame left undecided fails.
  const RealImagesReport undecided = RunRealImages(frames, Uniform(measure::kSegOutside));
  EXPECT_FALSE(undecided.frames[0].pass);
  EXPECT_DOUBLE_EQ(undecided.frames[0].undecided_share, 1.0);
  EXPECT_EQ(undecided.judged, 2);
}

TEST_F(RealImagesTest, ALabelledFrameIsJudgedOnIceIou) {
  const auto frames = LoadRealImageManifest(WriteManifest(
      R"([{"name": "two", "image": "f.png", "roi": "f_roi.png", "label": "f_label.png"}])"));
  const RealImagesReport good = RunRealImages(frames, Threshold);
  ASSERT_TRUE(good.frames[0].ice_iou.has_value());
  EXPECT_NEAR(*good.frames[0].ice_iou, 1.0, 1e-12);
  EXPECT_TRUE(good.frames[0].pass);
  EXPECT_NEAR(*good.frames[0].label_ice_share, 0.5, 1e-12);
  const RealImagesReport all_ice = RunRealImages(frames, Uniform(measure::kSegIce));
  EXPECT_NEAR(*all_ice.frames[0].ice_iou, 0.5, 1e-12);
  EXPECT_FALSE(all_ice.frames[0].pass);
  EXPECT_NEAR(all_ice.mean_labelled_iou, 0.5, 1e-12);
  EXPECT_NE(RealImagesTable(all_ice).find("NO"), std::string::npos);
  EXPECT_EQ(RealImagesJson(all_ice)["frames"][0]["pass"], false);
}

TEST_F(RealImagesTest, AReferenceOnlyFrameIsShownButNotJudged) {
  const auto frames = LoadRealImageManifest(WriteManifest(
      R"([{"name": "ref", "image": "f.png", "roi": "f_roi.png", "reference": "f_label.png"}])"));
  const RealImagesReport r = RunRealImages(frames, Threshold);
  EXPECT_FALSE(r.frames[0].judged);
  EXPECT_EQ(r.judged, 0);
  ASSERT_TRUE(r.frames[0].reference_agreement.has_value());
  EXPECT_NEAR(*r.frames[0].reference_agreement, 1.0, 1e-12);
  EXPECT_TRUE(RealImagesJson(r)["frames"][0]["pass"].is_null());
}

TEST_F(RealImagesTest, ManifestErrorsNameTheFrameAndField) {
  auto error_of = [&](const std::string& frames) {
    try {
      LoadRealImageManifest(WriteManifest(frames));
    } catch (const ManifestError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(
      error_of(R"([{"name": "a", "image": "missing.png", "roi": "f_roi.png", "expect": "ice"}])")
          .find("frames[0].image: file"),
      std::string::npos);
  EXPECT_NE(error_of(R"([{"name": "a", "image": "f.png", "roi": "f_roi.png", "expect": "snow"}])")
                .find("frames[0].expect"),
            std::string::npos);
  EXPECT_NE(error_of(R"([{"name": "a", "image": "f.png", "roi": "f_roi.png"}])").find("needs a"),
            std::string::npos);
  EXPECT_NE(error_of(R"([{"name": "a", "image": "f.png", "roi": "f_roi.png", "expect": "ice"},
                         {"name": "a", "image": "f.png", "roi": "f_roi.png", "expect": "ice"}])")
                .find("frames[1].name"),
            std::string::npos);
  EXPECT_NE(error_of("[]").find(".frames: must be a non-empty array"), std::string::npos);
  EXPECT_THROW(LoadRealImageManifest((dir_ / "none.json").string()), ManifestError);
}

TEST(RealImagesManifest, TheProjectsManifestListsTheSharedFrames) {
  const auto frames = LoadRealImageManifest(std::string(ICEWATCH_SOURCE_DIR) +
                                            "/bench/real_images/ice-images.json");
  EXPECT_EQ(frames.size(), 3u);
}

// `icewatch bench real-images --model F` segments with the learned model: every frame's decision
// column reads "model" (the classical path's decisions are sentences); a model that cannot be
// loaded exits 2 naming --model and the path.
using CliResult = icewatch::testing::CommandResult;

CliResult RunRealImagesCli(const std::string& args) {
  return icewatch::testing::RunCommand(std::string(ICEWATCH_BIN_DIR) +
                             "/icewatch bench real-images --manifest " + ICEWATCH_SOURCE_DIR +
                             "/bench/real_images/ice-images.json " + args + " 2>&1");
}

int CountLinesEndingWith(const std::string& text, const std::string& tail) {
  int n = 0;
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(start, end - start);
    if (line.size() >= tail.size() &&
        line.compare(line.size() - tail.size(), tail.size(), tail) == 0)
      ++n;
    start = end + 1;
  }
  return n;
}

TEST(RealImagesCli, ModelOptionRunsTheLearnedSegmentation) {
  const CliResult classical = RunRealImagesCli("");
  ASSERT_EQ(classical.exit_code, 0) << classical.output;
  EXPECT_EQ(CountLinesEndingWith(classical.output, "  model"), 0) << classical.output;
  const CliResult model = RunRealImagesCli(std::string("--model ") + ICEWATCH_SOURCE_DIR +
                                           "/models/ice_seg_small.onnx");
  ASSERT_EQ(model.exit_code, 0) << model.output;
  EXPECT_EQ(CountLinesEndingWith(model.output, "  model"), 3) << model.output;
}

TEST(RealImagesCli, AModelThatCannotBeLoadedNamesTheOptionAndPath) {
  const CliResult r = RunRealImagesCli("--model /nonexistent/seg.onnx");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--model"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("/nonexistent/seg.onnx"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace icewatch::bench
