#include "measure/segmentation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>

namespace icewatch::measure {
namespace {

const std::string kImages = std::string(ICEWATCH_SHARED_DIR) + "/ice-images/";

// A synthetic lake: dark rippled water, a bright grainy ice sheet below row `edge_row`.
cv::Mat SyntheticFrame(int edge_row, bool with_ice, unsigned seed) {
  cv::Mat img(240, 320, CV_8UC3);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 6.0);
  for (int r = 0; r < img.rows; ++r) {
    for (int c = 0; c < img.cols; ++c) {
      const bool ice = with_ice && r >= edge_row + 8 * std::sin(c * 0.05);
      const double ripple = 8 * std::sin(r * 1.3 + 0.2 * c);
      double g = ice ? 190 + noise(rng) : 70 + ripple + noise(rng);
      const double b = ice ? g + 5 : g + 25;
      img.at<cv::Vec3b>(r, c) = cv::Vec3b(cv::saturate_cast<uchar>(b), cv::saturate_cast<uchar>(g),
                                          cv::saturate_cast<uchar>(g - 5));
    }
  }
  return img;
}

// Snow cover (RGB 198/202/204, Lab b -1.5) with shore land leaking into the ROI's top rows (a
// textured, slightly yellow strip: what an unrefined pose puts inside the far edge of the ROI in
// fog) and optionally a fog-desaturated open lead (RGB 170/179/188, b -5.7) as a disc.
cv::Mat SnowWithShoreLand(int land_rows, double yellow, bool lead, unsigned seed) {
  cv::Mat img(240, 320, CV_8UC3);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int r = 0; r < img.rows; ++r) {
    for (int c = 0; c < img.cols; ++c) {
      cv::Vec3d rgb(198, 202, 204);
      if (r < land_rows) {
        const double g = ((r / 2 + c / 2) % 2) ? 165 : 120;  // rocks and bushes: texture
        rgb = cv::Vec3d(g + yellow, g + 0.5 * yellow, g - yellow);
      } else if (lead && std::hypot(r - 150.0, c - 200.0) < 25.0) {
        rgb = cv::Vec3d(170, 179, 188);
      }
      img.at<cv::Vec3b>(r, c) = cv::Vec3b(cv::saturate_cast<uchar>(rgb[2] + noise(rng)),
                                          cv::saturate_cast<uchar>(rgb[1] + noise(rng)),
                                          cv::saturate_cast<uchar>(rgb[0] + noise(rng)));
    }
  }
  return img;
}

// The station pipeline's options (small ice shares are a split too).
SegmentationOptions PipelineLike() {
  SegmentationOptions o;
  o.min_cluster_fraction = 0.002;
  o.min_component_fraction = 0.0005;
  return o;
}

TEST(SegmentationOptions, CheckNamesBadField) {
  SegmentationOptions o;
  o.morph_radius = -1;
  try {
    o.Check();
    FAIL() << "expected invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("morph_radius"), std::string::npos) << e.what();
  }
  SegmentationOptions nan_b;
  nan_b.shore_water_max_b = std::nan("");
  try {
    nan_b.Check();
    FAIL() << "expected invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("shore_water_max_b"), std::string::npos) << e.what();
  }
}

TEST(Segmentation, RejectsMismatchedRoi) {
  const cv::Mat img = SyntheticFrame(120, true, 1);
  EXPECT_THROW(SegmentIce(img, cv::Mat1b(10, 10, 255)), std::invalid_argument);
  EXPECT_THROW(SegmentIce(cv::Mat(), cv::Mat()), std::invalid_argument);
}

