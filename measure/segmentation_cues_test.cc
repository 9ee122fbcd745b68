#include "measure/segmentation_cues.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "measure/segmentation.h"

namespace icewatch::measure {
namespace {

SurfaceStats Surface(double l, double a = 0.0, double b = 0.0, double spread = 2.0) {
  SurfaceStats s;
  s.pixels = 10000;
  s.l = l;
  s.a = a;
  s.b = b;
  s.l_spread = spread;
  s.texture = 1.0;
  return s;
}

ShoreContext Snowy(double bright_l) {
  ShoreContext c;
  c.band_pixels = 1000;
  c.neutral_pixels = 900;
  c.bright_l = bright_l;
  c.has_bright_neutral = true;
  c.snowy = true;
  return c;
}

AppearanceReference OpenWater(double l, double a = 0.0, double b = 0.0) {
  AppearanceReference r;
  AddToReference(Surface(l, a, b, 2.5), &r);
  return r;
}

// BGR of a neutral grey with the given L* (0..100).
cv::Scalar GreyOfL(double l) {
  cv::Mat lab(1, 1, CV_8UC3, cv::Scalar(l * 255.0 / 100.0, 128, 128)), bgr;
  cv::cvtColor(lab, bgr, cv::COLOR_Lab2BGR);
  const cv::Vec3b v = bgr.at<cv::Vec3b>(0, 0);
  return cv::Scalar(v[0], v[1], v[2]);
}

void AddNoise(cv::Mat* img, double sigma) {
  cv::Mat noise(img->size(), CV_16SC3);
  cv::theRNG().state = 7;
  cv::randn(noise, cv::Scalar::all(0), cv::Scalar::all(sigma));
  cv::Mat wide;
  img->convertTo(wide, CV_16SC3);
  wide += noise;
  wide.convertTo(*img, CV_8UC3);
}

// A 320x200 frame: the band rows 40..199 are the water surface (ROI), the rows above the shore.
struct Scene {
  cv::Mat frame;
  cv::Mat1b roi;
};

Scene MakeScene(const cv::Scalar& shore, const cv::Scalar& surface) {
  Scene s;
  s.frame = cv::Mat(200, 320, CV_8UC3, shore);
  s.frame(cv::Rect(0, 40, 320, 160)).setTo(surface);
  s.roi = cv::Mat1b(200, 320, static_cast<unsigned char>(0));
  s.roi(cv::Rect(0, 40, 320, 160)).setTo(255);
  AddNoise(&s.frame, 1.5);
  return s;
}

double IceShare(const SegmentationResult& r, const cv::Mat1b& roi) {
  return static_cast<double>(cv::countNonZero((r.mask == kSegIce) & roi)) / cv::countNonZero(roi);
}

TEST(SegmentationCues, TheStationsOpenWaterReferenceDecidesFirst) {
  const SegmentationCueOptions o;
  const AppearanceReference ref = OpenWater(48.0);
  // A dull grey surface like the station's open water is water, even beside bright snow.
  EXPECT_EQ(DecideOneClassSurface(Surface(49.0), Snowy(58.0), &ref, o).verdict,
            SurfaceVerdict::kWater);
  // Far brighter than the station's open water: ice, with no other cue.
  EXPECT_EQ(DecideOneClassSurface(Surface(63.0), ShoreContext{}, &ref, o).verdict,
            SurfaceVerdict::kIce);
  // The same surface without the reference and without context: not bright enough to say.
  EXPECT_EQ(DecideOneClassSurface(Surface(58.0), ShoreContext{}, nullptr, o).verdict,
            SurfaceVerdict::kUndecided);
}

TEST(SegmentationCues, BlueOrGreenIsWaterButAYellowCastIsNot) {
  const SegmentationCueOptions o;
  EXPECT_EQ(DecideOneClassSurface(Surface(45.0, -2.0, -10.0), ShoreContext{}, nullptr, o).verdict,
            SurfaceVerdict::kWater);
  EXPECT_EQ(DecideOneClassSurface(Surface(45.0, -9.0, 1.0), ShoreContext{}, nullptr, o).verdict,
            SurfaceVerdict::kWater);
  // Snow in low sun is yellowish (b* +7): not water by colour; bright and neutral enough: ice.
  EXPECT_EQ(DecideOneClassSurface(Surface(70.0, 1.0, 7.0), ShoreContext{}, nullptr, o).verdict,
            SurfaceVerdict::kIce);
  EXPECT_DOUBLE_EQ(WaterChroma(Surface(50.0, 3.0, 7.0)), 0.0);
}

TEST(SegmentationCues, TheSnowOnTheShoreDecidesADullSheet) {
  const SegmentationCueOptions o;
  // Overcast snow at L* 50 under a shore whose snow is at L* 56: ice.
  EXPECT_EQ(DecideOneClassSurface(Surface(50.0), Snowy(56.0), nullptr, o).verdict,
            SurfaceVerdict::kIce);
  // Grey water at L* 45 under a shore whose snow is at L* 85: water.
  EXPECT_EQ(DecideOneClassSurface(Surface(45.0, 0.0, 6.0), Snowy(85.0), nullptr, o).verdict,
            SurfaceVerdict::kWater);
  // In between: undecided.
  EXPECT_EQ(DecideOneClassSurface(Surface(55.0), Snowy(73.0), nullptr, o).verdict,
            SurfaceVerdict::kUndecided);
  // A bright strip of gravel among grass is no snow: it does not make a grey surface ice.
  ShoreContext gravel = Snowy(52.0);
  gravel.snowy = false;
  EXPECT_EQ(DecideOneClassSurface(Surface(48.0), gravel, nullptr, o).verdict,
            SurfaceVerdict::kUndecided);
}

TEST(SegmentationCues, TheShoreContextFindsSnowAroundTheRoi) {
  const SegmentationCueOptions o;
  const Scene snow = MakeScene(GreyOfL(88.0), GreyOfL(45.0));
  const ShoreContext c = MeasureShoreContext(snow.frame, snow.roi, 45.0, o);
  EXPECT_TRUE(c.snowy);
  EXPECT_NEAR(c.bright_l, 88.0, 2.0);
  // Green grass around the surface: nothing neutral, no context.
  const Scene grass = MakeScene(cv::Scalar(60, 120, 70), GreyOfL(45.0));
  const ShoreContext g = MeasureShoreContext(grass.frame, grass.roi, 45.0, o);
  EXPECT_FALSE(g.has_bright_neutral);
  EXPECT_FALSE(g.snowy);
  EXPECT_GT(g.band_pixels, 0);
}

TEST(SegmentationCues, ReferencesAverageFrames) {
  AppearanceReference r;
  AddToReference(Surface(40.0, 0.0, -2.0), &r);
  AddToReference(Surface(50.0, 0.0, -4.0), &r);
  EXPECT_EQ(r.frames, 2);
  EXPECT_DOUBLE_EQ(r.open_water.l, 45.0);
  EXPECT_DOUBLE_EQ(r.open_water.b, -3.0);
  EXPECT_TRUE(MatchesOpenWater(Surface(46.0, 0.0, -3.0), r, SegmentationCueOptions{}));
  EXPECT_FALSE(MatchesOpenWater(Surface(60.0, 0.0, -3.0), r, SegmentationCueOptions{}));
}

TEST(SegmentationCues, BadOptionsNameTheField) {
  SegmentationCueOptions o;
  o.context_water_margin_l = 5.0;
  try {
    o.Check();
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("context_water_margin_l"), std::string::npos);
  }
  SegmentationCueOptions band;
  band.context_band = 0.0;
  EXPECT_THROW(band.Check(), std::invalid_argument);
}

// End to end through SegmentIce: each cue where it decides the answer.

TEST(SegmentIceCues, ABrightSheetBesideDarkNeutralWaterIsSplitOnBrightness) {
  // No colour contrast at all: ice L* 62 on the left, dark water L* 33 on the right (the real
  // melt frame's figures), a dark tree line above.
  Scene s = MakeScene(GreyOfL(20.0), GreyOfL(33.0));
  s.frame(cv::Rect(0, 40, 180, 160)).setTo(GreyOfL(62.0));
  AddNoise(&s.frame, 1.5);
  const SegmentationResult r = SegmentIce(s.frame, s.roi);
  EXPECT_TRUE(r.stats.split) << r.stats.decision;
  EXPECT_TRUE(r.stats.by_brightness) << r.stats.decision;
  cv::Mat1b truth(s.roi.size(), static_cast<unsigned char>(kSegWater));
  truth(cv::Rect(0, 0, 180, 200)).setTo(kSegIce);
  EXPECT_GT(LabelIoU(r.mask, truth, kSegIce, kSegIce, s.roi), 0.95);
  // With the clusterings' brightness reading off (a contrast no frame reaches), the brightness
  // edge still splits it; with both off, the same frame is not split.
  SegmentationOptions off;
  off.min_split_dl = 90.0;
  const SegmentationResult edge = SegmentIce(s.frame, s.roi, off);
  EXPECT_TRUE(edge.stats.split) << edge.stats.decision;
  EXPECT_NE(edge.stats.decision.find("brightness edge"), std::string::npos)
      << edge.stats.decision;
  EXPECT_GT(LabelIoU(edge.mask, truth, kSegIce, kSegIce, s.roi), 0.95);
  off.cues.edge_split_min_dl = 90.0;
  EXPECT_FALSE(SegmentIce(s.frame, s.roi, off).stats.split);
}

TEST(SegmentIceCues, ReflectionsOnWaterUnderSnowyShoresAreNotASheet) {
  // Calm water: a dark band (trees' reflection, L* 25) and the sky's (L* 45), both far darker
  // than the snow on the shore (L* 90): no split, and the surface is water.
  Scene s = MakeScene(GreyOfL(90.0), GreyOfL(45.0));
  s.frame(cv::Rect(0, 40, 320, 50)).setTo(GreyOfL(25.0));
  AddNoise(&s.frame, 1.5);
  const SegmentationResult r = SegmentIce(s.frame, s.roi);
  EXPECT_FALSE(r.stats.split) << r.stats.decision;
  EXPECT_LT(IceShare(r, s.roi), 0.01) << r.stats.decision;
  EXPECT_EQ(r.stats.undecided_pixels, 0) << r.stats.decision;
}

TEST(SegmentIceCues, ADullSnowSheetUnderASnowyShoreIsIce) {
  const Scene s = MakeScene(GreyOfL(60.0), GreyOfL(52.0));
  const SegmentationResult r = SegmentIce(s.frame, s.roi);
  EXPECT_GT(IceShare(r, s.roi), 0.99) << r.stats.decision;
  // The same grey surface under a shore of bright snow is far darker than snow: water.
  const Scene w = MakeScene(GreyOfL(92.0), GreyOfL(52.0));
  const SegmentationResult rw = SegmentIce(w.frame, w.roi);
  EXPECT_LT(IceShare(rw, w.roi), 0.01) << rw.stats.decision;
  EXPECT_EQ(rw.stats.undecided_pixels, 0) << rw.stats.decision;
}

TEST(SegmentIceCues, WeakEvidenceIsUndecidedNotWater) {
  // A grey surface under green grass: no snow to compare with, not bright, not blue.
  const Scene s = MakeScene(cv::Scalar(60, 120, 70), GreyOfL(52.0));
  const SegmentationResult r = SegmentIce(s.frame, s.roi);
  EXPECT_EQ(r.stats.undecided_pixels, r.stats.roi_pixels) << r.stats.decision;
  EXPECT_EQ(cv::countNonZero(r.mask), 0);
  EXPECT_NE(r.stats.decision.find("undecided"), std::string::npos);
  // The station's open-water reference decides it: like the reference, water...
  const AppearanceReference ref = OpenWater(52.0);
  const SegmentationResult rw = SegmentIce(s.frame, s.roi, {}, &ref);
  EXPECT_EQ(rw.stats.water_pixels, rw.stats.roi_pixels) << rw.stats.decision;
  // ...and far brighter than it, ice.
  const AppearanceReference darker = OpenWater(35.0);
  const SegmentationResult ri = SegmentIce(s.frame, s.roi, {}, &darker);
  EXPECT_EQ(ri.stats.ice_pixels, ri.stats.roi_pixels) << ri.stats.decision;
  // The water side's statistics are what a reference is made of.
  EXPECT_NEAR(rw.stats.water.l, 52.0, 1.5);
}

}  // namespace
}  // namespace icewatch::measure

