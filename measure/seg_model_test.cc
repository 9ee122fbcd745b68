// The learned segmentation: the committed model loads through cv::dnn and, on frames of the
// simulator (the oracle), finds snow cover, open water and a two-class edge; bad inputs and bad
// files give errors naming them. Thresholds sit below what the committed model measured on these
// views (brackets; printed by the tests).
#include "measure/seg_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "sim/renderer.h"
#include "sim/scenario.h"

namespace icewatch::measure {
namespace {

const std::string kModel = std::string(ICEWATCH_SOURCE_DIR) + "/models/ice_seg_small.onnx";
const std::string kScenario = std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json";

struct View {
  int epoch;
  int camera;
  double east, north;  // ground point aimed at
  double zoom;
};

class SegModelSim : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scenario_ = new sim::Scenario(sim::LoadScenario(kScenario));
    renderer_ = new sim::Renderer(*scenario_);
    net_ = new cv::dnn::Net(LoadSegModel(kModel));
  }
  static void TearDownTestSuite() {
    delete net_;
    delete renderer_;
    delete scenario_;
  }

  static sim::RenderedFrame RenderView(const View& v) {
    const auto& cam = scenario_->cameras.at(static_cast<size_t>(v.camera));
    const double de = v.east - cam.enu.x(), dn = v.north - cam.enu.y();
    sim::TruePointing p;
    p.azimuth_deg = std::atan2(de, dn) * 180.0 / M_PI;
    p.depression_deg =
        std::atan2(cam.enu.z() - scenario_->surface_up_m, std::hypot(de, dn)) * 180.0 / M_PI;
    p.zoom = v.zoom;
    const auto& epoch = scenario_->ice.at(static_cast<size_t>(v.epoch));
    return renderer_->Render(cam, p, epoch.from + std::chrono::hours(12));
  }

  struct Run {
    SegmentationResult seg;
    double truth_ice_fraction = 0, iou = 0;
  };
  static Run RunView(const View& v, const SegModelOptions& options = {}) {
    const auto f = RenderView(v);
    const cv::Mat1b truth = f.truth_mask;
    const cv::Mat1b roi = (truth == sim::kMaskWater) | (truth == sim::kMaskIce);
    Run r;
    r.seg = RunSegModel(*net_, f.image, roi, options);
    r.truth_ice_fraction =
        static_cast<double>(cv::countNonZero(truth == sim::kMaskIce)) / cv::countNonZero(roi);
    r.iou = LabelIoU(r.seg.mask, truth, kSegIce, sim::kMaskIce, roi);
    std::printf(
        "epoch %d camera %d aim (%g, %g) zoom %g: ice %.4f (truth %.4f), IoU %.3f, "
        "undecided %ld of %ld\n",
        v.epoch, v.camera, v.east, v.north, v.zoom, r.seg.stats.ice_fraction, r.truth_ice_fraction,
        r.iou, r.seg.stats.undecided_pixels, r.seg.stats.roi_pixels);
    return r;
  }

  static sim::Scenario* scenario_;
  static sim::Renderer* renderer_;
  static cv::dnn::Net* net_;
};
sim::Scenario* SegModelSim::scenario_ = nullptr;
sim::Renderer* SegModelSim::renderer_ = nullptr;
cv::dnn::Net* SegModelSim::net_ = nullptr;

TEST(SegModel, CommittedModelLoadsAndIsSmall) {
  ASSERT_TRUE(std::filesystem::exists(kModel)) << kModel;
  EXPECT_LT(std::filesystem::file_size(kModel), 5u << 20);
  const cv::dnn::Net net = LoadSegModel(kModel);
  EXPECT_FALSE(net.empty());
}