TEST(Segmentation, SyntheticIceAndWater) {
  const cv::Mat img = SyntheticFrame(120, true, 2);
  cv::Mat1b roi(img.size(), 0);
  roi(cv::Rect(10, 10, 300, 220)).setTo(255);
  const auto res = SegmentIce(img, roi);
  EXPECT_TRUE(res.stats.split);
  // Truth: ice below the sine edge.
  long wrong = 0, total = 0;
  for (int r = 10; r < 230; ++r) {
    for (int c = 10; c < 310; ++c) {
      const bool ice = r >= 120 + 8 * std::sin(c * 0.05);
      wrong += (res.mask(r, c) == kSegIce) != ice;
      ++total;
    }
  }
  EXPECT_LT(static_cast<double>(wrong) / total, 0.01);
  EXPECT_EQ(res.mask(0, 0), kSegOutside);
  EXPECT_EQ(res.stats.roi_pixels, 300 * 220);
}

TEST(Segmentation, AllWaterAndAllIceAreOneClass) {
  const cv::Mat water = SyntheticFrame(0, false, 3);
  const auto w = SegmentIce(water, cv::Mat());
  EXPECT_FALSE(w.stats.split);
  EXPECT_LT(w.stats.ice_fraction, 0.01);
  const cv::Mat ice = SyntheticFrame(-100, true, 4);
  const auto i = SegmentIce(ice, cv::Mat());
  EXPECT_GT(i.stats.ice_fraction, 0.99);
}

// The least blue cluster is not always ice: a land strip b +1.7..+3.5 made a neutral snow cover
// 4 b units bluer than it "water" (the previous rule failed 10 of these 12 cases, and the lead
// test below with land). Neutral clusters are never water now.
TEST(Segmentation, ShoreLandInTheRoiDoesNotTurnSnowIntoWater) {
  for (int rows : {2, 3, 4, 6}) {
    for (double yellow : {2.0, 3.0, 4.0}) {
      const auto res =
          SegmentIce(SnowWithShoreLand(rows, yellow, false, 5), cv::Mat(), PipelineLike());
      EXPECT_GT(res.stats.ice_fraction, 0.95)
          << rows << " land rows, yellow " << yellow << ": " << res.stats.decision;
    }
  }
}

// ... while a fog-desaturated lead (b -5.7 against the snow's -1.5) is still water beside it.
TEST(Segmentation, FogLeadInSnowBesideShoreLandIsWater) {
  for (int rows : {0, 3}) {
    const cv::Mat img = SnowWithShoreLand(rows, 3.0, true, 6);
    const auto res = SegmentIce(img, cv::Mat(), PipelineLike());
    EXPECT_TRUE(res.stats.split) << rows << " land rows: " << res.stats.decision;
    long wrong = 0, total = 0;
    for (int r = rows; r < img.rows; ++r) {
      for (int c = 0; c < img.cols; ++c) {
        const bool water = std::hypot(r - 150.0, c - 200.0) < 25.0;
        wrong += (res.mask(r, c) == kSegWater) != water;
        ++total;
      }
    }
    EXPECT_LT(static_cast<double>(wrong) / total, 0.005) << rows << " land rows";
  }
}

// A far view of the shore: land above row 100 (outside the ROI); the surface is one class
// (`band_ice` ? water : ice) with ice below row 250 (so the frame splits either way), except a
// band `band_rows` tall along the shore from column band_from to 1500 of the other class, which
// with `joined` also fills columns >= 1500 from the shore down (the sheet whose edge meets the
// shore there). 1920 px wide: the clustering and the morphology run at 960 (a 6-row band is 3
// work rows).
cv::Mat ShoreBandFrame(int band_rows, bool band_ice, int band_from, bool joined, unsigned seed) {
  cv::Mat img(400, 1920, CV_8UC3);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 3.0);
  for (int r = 0; r < img.rows; ++r) {
    for (int c = 0; c < img.cols; ++c) {
      cv::Vec3d bgr;
      if (r < 100) {
        const double g = ((r / 3 + c / 3) % 2) ? 120 : 95;  // grass and gravel
        bgr = cv::Vec3d(g - 15, g, g + 5);
      } else {
        const bool in_band =
            (r < 100 + band_rows && c >= band_from && c < 1500) || (joined && c >= 1500);
        const bool ice = r >= 250 || (in_band == band_ice);
        bgr = ice ? cv::Vec3d(206, 203, 199) : cv::Vec3d(175, 160, 148);
      }
      img.at<cv::Vec3b>(r, c) = cv::Vec3b(cv::saturate_cast<uchar>(bgr[0] + noise(rng)),
                                          cv::saturate_cast<uchar>(bgr[1] + noise(rng)),
                                          cv::saturate_cast<uchar>(bgr[2] + noise(rng)));
    }
  }
  return img;
}