namespace icewatch::measure {
namespace {

TEST(AppearanceStore, KeepsOneReferencePerStationAndCamera) {
  AppearanceStore store;
  EXPECT_EQ(store.Find("s01", "cam-a"), nullptr);
  store.AddOpenWater("s01", "cam-a", Surface(40.0));
  store.AddOpenWater("s01", "cam-a", Surface(44.0));
  store.AddOpenWater("s01", "cam-b", Surface(60.0));
  SurfaceStats empty;  // a frame whose ROI was too small: not recorded
  store.AddOpenWater("s02", "cam-a", empty);
  ASSERT_NE(store.Find("s01", "cam-a"), nullptr);
  EXPECT_EQ(store.Find("s01", "cam-a")->frames, 2);
  EXPECT_DOUBLE_EQ(store.Find("s01", "cam-a")->open_water.l, 42.0);
  EXPECT_DOUBLE_EQ(store.Find("s01", "cam-b")->open_water.l, 60.0);
  EXPECT_EQ(store.Find("s02", "cam-a"), nullptr);
  EXPECT_EQ(store.size(), 2u);
}

}  // namespace
}  // namespace icewatch::measure

namespace icewatch::measure {
namespace {

TEST(SegmentIceCues, ADarkRimAlongTheShoreIsAWetMarginNotWater) {
  // A bright sheet (L* 85) whose wet margin (L* 50) runs along the whole shore, 5 px wide (the
  // default counts 3 % of the 200 rows, 6 px, as the rim). The ROI keeps clear of the frame's
  // edges: they are no shore.
  Scene s;
  s.frame = cv::Mat(200, 320, CV_8UC3, cv::Scalar(60, 120, 70));
  s.roi = cv::Mat1b(200, 320, static_cast<unsigned char>(0));
  const cv::Rect lake(20, 40, 280, 140);
  s.roi(lake).setTo(255);
  s.frame(lake).setTo(GreyOfL(50.0));
  s.frame(cv::Rect(25, 45, 270, 130)).setTo(GreyOfL(85.0));
  AddNoise(&s.frame, 1.5);
  const SegmentationResult r = SegmentIce(s.frame, s.roi);
  EXPECT_FALSE(r.stats.split) << r.stats.decision;
  EXPECT_NE(r.stats.decision.find("wet margin"), std::string::npos) << r.stats.decision;
  EXPECT_GT(IceShare(r, s.roi), 0.99) << r.stats.decision;
  // Counting only a 1-px rim as the margin, the same frame is split on brightness.
  SegmentationOptions narrow;
  narrow.wet_margin_rows = 0.001;
  const SegmentationResult rn = SegmentIce(s.frame, s.roi, narrow);
  EXPECT_TRUE(rn.stats.by_brightness) << rn.stats.decision;
}

TEST(SegmentIceCues, HazeOverOneSheetIsNoBrightnessEdge) {
  // One snow sheet whose far half is dimmed by haze (L* 90 near, 70 far): both sides too bright
  // for open water.
  Scene s = MakeScene(cv::Scalar(60, 120, 70), GreyOfL(90.0));
  s.frame(cv::Rect(0, 40, 320, 80)).setTo(GreyOfL(70.0));
  AddNoise(&s.frame, 1.5);
  const SegmentationResult r = SegmentIce(s.frame, s.roi);
  EXPECT_FALSE(r.stats.split) << r.stats.decision;
  EXPECT_GT(IceShare(r, s.roi), 0.99) << r.stats.decision;
}

}  // namespace
}  // namespace icewatch::measure

