#include "measure/roll_selfcal.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "measure/disc_scene_testing.h"

namespace icewatch::measure {
namespace {

// Two cameras 150 m apart, 10 m above the surface; at each station both look at an ice disc
// 30 m in radius, 200-280 m out (the station_pipeline geometry in miniature).
constexpr double kDiscRadius = 30.0;
const Eigen::Vector3d kCentreA(-75, 0, 10), kCentreB(75, 0, 10);

CameraView MakeView(const Eigen::Vector3d& centre, const Eigen::Vector2d& target) {
  CameraView v = testing::AimedView(centre, target);
  v.intrinsics.width = 960;
  v.intrinsics.height = 400;
  v.intrinsics.fx = v.intrinsics.fy = 3600.0;
  v.intrinsics.cx = 479.5;
  v.intrinsics.cy = 199.5;
  return v;
}

// One station per disc; the truth renders the masks and edges, the model views carry the roll
// errors (degrees) of cameras 0 and 1.
std::vector<StationResult> MakePatrol(double roll_error_a_deg, double roll_error_b_deg,
                                      const std::vector<PipelineCamera>& cameras,
                                      const StationPipelineOptions& options) {
  const std::vector<Eigen::Vector2d> discs = {{-60, 230}, {-10, 260}, {40, 210}, {80, 250}};
  std::vector<StationResult> out;
  for (std::size_t s = 0; s < discs.size(); ++s) {
    StationResult st;
    st.station = "s";
    st.station += std::to_string(s);
    for (int k = 0; k < 2; ++k) {
      const CameraView truth = MakeView(k == 0 ? kCentreA : kCentreB, discs[s]);
      StationCameraResult c;
      c.camera = k;
      c.mask = testing::DiscMask(truth, discs[s], kDiscRadius);
      c.edges = testing::DiscEdge(truth, discs[s], kDiscRadius, 120, 2.0);
      c.view = truth;
      c.view.angles.roll_rad += DegToRad(k == 0 ? roll_error_a_deg : roll_error_b_deg);
      c.reported_view = c.view;
      st.cameras.push_back(std::move(c));
    }
    CorrectDepressionFromStereo(cameras, 0.0, options, &st);
    out.push_back(std::move(st));
  }
  return out;
}

std::vector<PipelineCamera> Cameras() {
  std::vector<PipelineCamera> cams(2);
  cams[0].id = std::string("cam-a");
  cams[0].center_in_enu = kCentreA;
  cams[1].id = std::string("cam-b");
  cams[1].center_in_enu = kCentreB;
  return cams;
}

TEST(RollSelfCalTest, RecoversTheRollErrorOfOneCamera) {
  const auto cams = Cameras();
  StationPipelineOptions options;
  auto patrol = MakePatrol(0.15, 0.0, cams, options);
  RollSelfCalOptions ro;
  ro.min_anchors = 40;
  const std::vector<RollFit> fits = SelfCalibrateRoll(cams, 0.0, options, ro, &patrol);
  ASSERT_EQ(fits.size(), 2u);
  ASSERT_TRUE(fits[0].applied) << "anchors " << fits[0].anchors << " views " << fits[0].views
                               << " std error " << fits[0].std_error_deg;
  EXPECT_NEAR(fits[0].roll_correction_deg, -0.15, 0.03);
  EXPECT_GE(fits[0].views, 3);
  // Camera B had no roll error: whatever it fitted is small.
  EXPECT_NEAR(fits[1].roll_correction_deg, 0.0, 0.03);
  // Every view of camera A carries the correction.
  for (const auto& st : patrol) {
    EXPECT_NEAR(RadToDeg(st.cameras[0].view.angles.roll_rad), 0.0, 0.03) << st.station;
  }
}

TEST(RollSelfCalTest, LeavesACorrectRollAlone) {
  const auto cams = Cameras();
  StationPipelineOptions options;
  auto patrol = MakePatrol(0.0, 0.0, cams, options);
  RollSelfCalOptions ro;
  ro.min_anchors = 40;
  const std::vector<RollFit> fits = SelfCalibrateRoll(cams, 0.0, options, ro, &patrol);
  for (const RollFit& f : fits) EXPECT_NEAR(f.roll_correction_deg, 0.0, 0.02) << f.camera;
}

TEST(RollSelfCalTest, TooFewAnchorsChangeNothing) {
  const auto cams = Cameras();
  StationPipelineOptions options;
  auto patrol = MakePatrol(0.15, 0.0, cams, options);
  RollSelfCalOptions ro;
  ro.min_anchors = 100000;
  const std::vector<RollFit> fits = SelfCalibrateRoll(cams, 0.0, options, ro, &patrol);
  for (const RollFit& f : fits) EXPECT_FALSE(f.applied);
  EXPECT_NEAR(RadToDeg(patrol[0].cameras[0].view.angles.roll_rad), 0.15, 1e-9);
}

TEST(RollSelfCalTest, StateCarriesTheRollToTheNextPatrol) {
  const auto cams = Cameras();
  StationPipelineOptions options;
  RollSelfCalState state;
  RollSelfCalOptions ro;
  ro.min_anchors = 40;
  auto first = MakePatrol(0.15, 0.0, cams, options);
  SelfCalibrateRoll(cams, 0.0, options, ro, &first, &state);
  ASSERT_EQ(state.cameras.size(), 2u);
  ASSERT_TRUE(state.cameras[0].known);
  EXPECT_NEAR(state.cameras[0].roll_correction_deg, -0.15, 0.03);
  EXPECT_EQ(state.cameras[0].patrols, 1);
  // A patrol whose anchors are not enough on their own still gets the learnt roll.
  auto second = MakePatrol(0.15, 0.0, cams, options);
  ro.min_anchors = 100000;
  const std::vector<RollFit> fits = SelfCalibrateRoll(cams, 0.0, options, ro, &second, &state);
  EXPECT_FALSE(fits[0].measured);
  EXPECT_TRUE(fits[0].applied);
  EXPECT_NEAR(fits[0].prior_deg, state.cameras[0].roll_correction_deg, 1e-12);
  EXPECT_NEAR(RadToDeg(second[1].cameras[0].view.angles.roll_rad), 0.0, 0.03);
  EXPECT_EQ(state.cameras[0].patrols, 1);
}

// What a state learnt, applied without a fit: the same views as SelfCalibrateRoll's prior step.
TEST(RollSelfCalTest, ApplyLearntRollAddsTheStatesRollOnly) {
  const auto cams = Cameras();
  StationPipelineOptions options;
  RollSelfCalState state;
  state.cameras.resize(2);
  state.cameras[0].known = true;
  state.cameras[0].roll_correction_deg = -0.15;
  auto patrol = MakePatrol(0.15, 0.05, cams, options);
  EXPECT_EQ(ApplyLearntRoll(cams, 0.0, options, state, &patrol), 1);
  for (const auto& st : patrol) {
    EXPECT_NEAR(RadToDeg(st.cameras[0].view.angles.roll_rad), 0.0, 1e-9) << st.station;
    EXPECT_NEAR(RadToDeg(st.cameras[1].view.angles.roll_rad), 0.05, 1e-9) << st.station;
  }
  EXPECT_EQ(state.cameras[0].patrols, 0);
  RollSelfCalState empty;
  EXPECT_EQ(ApplyLearntRoll(cams, 0.0, options, empty, &patrol), 0);
}

TEST(RollSelfCalTest, OptionsNameTheBadField) {
  RollSelfCalOptions o;
  o.rounds = 0;
  try {
    o.Check();
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rounds"), std::string::npos);
  }
  o = {};
  o.max_correction_deg = -1;
  EXPECT_THROW(o.Check(), std::invalid_argument);
}

}  // namespace
}  // namespace icewatch::measure