TEST(SegModel, MissingFileNamesThePath) {
  const std::string path = "/nonexistent/dir/ice_model.onnx";
  try {
    LoadSegModel(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(SegModel, FileThatIsNotAModelNamesThePath) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "icewatch_seg_model_test_garbage.onnx").string();
  {
    std::ofstream out(path, std::ios::binary);
    out << "this is not an ONNX protobuf, only text";
  }
  try {
    LoadSegModel(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

TEST(SegModel, OptionsCheckNamesTheField) {
  SegModelOptions o;
  o.ice_min_prob = 0.3;  // below water_max_prob 0.35
  try {
    o.Check();
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ice_min_prob"), std::string::npos) << e.what();
  }
  o = SegModelOptions();
  o.work_width = 8;
  EXPECT_THROW(o.Check(), std::invalid_argument);
}

TEST(SegModel, RejectsMismatchedInputs) {
  const cv::dnn::Net net = LoadSegModel(kModel);
  const cv::Mat frame(64, 96, CV_8UC3, cv::Scalar(90, 80, 70));
  EXPECT_THROW(RunSegModel(net, frame, cv::Mat1b(32, 32, 255)), std::invalid_argument);
  EXPECT_THROW(RunSegModel(net, cv::Mat(), cv::Mat()), std::invalid_argument);
  EXPECT_THROW(RunSegModel(cv::dnn::Net(), frame, cv::Mat()), std::invalid_argument);
  // A size that is no multiple of 8 is padded; the mask comes back at the frame's size.
  const cv::Mat odd(61, 99, CV_8UC3, cv::Scalar(90, 80, 70));
  const auto r = RunSegModel(net, odd, cv::Mat());
  EXPECT_EQ(r.mask.size(), odd.size());
  EXPECT_EQ(r.stats.roi_pixels, 61 * 99);
}

TEST_F(SegModelSim, SnowCoverIsIce) {
  const Run r = RunView({3, 0, -20, 20, 0.0});  // epoch 3: snow over 96 %, fog [ice 0.987]
  EXPECT_GT(r.truth_ice_fraction, 0.9);
  EXPECT_GE(r.seg.stats.ice_fraction, 0.90);
  EXPECT_EQ(r.seg.stats.decision, "model");
}

TEST_F(SegModelSim, OpenWaterHasNoIce) {
  for (int camera : {0, 1}) {
    const Run r = RunView({0, camera, 0.38, 4.15, 0.0});  // epoch 0: no ice yet [0.000]
    EXPECT_EQ(r.truth_ice_fraction, 0.0);
    EXPECT_LE(r.seg.stats.ice_fraction, 0.02);
    EXPECT_GT(r.seg.stats.water_pixels, r.seg.stats.roi_pixels / 2);
  }
}

TEST_F(SegModelSim, SnowSheetBesideWater) {
  const Run r = RunView({2, 0, -39.47, 72.69, 0.25});  // epoch 2: snow and water [IoU 0.945]
  EXPECT_GT(r.truth_ice_fraction, 0.3);
  EXPECT_LT(r.truth_ice_fraction, 0.95);
  EXPECT_GT(r.iou, 0.90);
  EXPECT_TRUE(r.seg.stats.split);
  EXPECT_GT(r.seg.stats.fisher, 1.0);
}

TEST_F(SegModelSim, UndecidedBandCountsPixelsBetweenTheThresholds) {
  const View v{2, 0, -39.47, 72.69, 0.25};
  SegModelOptions hard;
  hard.ice_min_prob = hard.water_max_prob = 0.5;  // no band
  SegModelOptions wide;
  wide.ice_min_prob = 0.999;
  wide.water_max_prob = 0.001;
  const Run a = RunView(v, hard), b = RunView(v, wide);
  for (const Run* r : {&a, &b}) {
    const auto& st = r->seg.stats;
    EXPECT_EQ(st.undecided_pixels, st.roi_pixels - st.ice_pixels - st.water_pixels);
    EXPECT_EQ(cv::countNonZero(r->seg.mask == kSegOutside),
              static_cast<long>(r->seg.mask.total()) - st.ice_pixels - st.water_pixels);
  }
  EXPECT_LT(a.seg.stats.undecided_pixels, a.seg.stats.roi_pixels / 1000);
  EXPECT_GT(b.seg.stats.undecided_pixels, a.seg.stats.undecided_pixels);
  EXPECT_LE(b.seg.stats.ice_pixels, a.seg.stats.ice_pixels);
  EXPECT_LE(b.seg.stats.water_pixels, a.seg.stats.water_pixels);
}

}  // namespace
}  // namespace icewatch::measure