// Share of the band's pixels (columns band_from..1480) that came out as `label`.
double BandShare(const cv::Mat1b& mask, int rows, int band_from, unsigned char label) {
  const cv::Mat1b band = mask(cv::Rect(band_from, 100, 1480 - band_from, rows));
  return static_cast<double>(cv::countNonZero(band == label)) / static_cast<double>(band.total());
}

// The ROI's border is the shore, not an ice/water boundary: the morphology must not erode a thin
// ice sliver against it where it continues an ice sheet (a far view of an edge meeting the shore;
// before this rule the 4- and 6-row slivers came out all water), nor fill a thin water strip
// along it. A thin ice line along the shore is still removed, joined to a sheet or not (mixed
// shore pixels, a water strip at the resolution limit).
TEST(Segmentation, ThinBandsAlongTheShoreSurviveTheMorphology) {
  cv::Mat1b roi(400, 1920, static_cast<unsigned char>(0));
  roi.rowRange(100, roi.rows).setTo(255);
  for (int rows : {4, 6}) {
    const auto sliver = SegmentIce(ShoreBandFrame(rows, true, 1440, true, 7), roi, PipelineLike());
    ASSERT_TRUE(sliver.stats.split) << sliver.stats.decision;
    EXPECT_GT(BandShare(sliver.mask, rows, 1440, kSegIce), 0.9) << "ice sliver of " << rows;
  }
  for (int rows : {4, 6, 10}) {
    const auto strip = SegmentIce(ShoreBandFrame(rows, false, 0, true, 8), roi, PipelineLike());
    ASSERT_TRUE(strip.stats.split) << strip.stats.decision;
    EXPECT_GT(BandShare(strip.mask, rows, 0, kSegWater), 0.9) << "water strip of " << rows;
  }
  for (bool joined : {false, true}) {
    const auto line = SegmentIce(ShoreBandFrame(4, true, 0, joined, 9), roi, PipelineLike());
    EXPECT_GT(BandShare(line.mask, 4, 0, kSegWater), 0.9)
        << "a 4-row ice line along the shore, " << (joined ? "joined" : "not joined");
  }
}

// A shore lead's narrow end: ice from the shore down except a water strip `rows` tall against
// the shore (columns 1400..1460: 90 work pixels, under the minimum component of its ROI), and
// open water below row 250.
cv::Mat ShoreStripFrame(int rows, unsigned seed) {
  cv::Mat img(400, 1920, CV_8UC3);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 3.0);
  for (int r = 0; r < img.rows; ++r) {
    for (int c = 0; c < img.cols; ++c) {
      cv::Vec3d bgr(206, 203, 199);  // grey ice
      if (r < 100) {
        const double g = ((r / 3 + c / 3) % 2) ? 120 : 95;  // grass and gravel
        bgr = cv::Vec3d(g - 15, g, g + 5);
      } else if (r >= 250 || (r < 100 + rows && c >= 1400 && c < 1460)) {
        bgr = cv::Vec3d(175, 160, 148);  // water
      }
      img.at<cv::Vec3b>(r, c) = cv::Vec3b(cv::saturate_cast<uchar>(bgr[0] + noise(rng)),
                                          cv::saturate_cast<uchar>(bgr[1] + noise(rng)),
                                          cv::saturate_cast<uchar>(bgr[2] + noise(rng)));
    }
  }
  return img;
}

