// The optional appearance fields of issue 18: strict parsing (errors name the JSON path and the
// range), rendering (overcast snow at mid-grey, water body colour, mirror reflection of
// landmarks and the tree line, wetness, ripple), the default look unchanged, and the random
// draw (deterministic, in range, every class reachable, rendered lightness inside the real
// frames' CIELAB ranges).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "sim/appearance_random.h"
#include "sim/renderer.h"
#include "sim/scenario.h"

namespace icewatch::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
const std::string kPath = std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json";

nlohmann::json Doc() {
  std::ifstream in(kPath);
  return nlohmann::json::parse(in);
}

std::string ErrorOf(const nlohmann::json& doc) {
  try {
    ParseScenario(doc.dump(), "a.json");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

RenderOptions Exact() {
  RenderOptions o;
  o.noise = false;
  o.jpeg = false;
  return o;
}

nlohmann::json ToJson(const Eigen::Vector3f& v) { return {v.x(), v.y(), v.z()}; }

// An appearance as scenario JSON (every field, the optional ones included).
nlohmann::json ToJson(const Appearance& a) {
  return {{"sun_azimuth_deg", a.sun_azimuth_deg},
          {"sun_elevation_deg", a.sun_elevation_deg},
          {"fog_visibility_m", a.fog_visibility_m},
          {"noise_sigma", a.noise_sigma},
          {"jpeg_quality", a.jpeg_quality},
          {"glare", a.glare},
          {"sky", a.sky == SkyKind::kOvercast ? "overcast" : "clear"},
          {"light", a.light},
          {"water_bgr", ToJson(a.water_bgr)},
          {"reflection", a.reflection},
          {"ripple", a.ripple},
          {"snow_bgr", ToJson(a.snow_bgr)},
          {"grey_ice_bgr", ToJson(a.grey_ice_bgr)},
          {"clear_ice_bgr", ToJson(a.clear_ice_bgr)},
          {"wet", a.wet},
          {"treeline_m", a.treeline_m},
          {"land_snow", a.land_snow}};
}

// ---- parsing ----

TEST(AppearanceParseTest, OldFilesGetTheFirstPalette) {
  const Scenario s = LoadScenario(kPath);
  const Appearance a = s.ice[3].appearance;
  EXPECT_EQ(a.sky, SkyKind::kClear);
  EXPECT_EQ(a.light, 1.0);
  EXPECT_EQ(a.water_bgr, Eigen::Vector3f(78, 66, 48));
  EXPECT_EQ(a.reflection, 0.0);
  EXPECT_EQ(a.ripple, 1.0);
  EXPECT_EQ(a.snow_bgr, Eigen::Vector3f(238, 238, 234));
  EXPECT_EQ(a.grey_ice_bgr, Eigen::Vector3f(152, 152, 148));
  EXPECT_EQ(a.clear_ice_bgr, Eigen::Vector3f(66, 62, 56));
  EXPECT_EQ(a.wet, 0.0);
  EXPECT_EQ(a.treeline_m, 0.0);
  EXPECT_DOUBLE_EQ(a.fog_visibility_m, 900.0);  // the epoch's own override still applies
}

TEST(AppearanceParseTest, TopLevelFieldsAndEpochOverridesMerge) {
  auto doc = Doc();
  doc["appearance"]["sky"] = "overcast";
  doc["appearance"]["light"] = 0.6;
  doc["appearance"]["water_bgr"] = {50, 60, 55};
  doc["appearance"]["treeline_m"] = 18;
  doc["ice"][2]["appearance"] = {{"sky", "clear"}, {"wet", 0.4}, {"snow_bgr", {200, 205, 210}}};
  doc["ice"][4]["appearance"]["reflection"] = 0.8;
  doc["ice"][4]["appearance"]["ripple"] = 0.0;
  const Scenario s = ParseScenario(doc.dump(), "a.json");
  EXPECT_EQ(s.appearance.sky, SkyKind::kOvercast);
  EXPECT_DOUBLE_EQ(s.appearance.light, 0.6);
  EXPECT_EQ(s.appearance.water_bgr, Eigen::Vector3f(50, 60, 55));
  const Appearance& snow = s.ice[2].appearance;
  EXPECT_EQ(snow.sky, SkyKind::kClear);  // overridden
  EXPECT_DOUBLE_EQ(snow.light, 0.6);     // inherited
  EXPECT_DOUBLE_EQ(snow.wet, 0.4);
  EXPECT_EQ(snow.snow_bgr, Eigen::Vector3f(200, 205, 210));
  EXPECT_DOUBLE_EQ(snow.treeline_m, 18.0);
  const Appearance& glare = s.ice[4].appearance;
  EXPECT_DOUBLE_EQ(glare.reflection, 0.8);
  EXPECT_DOUBLE_EQ(glare.ripple, 0.0);
  EXPECT_TRUE(glare.glare);  // the file's own override
  EXPECT_EQ(s.ice[1].appearance.sky, SkyKind::kOvercast);
  EXPECT_DOUBLE_EQ(s.ice[1].appearance.reflection, 0.0);
}

TEST(AppearanceParseTest, ErrorsNameThePathAndTheRange) {
  struct Case {
    const char* key;
    nlohmann::json value;
    bool in_epoch;
    const char* want;
  };
  const Case cases[] = {
      {"light", 2.0, false, "$.appearance.light: expected a number in [0.3, 1.5], got 2"},
      {"light", 0.1, true, "$.ice[1].appearance.light: expected a number in [0.3, 1.5]"},
      {"sky", "cloudy", false, "$.appearance.sky: expected \"clear\" or \"overcast\""},
      {"sky", 3, true, "$.ice[1].appearance.sky: expected a string"},
      {"water_bgr", {1, 2}, false, "$.appearance.water_bgr: expected [b, g, r]"},
      {"water_bgr",
       {1, 2, 300},
       true,
       "$.ice[1].appearance.water_bgr[2]: expected a number in [0, 255], got 300"},
      {"snow_bgr", "white", false, "$.appearance.snow_bgr: expected an array"},
      {"grey_ice_bgr",
       {1, -2, 3},
       true,
       "$.ice[1].appearance.grey_ice_bgr[1]: expected a number in [0, 255]"},
      {"clear_ice_bgr", {1, 2, "x"}, false, "$.appearance.clear_ice_bgr[2]: expected a number"},
      {"reflection", 1.5, false, "$.appearance.reflection: expected a number in [0, 1], got 1.5"},
      {"ripple", -1, true, "$.ice[1].appearance.ripple: expected a number in [0, 2], got -1"},
      {"wet", 2, false, "$.appearance.wet: expected a number in [0, 1], got 2"},
      {"treeline_m", 41, true,
       "$.ice[1].appearance.treeline_m: expected a number in [0, 40], got 41"},
  };
  for (const Case& c : cases) {
    auto doc = Doc();
    if (c.in_epoch) {
      doc["ice"][1]["appearance"][c.key] = c.value;
    } else {
      doc["appearance"][c.key] = c.value;
    }
    const std::string err = ErrorOf(doc);
    EXPECT_NE(err.find(std::string("a.json: ") + c.want), std::string::npos)
        << c.key << " = " << c.value.dump() << ": " << err;
  }
}

// ---- rendering ----

struct View {
  int camera;
  TruePointing pointing;
  const char* time;
};

// Renders one view of reservoir-a with the given appearance fields set at the top level and in
// every epoch (so epoch overrides do not mask them).
RenderedFrame RenderWith(const nlohmann::json& fields, const View& view,
                         const char* surface = nullptr) {
  auto doc = Doc();
  for (auto& e : doc["ice"]) {
    e["appearance"] = nlohmann::json::object();
    if (surface) e["surface"] = surface;
  }
  for (const auto& [k, v] : fields.items()) doc["appearance"][k] = v;
  const Scenario s = ParseScenario(doc.dump(), "a.json");
  const Renderer r(s, Exact());
  return r.Render(s.cameras[view.camera], view.pointing, ParseIsoTime(view.time));
}

// Mean CIELAB (L* 0..100) of the pixels of class cls, eroded away from edges and slush.
cv::Vec3d MeanLab(const RenderedFrame& f, std::uint8_t cls, int erode = 4) {
  cv::Mat m = f.truth_mask == cls;
  if (erode > 0) cv::erode(m, m, cv::Mat(), cv::Point(-1, -1), erode);
  cv::Mat fl, lab;
  f.image.convertTo(fl, CV_32F, 1.0 / 255.0);
  cv::cvtColor(fl, lab, cv::COLOR_BGR2Lab);
  const cv::Scalar s = cv::mean(lab, m);
  return {s[0], s[1], s[2]};
}

double MeanGrey(const cv::Mat& image, const cv::Mat& mask) {
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  return cv::mean(grey, mask)[0];
}

const View kSnowView{0, {20.0, 5.0, 0.0, 0.0}, "2026-12-21T10:00:00Z"};
const View kGreyView{0, {330.0, 6.0, 0.0, 0.0}, "2026-12-06T10:00:00Z"};
const View kWaterView{1, {340.0, 2.0, 0.0, 0.0}, "2026-11-26T10:00:00Z"};

TEST(AppearanceRenderTest, DefaultsWrittenOutRenderLikeAnOldFile) {
  const Appearance defaults;
  nlohmann::json fields = ToJson(defaults);
  const Scenario s = LoadScenario(kPath);
  // Keep the file's own required fields, add every optional field at its default.
  for (const char* k : {"sun_azimuth_deg", "sun_elevation_deg", "fog_visibility_m", "noise_sigma",
                        "jpeg_quality", "glare"}) {
    fields.erase(k);
  }
  for (const View& v : {kSnowView, kGreyView, kWaterView}) {
    const Renderer old_renderer(s, Exact());
    const RenderedFrame a =
        old_renderer.Render(s.cameras[v.camera], v.pointing, ParseIsoTime(v.time));
    auto doc = Doc();
    for (const auto& [k, val] : fields.items()) doc["appearance"][k] = val;
    const Scenario t = ParseScenario(doc.dump(), "a.json");
    const Renderer new_renderer(t, Exact());
    const RenderedFrame b =
        new_renderer.Render(t.cameras[v.camera], v.pointing, ParseIsoTime(v.time));
    EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0.0) << v.time;
    EXPECT_EQ(cv::countNonZero(a.truth_mask != b.truth_mask), 0) << v.time;
  }
}

TEST(AppearanceRenderTest, OvercastSnowIsMidGreyUnderAGreySky) {
  const RenderedFrame sun = RenderWith({}, kSnowView);
  const RenderedFrame dull = RenderWith({{"sky", "overcast"}, {"light", 0.65}}, kSnowView);
  const cv::Vec3d snow_sun = MeanLab(sun, kMaskIce), snow_dull = MeanLab(dull, kMaskIce);
  EXPECT_GT(snow_sun[0], 75.0);   // the first palette's bright snow
  EXPECT_GT(snow_dull[0], 46.0);  // issue 18's real overcast frames: L* 46-66
  EXPECT_LT(snow_dull[0], 66.0);
  const cv::Vec3d sky_sun = MeanLab(sun, kMaskSky, 0), sky_dull = MeanLab(dull, kMaskSky, 0);
  EXPECT_LT(sky_sun[2], -4.0);  // blue
  EXPECT_LT(std::abs(sky_dull[1]), 2.0);
  EXPECT_LT(std::abs(sky_dull[2]), 2.5);        // grey
  EXPECT_GT(sky_dull[0], snow_dull[0] + 10.0);  // the sky stays lighter than the dull snow
  EXPECT_EQ(cv::countNonZero(sun.truth_mask != dull.truth_mask), 0);
}

TEST(AppearanceRenderTest, OvercastHasNoSunGlowAndNoGlare) {
  // Looking into the low sun over open water with glare on: glow and glitter; overcast: neither.
  const nlohmann::json sunny = {
      {"sun_azimuth_deg", 340.0}, {"sun_elevation_deg", 3.0}, {"glare", true}};
  nlohmann::json grey = sunny;
  grey["sky"] = "overcast";
  const RenderedFrame a = RenderWith(sunny, kWaterView);
  const RenderedFrame b = RenderWith(grey, kWaterView);
  cv::Mat grey_a, grey_b;
  cv::cvtColor(a.image, grey_a, cv::COLOR_BGR2GRAY);
  cv::cvtColor(b.image, grey_b, cv::COLOR_BGR2GRAY);
  const cv::Mat water_a = a.truth_mask == kMaskWater;
  ASSERT_GT(cv::countNonZero(water_a), 10000);
  EXPECT_GT(cv::countNonZero((grey_a >= 250) & water_a), 100);  // glitter
  EXPECT_EQ(cv::countNonZero((grey_b >= 250) & water_a), 0);
  double max_sky_a, max_sky_b;
  cv::minMaxLoc(grey_a, nullptr, &max_sky_a, nullptr, nullptr, a.truth_mask == kMaskSky);
  cv::minMaxLoc(grey_b, nullptr, &max_sky_b, nullptr, nullptr, b.truth_mask == kMaskSky);
  EXPECT_GT(max_sky_a, 240.0);  // the glow around the sun
  EXPECT_LT(max_sky_b, 225.0);
}

TEST(AppearanceRenderTest, WaterBodyColourAndLightChangeTheWater) {
  const RenderedFrame blue = RenderWith({}, kWaterView);
  const RenderedFrame green = RenderWith({{"water_bgr", {40, 95, 60}}}, kWaterView);
  const cv::Vec3d b = MeanLab(blue, kMaskWater), g = MeanLab(green, kMaskWater);
  EXPECT_LT(g[1], b[1] - 4.0);  // a*: greener
  EXPECT_GT(g[2], b[2] + 4.0);  // b*: less blue
  // Everything else stays: the sky, the land and the mask.
  const cv::Vec3d sky_b = MeanLab(blue, kMaskSky, 0), sky_g = MeanLab(green, kMaskSky, 0);
  EXPECT_NEAR(sky_b[0], sky_g[0], 1e-9);
  EXPECT_EQ(cv::countNonZero(blue.truth_mask != green.truth_mask), 0);
  const RenderedFrame dim = RenderWith({{"light", 0.5}}, kWaterView);
  EXPECT_LT(MeanLab(dim, kMaskLand)[0], MeanLab(blue, kMaskLand)[0] - 10.0);
}

// The landmark box at (0, 130) (8 m high, 12 m wide) seen mirrored in the water: the camera
// looks at the mirror image of a point on its front face, 4 m up; the ray meets the water plane
// in front of the box, and the reflected ray goes on to that point.
TEST(AppearanceRenderTest, MirrorShowsTheLandmarkOnTheWaterBelowIt) {
  const Scenario s = LoadScenario(kPath);
  const ScenarioCamera& cam = s.cameras[1];
  const Eigen::Vector3d mirror_point(0.0, 124.2, s.surface_up_m - 4.0);
  const Eigen::Vector3d v = mirror_point - cam.enu;
  View view{1, {}, "2026-11-26T10:00:00Z"};
  view.pointing.azimuth_deg = std::atan2(v.x(), v.y()) / kDeg;
  view.pointing.depression_deg = std::atan2(-v.z(), std::hypot(v.x(), v.y())) / kDeg;
  view.pointing.roll_deg = cam.truth.roll_deg;
  view.pointing.zoom = 0.5;
  const nlohmann::json calm = {{"reflection", 1.0}, {"ripple", 0.0}};
  const RenderedFrame flat = RenderWith({{"ripple", 0.0}}, view);
  const RenderedFrame mirror = RenderWith(calm, view);
  const int u = static_cast<int>(
      std::lround((cam.sensor.width - 1) / 2.0 + cam.truth.principal_offset_px.x()));
  const int r = static_cast<int>(
      std::lround((cam.sensor.height - 1) / 2.0 + cam.truth.principal_offset_px.y()));
  const cv::Rect patch(u - 3, r - 3, 7, 7);
  ASSERT_EQ(cv::countNonZero(mirror.truth_mask(patch) != kMaskWater), 0) << "not water";
  const cv::Scalar sky_reflection = cv::mean(flat.image(patch));
  const cv::Scalar box_reflection = cv::mean(mirror.image(patch));
  // The box is [40, 90, 120] BGR: the mirror image is far darker and redder than the sky's.
  EXPECT_LT(box_reflection[0], sky_reflection[0] - 60.0);
  EXPECT_GT(box_reflection[2] - box_reflection[0], 15.0);
  // Above the box the sky's mirror image is unchanged: the reflected ray passes over its top
  // (8 m); below the box's mirrored top the patch is the box (checked above). A pixel column
  // higher up, nearer the shore, shows the box's upper part.
  EXPECT_EQ(cv::countNonZero(flat.truth_mask != mirror.truth_mask), 0);
}

TEST(AppearanceRenderTest, TreeLineStandsBeyondTheShoreAndIsMirroredOnCalmWater) {
  const RenderedFrame bare = RenderWith({{"ripple", 0.0}}, kWaterView);
  const RenderedFrame trees = RenderWith({{"treeline_m", 20.0}, {"ripple", 0.0}}, kWaterView);
  const RenderedFrame mirrored =
      RenderWith({{"treeline_m", 20.0}, {"ripple", 0.0}, {"reflection", 0.9}}, kWaterView);
  // Direct view: trees replace sky (never water or ice) above the far shore.
  const cv::Mat water_or_ice_bare = (bare.truth_mask == kMaskWater) | (bare.truth_mask == kMaskIce);
  const cv::Mat water_or_ice_trees =
      (trees.truth_mask == kMaskWater) | (trees.truth_mask == kMaskIce);
  EXPECT_EQ(cv::countNonZero(water_or_ice_bare != water_or_ice_trees), 0);
  const int sky_bare = cv::countNonZero(bare.truth_mask == kMaskSky);
  const int sky_trees = cv::countNonZero(trees.truth_mask == kMaskSky);
  EXPECT_LT(sky_trees, sky_bare - 20000);
  const cv::Mat tree_px = (bare.truth_mask == kMaskSky) & (trees.truth_mask == kMaskLand);
  const double tree_grey = MeanGrey(trees.image, tree_px);
  EXPECT_LT(tree_grey, 90.0);
  // Without reflection the water is as before; with it, the water below the far shore takes
  // the trees' dark colour.
  const cv::Mat water = bare.truth_mask == kMaskWater;
  ASSERT_GT(cv::countNonZero(water), 20000);
  EXPECT_EQ(cv::norm(bare.image, trees.image, cv::NORM_INF, water), 0.0);
  cv::Mat grey_bare, grey_mirror;
  cv::cvtColor(bare.image, grey_bare, cv::COLOR_BGR2GRAY);
  cv::cvtColor(mirrored.image, grey_mirror, cv::COLOR_BGR2GRAY);
  cv::Mat darker = (grey_mirror + 40 < grey_bare) & water;
  const double dark_share = cv::countNonZero(darker) / static_cast<double>(cv::countNonZero(water));
  EXPECT_GT(dark_share, 0.05);
  EXPECT_NEAR(MeanGrey(mirrored.image, darker), tree_grey, 35.0);
  // The mirror image lies below the shore: in every column, the darkened water rows are the
  // ones nearest the far shore (the first water rows from the top), not the near water.
  int columns = 0, ordered = 0;
  for (int u = 0; u < water.cols; u += 40) {
    int first_water = -1, last_dark = -1, first_dark = -1;
    for (int v = 0; v < water.rows; ++v) {
      if (!water.at<std::uint8_t>(v, u)) continue;
      if (first_water < 0) first_water = v;
      if (darker.at<std::uint8_t>(v, u)) {
        if (first_dark < 0) first_dark = v;
        last_dark = v;
      }
    }
    if (first_dark < 0) continue;
    ++columns;
    const int water_rows = cv::countNonZero(water.col(u));
    if (first_dark - first_water < 10 && last_dark - first_water < 0.8 * water_rows) ++ordered;
  }
  EXPECT_GT(columns, 10);
  EXPECT_GE(ordered, columns * 9 / 10);
}

TEST(AppearanceRenderTest, RippleBlursAndWetnessDarkens) {
  const nlohmann::json base = {{"treeline_m", 20.0}, {"reflection", 0.9}};
  nlohmann::json flat = base, rough = base;
  flat["ripple"] = 0.0;
  rough["ripple"] = 2.0;
  const RenderedFrame a = RenderWith(flat, kWaterView);
  const RenderedFrame b = RenderWith(rough, kWaterView);
  // Ripples add texture to the open water (local standard deviation of grey).
  const auto local_sd = [](const RenderedFrame& f) {
    cv::Mat grey, g32, mean, sq;
    cv::cvtColor(f.image, grey, cv::COLOR_BGR2GRAY);
    grey.convertTo(g32, CV_32F);
    cv::blur(g32, mean, cv::Size(5, 5));
    cv::blur(g32.mul(g32), sq, cv::Size(5, 5));
    cv::Mat var = sq - mean.mul(mean);
    cv::Mat water = f.truth_mask == kMaskWater;
    cv::erode(water, water, cv::Mat(), cv::Point(-1, -1), 3);
    return std::sqrt(std::max(0.0, cv::mean(var, water)[0]));
  };
  EXPECT_GT(local_sd(b), local_sd(a) + 1.0);
  const RenderedFrame dry = RenderWith({}, kSnowView);
  const RenderedFrame wet = RenderWith({{"wet", 0.8}}, kSnowView);
  EXPECT_LT(MeanLab(wet, kMaskIce)[0], MeanLab(dry, kMaskIce)[0] - 10.0);
  const RenderedFrame wet_grey = RenderWith({{"wet", 0.8}}, kGreyView);
  const RenderedFrame dry_grey = RenderWith({}, kGreyView);
  EXPECT_LT(MeanLab(wet_grey, kMaskIce)[0], MeanLab(dry_grey, kMaskIce)[0] - 3.0);
}

TEST(AppearanceRenderTest, SurfaceColourOverridesApply) {
  const RenderedFrame snow = RenderWith({{"snow_bgr", {120, 130, 140}}}, kSnowView);
  const cv::Scalar s = cv::mean(snow.image, snow.truth_mask == kMaskIce);
  EXPECT_LT(s[0], s[2] - 10.0);  // warmer than the default's neutral white
  EXPECT_LT(s[2], 160.0);
  const RenderedFrame grey = RenderWith({{"grey_ice_bgr", {60, 60, 60}}}, kGreyView);
  EXPECT_LT(MeanLab(grey, kMaskIce)[0], 35.0);
  const RenderedFrame clear = RenderWith({{"clear_ice_bgr", {20, 20, 20}}}, kGreyView, "clear");
  const RenderedFrame clear_default = RenderWith({}, kGreyView, "clear");
  EXPECT_LT(MeanLab(clear, kMaskIce)[0], MeanLab(clear_default, kMaskIce)[0] - 5.0);
}

TEST(AppearanceRenderTest, LandSnowWhitensTheOpenGroundOnly) {
  // Overcast dull snow: the land's snow must match the lake's snow under the same light.
  const nlohmann::json dull = {{"sky", "overcast"}, {"light", 0.6}};
  nlohmann::json half = dull, full = dull;
  half["land_snow"] = 0.5;
  full["land_snow"] = 1.0;
  const RenderedFrame bare = RenderWith(dull, kSnowView);
  const RenderedFrame part = RenderWith(half, kSnowView);
  const RenderedFrame white = RenderWith(full, kSnowView);
  // The truth mask is the same: snow on land is land.
  EXPECT_EQ(cv::countNonZero(bare.truth_mask != white.truth_mask), 0);
  // Water, ice and sky pixels are untouched.
  const cv::Mat not_land = bare.truth_mask != kMaskLand;
  EXPECT_EQ(cv::norm(bare.image, white.image, cv::NORM_INF, not_land), 0.0);
  // Bare land is far darker than the snow on the lake; fully snow-covered land is within a few
  // L* of it; half covered lies between, with a share of its pixels near the snow's lightness.
  const double snow_l = MeanLab(bare, kMaskIce)[0];
  const double bare_l = MeanLab(bare, kMaskLand)[0];
  const double white_l = MeanLab(white, kMaskLand)[0];
  const double part_l = MeanLab(part, kMaskLand)[0];
  EXPECT_LT(bare_l, snow_l - 15.0);
  EXPECT_NEAR(white_l, snow_l, 5.0);
  EXPECT_GT(part_l, bare_l + 5.0);
  EXPECT_LT(part_l, white_l - 5.0);
  // Neutral: the snow on land takes snow_bgr's colour, not the grass's.
  const cv::Vec3d lab = MeanLab(white, kMaskLand);
  EXPECT_LT(std::hypot(lab[1], lab[2]), 4.0);
}

// ---- the random draw ----

TEST(RandomAppearanceTest, DeterministicInSeedAndSurface) {
  for (unsigned seed : {0u, 1u, 17u, 4000000000u}) {
    for (IceSurface s : {IceSurface::kClear, IceSurface::kGrey, IceSurface::kSnow}) {
      EXPECT_EQ(ToJson(RandomAppearance(seed, s)), ToJson(RandomAppearance(seed, s)));
    }
  }
  EXPECT_NE(ToJson(RandomAppearance(1, IceSurface::kSnow)),
            ToJson(RandomAppearance(2, IceSurface::kSnow)));
  EXPECT_NE(ToJson(RandomAppearance(1, IceSurface::kSnow)),
            ToJson(RandomAppearance(1, IceSurface::kGrey)));
}

TEST(RandomAppearanceTest, FieldsPassTheScenarioReadersRanges) {
  auto doc = Doc();
  for (unsigned seed = 0; seed < 300; ++seed) {
    for (IceSurface s : {IceSurface::kClear, IceSurface::kGrey, IceSurface::kSnow}) {
      const Appearance a = RandomAppearance(seed, s);
      doc["appearance"] = ToJson(a);
      const std::string err = ErrorOf(doc);
      ASSERT_EQ(err, "") << "seed " << seed;
      EXPECT_GE(a.fog_visibility_m, 350.0);
      EXPECT_LE(a.sun_elevation_deg, 28.0);
      EXPECT_GE(a.sun_elevation_deg, 2.0);
      EXPECT_GE(a.noise_sigma, 1.0);
      EXPECT_LE(a.noise_sigma, 3.5);
      // Water body colours inside the real frames' a*/b* span (issue 18's table).
      const Eigen::Vector3d lab = LabFromBgr(a.water_bgr);
      EXPECT_GE(lab.y(), -13.5) << seed;
      EXPECT_LE(lab.y(), 3.5) << seed;
      EXPECT_GE(lab.z(), -17.0) << seed;
      EXPECT_LE(lab.z(), 10.5) << seed;
      if (a.sky == SkyKind::kOvercast) {
        EXPECT_FALSE(a.glare);
      }
      if (s != IceSurface::kGrey) {
        EXPECT_LE(a.wet, 0.6);
      }
    }
  }
}

TEST(RandomAppearanceTest, LandSnowFollowsTheSeason) {
  int snowy[3] = {0, 0, 0};  // snow lake, grey ice, open water
  constexpr int kSeeds = 400;
  for (unsigned seed = 0; seed < kSeeds; ++seed) {
    const Appearance snow = RandomAppearance(seed, IceSurface::kSnow);
    const Appearance grey = RandomAppearance(seed, IceSurface::kGrey);
    const Appearance open = RandomAppearance(seed, IceSurface::kGrey, false);
    for (const Appearance* a : {&snow, &grey, &open}) {
      ASSERT_GE(a->land_snow, 0.0);
      ASSERT_LE(a->land_snow, 1.0);
    }
    snowy[0] += snow.land_snow >= 0.5;
    snowy[1] += grey.land_snow >= 0.5;
    snowy[2] += open.land_snow >= 0.5;
    // The land-snow draw is the last: every other field is the same without ice.
    nlohmann::json g = ToJson(grey), o = ToJson(open);
    g.erase("land_snow");
    o.erase("land_snow");
    EXPECT_EQ(g, o) << seed;
  }
  EXPECT_GT(snowy[0], 0.8 * kSeeds);
  EXPECT_GT(snowy[1], 0.25 * kSeeds);
  EXPECT_LT(snowy[1], 0.55 * kSeeds);
  EXPECT_LT(snowy[2], 0.2 * kSeeds);
  EXPECT_GT(snowy[2], 0);
}

TEST(RandomAppearanceTest, EveryClassPartIsReachable) {
  std::set<std::string> parts;
  for (unsigned seed = 0; seed < 200; ++seed) {
    for (IceSurface s : {IceSurface::kClear, IceSurface::kGrey, IceSurface::kSnow}) {
      std::stringstream in(AppearanceClass(RandomAppearance(seed, s), s));
      std::string part;
      while (std::getline(in, part, ',')) {
        if (!part.empty() && part[0] == ' ') part.erase(0, 1);
        parts.insert(part);
      }
    }
  }
  for (const char* want : {"snow bright",
                           "snow dull",
                           "snow wet",
                           "grey ice",
                           "grey ice wet",
                           "clear ice",
                           "sun",
                           "low sun",
                           "low sun glare",
                           "overcast",
                           "water blue",
                           "water grey",
                           "water dark",
                           "water green",
                           "water brown",
                           "water blue mirror",
                           "water grey mirror",
                           "water dark mirror",
                           "water green mirror",
                           "water brown mirror",
                           "fog",
                           "haze"}) {
    EXPECT_EQ(parts.count(want), 1u) << want;
  }
}

TEST(RandomAppearanceTest, ClassNamesReadTheFields) {
  Appearance a;
  EXPECT_EQ(AppearanceClass(a, IceSurface::kClear), "clear ice, sun, water blue");
  EXPECT_EQ(AppearanceClass(a, IceSurface::kSnow), "snow bright, sun, water blue");
  a.sky = SkyKind::kOvercast;
  a.light = 0.6;
  a.water_bgr = {20, 22, 22};
  a.reflection = 0.8;
  a.fog_visibility_m = 3000;
  EXPECT_EQ(AppearanceClass(a, IceSurface::kSnow), "snow dull, overcast, water dark mirror, haze");
  a.wet = 0.5;
  a.fog_visibility_m = 600;
  EXPECT_EQ(AppearanceClass(a, IceSurface::kGrey),
            "grey ice wet, overcast, water dark mirror, fog");
  Appearance low;
  low.sun_elevation_deg = 5;
  low.glare = true;
  low.water_bgr = BgrFromLab(35, -9, 2);
  EXPECT_EQ(AppearanceClass(low, IceSurface::kGrey), "grey ice, low sun glare, water green");
  low.water_bgr = BgrFromLab(35, 1.5, 7);
  EXPECT_EQ(AppearanceClass(low, IceSurface::kGrey), "grey ice, low sun glare, water brown");
  low.water_bgr = BgrFromLab(40, 0, 0);
  EXPECT_EQ(AppearanceClass(low, IceSurface::kGrey), "grey ice, low sun glare, water grey");
}

TEST(RandomAppearanceTest, LabConversionRoundTrips) {
  for (const Eigen::Vector3d& lab : {Eigen::Vector3d(50, 0, 0), Eigen::Vector3d(35, -10, 5),
                                     Eigen::Vector3d(70, 3, -15), Eigen::Vector3d(20, 1, -3)}) {
    const Eigen::Vector3d back = LabFromBgr(BgrFromLab(lab.x(), lab.y(), lab.z()));
    EXPECT_LT((back - lab).norm(), 0.05) << lab.transpose();
  }
  // Against OpenCV's conversion (float BGR in 0..1, L* 0..100).
  cv::Mat px(1, 1, CV_32FC3, cv::Scalar(78 / 255.0, 66 / 255.0, 48 / 255.0)), lab;
  cv::cvtColor(px, lab, cv::COLOR_BGR2Lab);
  const cv::Vec3f cv_lab = lab.at<cv::Vec3f>(0, 0);
  const Eigen::Vector3d mine = LabFromBgr({78, 66, 48});
  EXPECT_NEAR(mine.x(), cv_lab[0], 0.5);
  EXPECT_NEAR(mine.y(), cv_lab[1], 0.5);
  EXPECT_NEAR(mine.z(), cv_lab[2], 0.5);
}

// Rendered, the random draws land in the real frames' lightness ranges: snow at 44-84 (dull
// overcast to sun; the table's 46-66 with margins for texture and fog), grey ice at 28-58.
TEST(RandomAppearanceTest, RenderedIceLightnessMatchesTheRealFrames) {
  int overcast_snow = 0;
  for (unsigned seed = 1; seed <= 6; ++seed) {
    Appearance snow = RandomAppearance(seed, IceSurface::kSnow);
    snow.fog_visibility_m = 20000;  // fog lightens towards the horizon colour: not judged here
    snow.wet = 0.0;
    nlohmann::json fields = ToJson(snow);
    const RenderedFrame f = RenderWith(fields, kSnowView);
    const double l = MeanLab(f, kMaskIce)[0];
    EXPECT_GT(l, 42.0) << "seed " << seed << " " << fields.dump();
    EXPECT_LT(l, 86.0) << "seed " << seed;
    if (snow.sky == SkyKind::kOvercast) {
      ++overcast_snow;
      EXPECT_LT(l, 70.0) << "seed " << seed;
    }
    Appearance grey = RandomAppearance(seed, IceSurface::kGrey);
    grey.fog_visibility_m = 20000;
    grey.wet = 0.0;
    const RenderedFrame g = RenderWith(ToJson(grey), kGreyView);
    const double lg = MeanLab(g, kMaskIce)[0];
    EXPECT_GT(lg, 28.0) << "seed " << seed;
    EXPECT_LT(lg, 58.0) << "seed " << seed;
  }
  EXPECT_GT(overcast_snow, 0);
}

}  // namespace
}  // namespace icewatch::sim