namespace icewatch::measure {
namespace {

// A frame whose ROI (rows 40..199) is water brightening smoothly towards the far shore (L* 36
// at the bottom, 50 at the top: the sky's reflection grows towards grazing), under green grass.
Scene RampScene() {
  Scene s = MakeScene(cv::Scalar(60, 120, 70), GreyOfL(40.0));
  for (int r = 40; r < 200; ++r) {
    const double l = 50.0 - 14.0 * (r - 40) / 159.0;
    s.frame.row(r).setTo(GreyOfL(l));
  }
  AddNoise(&s.frame, 1.5);
  return s;
}

cv::Mat1f LStar(const cv::Mat& bgr) {
  cv::Mat lab;
  cv::cvtColor(bgr, lab, cv::COLOR_BGR2Lab);
  cv::Mat1b l8;
  cv::extractChannel(lab, l8, 0);
  cv::Mat1f l;
  l8.convertTo(l, CV_32F, 100.0 / 255.0);
  return l;
}

TEST(BrightnessEdgeSplit, ARampIsNoEdgeButASheetOnItIs) {
  const SegmentationCueOptions o;
  const Scene ramp = RampScene();
  const BrightnessEdgeSplit none = FindBrightnessEdgeSplit(LStar(ramp.frame), ramp.roi, 0.01, o);
  EXPECT_FALSE(none.ok) << none.why;
  EXPECT_NE(none.why.find("ramp"), std::string::npos) << none.why;
  // A dull snow floe 10 L* brighter than the water beside it, on the same ramp: a small share of
  // the surface (4 %), darker than the far water, found by the detrended threshold.
  Scene s = RampScene();
  const cv::Rect floe(200, 150, 60, 35);
  for (int r = floe.y; r < floe.y + floe.height; ++r) {
    const double l = 50.0 - 14.0 * (r - 40) / 159.0 + 10.0;
    s.frame(cv::Rect(floe.x, r, floe.width, 1)).setTo(GreyOfL(l));
  }
  AddNoise(&s.frame, 1.5);
  const BrightnessEdgeSplit es = FindBrightnessEdgeSplit(LStar(s.frame), s.roi, 0.01, o);
  ASSERT_TRUE(es.ok) << es.why;
  EXPECT_TRUE(es.detrended);
  cv::Mat1b truth(s.roi.size(), static_cast<unsigned char>(0));
  truth(floe).setTo(255);
  EXPECT_GT(LabelIoU(es.ice, truth, 255, 255, s.roi), 0.85);
  // End to end: the floe is ice, the ramp water (no colour, no snow on the shore).
  const SegmentationResult r = SegmentIce(s.frame, s.roi);
  EXPECT_TRUE(r.stats.split) << r.stats.decision;
  cv::Mat1b truth_mask(s.roi.size(), static_cast<unsigned char>(kSegWater));
  truth_mask(floe).setTo(kSegIce);
  EXPECT_GT(LabelIoU(r.mask, truth_mask, kSegIce, kSegIce, s.roi), 0.85) << r.stats.decision;
  // With a sharpness no edge reaches, the same frame is not split.
  SegmentationOptions blunt;
  blunt.cues.edge_split_min_sharpness = 1.0;
  EXPECT_FALSE(SegmentIce(s.frame, s.roi, blunt).stats.split);
}

// Open water under an overcast sky seen at grazing (generated site 203's first epoch): the sky's
// reflection brightens it from L* 34 near the camera to L* 60 at the far shore, a contrast the
// brightness clustering splits. The two halves meet in a ramp, not at an edge: water.
TEST(SegmentIceCues, OpenWaterBrighteningTowardsTheFarShoreIsNoSheet) {
  Scene s = MakeScene(cv::Scalar(60, 120, 70), GreyOfL(40.0));
  for (int r = 40; r < 200; ++r) {
    const double t = (r - 40) / 159.0;
    s.frame.row(r).setTo(GreyOfL(60.0 - 26.0 * std::sqrt(t)));
  }
  AddNoise(&s.frame, 1.5);
  const SegmentationResult r = SegmentIce(s.frame, s.roi);
  EXPECT_FALSE(r.stats.split) << r.stats.decision;
  EXPECT_NE(r.stats.decision.find("ramp"), std::string::npos) << r.stats.decision;
  EXPECT_LT(IceShare(r, s.roi), 0.01) << r.stats.decision;
  // The cue decides it: with a sharpness every boundary reaches, the far half is called ice.
  SegmentationOptions lax;
  lax.cues.edge_split_min_sharpness = 1e-4;
  const SegmentationResult split = SegmentIce(s.frame, s.roi, lax);
  EXPECT_TRUE(split.stats.split) << split.stats.decision;
  EXPECT_GT(IceShare(split, s.roi), 0.2) << split.stats.decision;
  // A sheet with the same contrast ending at an edge is still split.
  Scene sheet = MakeScene(cv::Scalar(60, 120, 70), GreyOfL(34.0));
  sheet.frame(cv::Rect(0, 40, 320, 70)).setTo(GreyOfL(60.0));
  AddNoise(&sheet.frame, 1.5);
  const SegmentationResult edge = SegmentIce(sheet.frame, sheet.roi);
  EXPECT_TRUE(edge.stats.split) << edge.stats.decision;
  EXPECT_NEAR(IceShare(edge, sheet.roi), 70.0 / 160.0, 0.03) << edge.stats.decision;
}

TEST(SegmentationCues, SplitBoundarySharpnessTellsAnEdgeFromARamp) {
  const Scene ramp = RampScene();
  const cv::Mat1f l = LStar(ramp.frame);
  cv::Mat1b far(l.size(), static_cast<unsigned char>(0));
  far(cv::Rect(0, 40, 320, 80)).setTo(255);
  EXPECT_LT(SplitBoundarySharpness(l, ramp.roi, far, 7.0), 0.1);
  Scene step = MakeScene(cv::Scalar(60, 120, 70), GreyOfL(36.0));
  step.frame(cv::Rect(0, 40, 320, 80)).setTo(GreyOfL(50.0));
  AddNoise(&step.frame, 1.5);
  EXPECT_GT(SplitBoundarySharpness(LStar(step.frame), step.roi, far, 14.0), 0.25);
  EXPECT_EQ(SplitBoundarySharpness(l, ramp.roi, far, 0.0), 0.0);  // no contrast
}

TEST(SegmentIceCues, TheShoresMirrorImageOnCalmWaterIsNoSheet) {
  // Calm grey water (L* 48) under a snowless shore; dark trees (L* 20) stand 30 px tall above
  // the far shoreline on the left half, and the water mirrors them: a dark band 30 px tall
  // below the shoreline. Brightness alone would call the open water beside the band ice.
  Scene s = MakeScene(cv::Scalar(60, 120, 70), GreyOfL(48.0));
  s.frame(cv::Rect(0, 10, 160, 30)).setTo(GreyOfL(20.0));
  s.frame(cv::Rect(0, 40, 160, 30)).setTo(GreyOfL(22.0));
  AddNoise(&s.frame, 1.5);
  const SegmentationResult r = SegmentIce(s.frame, s.roi);
  EXPECT_FALSE(r.stats.split) << r.stats.decision;
  EXPECT_NE(r.stats.decision.find("mirror"), std::string::npos) << r.stats.decision;
  EXPECT_EQ(r.stats.water_pixels, r.stats.roi_pixels) << r.stats.decision;
  // The same dark band without the trees above it is no mirror: the frame is split.
  Scene n = MakeScene(cv::Scalar(60, 120, 70), GreyOfL(48.0));
  n.frame(cv::Rect(0, 40, 160, 30)).setTo(GreyOfL(22.0));
  AddNoise(&n.frame, 1.5);
  const SegmentationResult rn = SegmentIce(n.frame, n.roi);
  EXPECT_TRUE(rn.stats.split) << rn.stats.decision;
  // MirrorShare itself: all of the band mirrors the trees; none without them.
  const SegmentationCueOptions o;
  cv::Mat1b band(s.roi.size(), static_cast<unsigned char>(0));
  band(cv::Rect(0, 40, 160, 30)).setTo(255);
  EXPECT_GT(MirrorShare(LStar(s.frame), s.roi, band, 35.0, o), 0.95);
  EXPECT_LT(MirrorShare(LStar(n.frame), n.roi, band, 35.0, o), 0.05);
}

TEST(SegmentIceCues, TheSideNearerTheStationsOpenWaterIsTheWater) {
  // A dull sheet (L* 52) beside grey water (L* 42), left and right, no colour, no snow on shore.
  Scene s = MakeScene(cv::Scalar(60, 120, 70), GreyOfL(42.0));
  s.frame(cv::Rect(0, 40, 150, 160)).setTo(GreyOfL(52.0));
  AddNoise(&s.frame, 1.5);
  cv::Mat1b truth(s.roi.size(), static_cast<unsigned char>(kSegWater));
  truth(cv::Rect(0, 0, 150, 200)).setTo(kSegIce);
  // The station's open water was L* 45 (another light): the brighter side is within the
  // reference's spread, but the darker side is nearer: the split stands.
  const AppearanceReference near_dark = OpenWater(45.0);
  const SegmentationResult r = SegmentIce(s.frame, s.roi, {}, &near_dark);
  EXPECT_TRUE(r.stats.split) << r.stats.decision;
  EXPECT_GT(LabelIoU(r.mask, truth, kSegIce, kSegIce, s.roi), 0.95) << r.stats.decision;
  // An open-water reference like the brighter side vetoes it.
  const AppearanceReference like_bright = OpenWater(52.0);
  const SegmentationResult rv = SegmentIce(s.frame, s.roi, {}, &like_bright);
  EXPECT_FALSE(rv.stats.split) << rv.stats.decision;
  EXPECT_NE(rv.stats.decision.find("station's open water"), std::string::npos)
      << rv.stats.decision;
}

}  // namespace
}  // namespace icewatch::measure