// A small blue water piece against the shore is a strip of the lead between shore ice and the
// shore, not noise: it stays water. With the rule off (shore_water_max_b below Lab b's range)
// it is absorbed, as any small component.
TEST(Segmentation, ASmallBlueWaterPieceAgainstTheShoreStaysWater) {
  cv::Mat1b roi(400, 1920, static_cast<unsigned char>(0));
  roi.rowRange(100, roi.rows).setTo(255);
  SegmentationOptions o = PipelineLike();
  o.min_component_fraction = 0.001;  // 144 work pixels: the 6-row piece is 90
  const cv::Rect piece(1404, 100, 52, 6);
  const auto share = [&](const cv::Mat1b& mask) {
    return static_cast<double>(cv::countNonZero(mask(piece) == kSegWater)) /
           static_cast<double>(piece.area());
  };
  const cv::Mat frame = ShoreStripFrame(6, 11);
  const auto kept = SegmentIce(frame, roi, o);
  ASSERT_TRUE(kept.stats.split) << kept.stats.decision;
  EXPECT_GT(share(kept.mask), 0.8) << "the blue piece against the shore";

  SegmentationOptions off = o;
  off.shore_water_max_b = -200.0;
  EXPECT_EQ(share(SegmentIce(frame, roi, off).mask), 0.0) << "without the rule";
}

// Open water with a floe (rows 200.., columns 900..1400) whose west tip tapers from 8 rows to
// none over 120 columns (a far view of a floe's pointed end, as in reservoir-a's 2027-02-25),
// and, apart from it, a thin ice line 4 rows tall and 150 columns long.
cv::Mat FloeTipFrame(unsigned seed) {
  cv::Mat img(400, 1920, CV_8UC3);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 3.0);
  for (int r = 0; r < img.rows; ++r) {
    for (int c = 0; c < img.cols; ++c) {
      const bool floe = r >= 200 && c >= 900 && c < 1400;
      const double half = c >= 780 && c < 900 ? 4.0 * (c - 780) / 120.0 : 0.0;
      const bool tip = std::abs(r - 205.0) < half;
      const bool line = r >= 100 && r < 104 && c >= 300 && c < 450;
      const cv::Vec3d bgr = floe || tip || line ? cv::Vec3d(150, 152, 152) : cv::Vec3d(120, 96, 70);
      img.at<cv::Vec3b>(r, c) = cv::Vec3b(cv::saturate_cast<uchar>(bgr[0] + noise(rng)),
                                          cv::saturate_cast<uchar>(bgr[1] + noise(rng)),
                                          cv::saturate_cast<uchar>(bgr[2] + noise(rng)));
    }
  }
  return img;
}

// The opening must not eat a floe's thin tip where it continues the floe (without this rule the
// opening takes all of it); a thin line of ice on its own is still removed.
TEST(Segmentation, AFloesThinTipSurvivesTheMorphology) {
  const cv::Mat frame = FloeTipFrame(10);
  const auto res = SegmentIce(frame, cv::Mat(), PipelineLike());
  ASSERT_TRUE(res.stats.split) << res.stats.decision;
  long tip = 0, tip_ice = 0;
  for (int c = 820; c < 900; ++c) {  // the tip where it is over 2.6 rows tall
    const double half = 4.0 * (c - 780) / 120.0;
    for (int r = 0; r < res.mask.rows; ++r) {
      if (std::abs(r - 205.0) >= half - 0.5) continue;
      ++tip;
      tip_ice += res.mask(r, c) == kSegIce;
    }
  }
  EXPECT_GT(static_cast<double>(tip_ice) / tip, 0.8);
  const cv::Mat1b line = res.mask(cv::Rect(300, 100, 150, 4));
  EXPECT_EQ(cv::countNonZero(line == kSegIce), 0);

  SegmentationOptions without = PipelineLike();
  without.max_tip_rescue_px = 0;
  const auto old = SegmentIce(frame, cv::Mat(), without);
  const cv::Mat1b thin_part = old.mask(cv::Rect(780, 195, 100, 21));
  EXPECT_EQ(cv::countNonZero(thin_part == kSegIce), 0) << "the opening alone keeps the tip";
}

// A real frame of ../shared/ice-images with its ROI and a mask (label or reference) beside it.
struct RealFrame {
  cv::Mat image;
  cv::Mat1b roi, mask;
};

RealFrame ReadRealFrame(const std::string& name, const std::string& ext,
                        const std::string& mask_suffix) {
  const std::string base = kImages + name;
  return {cv::imread(base + ext), cv::imread(base + "_roi.png", 0),
          cv::imread(base + mask_suffix, 0)};
}

TEST(Segmentation, RealOpenWaterHasNoIce) {
  const cv::Mat img = cv::imread(kImages + "stmoritz-ptz-2018-11-30-open-water.jpg");
  const cv::Mat roi = cv::imread(kImages + "stmoritz-ptz-2018-11-30-open-water_roi.png", 0);
  ASSERT_FALSE(img.empty());
  ASSERT_FALSE(roi.empty());
  const auto res = SegmentIce(img, roi);
  // Grey, yellowish water under a shore of trees and some snow: no colour says water, and the
  // tree line's reflection is no sheet (far darker than the snow). Water or undecided, not ice.
  EXPECT_LT(res.stats.ice_pixels, 0.02 * res.stats.roi_pixels) << res.stats.decision;
}

// The melt-season crop: snow-covered and bare ice beside dark, neutral open water. The split
// rests on brightness (three levels: water, bare ice, snow). This frame was looked at while the
// brightness split was built (bench/ACCURACY_NOTES.md finding 28), so it is a regression check,
// not evidence of generality.
TEST(Segmentation, RealMeltIceBesideDarkWater) {
  const RealFrame f = ReadRealFrame("stmoritz-ptz-2019-05-07-melt", ".png", "_label.png");
  ASSERT_FALSE(f.image.empty());
  ASSERT_FALSE(f.mask.empty());
  const auto res = SegmentIce(f.image, f.roi);
  EXPECT_TRUE(res.stats.by_brightness) << res.stats.decision;
  EXPECT_GT(LabelIoU(res.mask, f.mask, kSegIce, 2, f.mask != 0), 0.85) << res.stats.decision;
}

// The RIce-Net output is not ground truth (a model's blocky prediction): the checks are loose.
// Measured: ice fraction 0.627 (RIce-Net 0.665), agreement 0.94. The bands leave room for tuning
// but catch a flipped or collapsed classification (agreement would drop below ~0.4).
TEST(Segmentation, RealMilwaukeeShoreIce) {
  const RealFrame f =
      ReadRealFrame("usgs-milwaukee-river-2024-01-13", ".jpg", "_ricenet-prediction_idx.png");
  ASSERT_FALSE(f.image.empty());
  ASSERT_FALSE(f.mask.empty());
  const auto res = SegmentIce(f.image, f.roi);
  EXPECT_GT(res.stats.ice_fraction, 0.50);
  EXPECT_LT(res.stats.ice_fraction, 0.80);
  EXPECT_GT(MaskAgreement(res.mask, f.mask), 0.85);
}

TEST(Segmentation, IoUAndAgreementHelpers) {
  cv::Mat1b a(4, 4, static_cast<uchar>(1)), b(4, 4, static_cast<uchar>(1));
  a(cv::Rect(0, 0, 2, 4)).setTo(2);
  b(cv::Rect(0, 0, 1, 4)).setTo(2);
  EXPECT_DOUBLE_EQ(LabelIoU(a, b, 2, 2), 0.5);
  EXPECT_DOUBLE_EQ(MaskAgreement(a, b), 12.0 / 16.0);
}

}  // namespace
}  // namespace icewatch::measure
