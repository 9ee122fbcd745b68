#include "drivers/sim/sim_camera.h"

#include <cmath>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

namespace icewatch::drivers {
namespace {

using std::chrono::milliseconds;

const std::string kPath = std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json";

struct Rig {
  std::shared_ptr<const sim::Scenario> scenario;
  std::shared_ptr<const sim::Renderer> renderer;
  std::shared_ptr<SimCamera> camera;
};

Rig MakeRig(SimCameraOptions options, const std::string& id = "cam-west") {
  Rig r;
  r.scenario = std::make_shared<const sim::Scenario>(sim::LoadScenario(kPath));
  r.renderer = std::make_shared<const sim::Renderer>(*r.scenario);
  r.camera = std::make_shared<SimCamera>(r.scenario, r.renderer, id, options);
  return r;
}

PtzStatus WaitIdle(PtzDriver& ptz, std::vector<MoveStatus>* seen) {
  const auto deadline = Clock::now() + std::chrono::seconds(10);
  PtzStatus s;
  do {
    s = ptz.GetStatus();
    seen->push_back(s.move_status);
    if (s.move_status == MoveStatus::kIdle) break;
    std::this_thread::sleep_for(milliseconds(5));
  } while (Clock::now() < deadline);
  return s;
}

TEST(SimCameraTest, MoveReportsMovingThenIdleAtTheQuantisedTarget) {
  SimCameraOptions o;
  o.time_scale = 20.0;  // a 2.6 s move (zoom 0.5 = 2 s, settle 0.6 s) takes 0.13 s
  Rig rig = MakeRig(o);
  auto ptz = rig.camera->MakePtzDriver();
  EXPECT_EQ(ptz->camera_id(), "cam-west");
  EXPECT_TRUE(ptz->capabilities().move_status);
  EXPECT_EQ(ptz->GetStatus().move_status, MoveStatus::kIdle);
  const auto t0 = Clock::now();
  ptz->AbsoluteMove({12.3456, 4.0, 0.5}, 1.0);
  std::vector<MoveStatus> seen;
  const PtzStatus s = WaitIdle(*ptz, &seen);
  const double wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  ASSERT_EQ(s.move_status, MoveStatus::kIdle);
  EXPECT_EQ(seen.front(), MoveStatus::kMoving);
  EXPECT_GE(wall_s, 2.6 / 20.0 - 0.01);  // not before the scaled move + settle
  EXPECT_LT(wall_s, 3.0);
  EXPECT_NEAR(s.position.pan_deg, 12.35, 1e-9);  // quantised to report_resolution 0.01
  EXPECT_NEAR(s.position.tilt_deg, 4.0, 1e-9);
  EXPECT_NEAR(s.position.zoom, 0.5, 1e-9);
}

TEST(SimCameraTest, BadTargetsAndPresetsAreFaults) {
  Rig rig = MakeRig({});
  auto ptz = rig.camera->MakePtzDriver();
  try {
    ptz->AbsoluteMove({0.0, 0.0, 1.5}, 1.0);
    ADD_FAILURE() << "no error";
  } catch (const DriverError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kFault);
    EXPECT_EQ(e.camera_id(), "cam-west");
    EXPECT_NE(e.detail().find("zoom"), std::string::npos);
  }
  EXPECT_THROW(ptz->AbsoluteMove({0.0, -20.0, 0.0}, 1.0), DriverError);  // below tilt range
  EXPECT_THROW(ptz->GotoPreset("42", 1.0), DriverError);
  EXPECT_THROW(MakeRig({}, "cam-north"), std::invalid_argument);
  SimCameraOptions bad;
  bad.time_scale = 0.0;
  EXPECT_THROW(bad.Check(), std::invalid_argument);
}

TEST(SimCameraTest, PresetsStoreAndReturn) {
  SimCameraOptions o;
  o.time_scale = 50.0;
  Rig rig = MakeRig(o);
  auto ptz = rig.camera->MakePtzDriver();
  std::vector<MoveStatus> seen;
  ptz->AbsoluteMove({-20.0, 3.0, 0.2}, 1.0);
  WaitIdle(*ptz, &seen);
  const std::string token = ptz->SetPreset("west shore");
  ptz->AbsoluteMove({30.0, 8.0, 0.0}, 1.0);
  WaitIdle(*ptz, &seen);
  ASSERT_EQ(ptz->GetPresets().size(), 1u);
  EXPECT_EQ(ptz->GetPresets()[0].name, "west shore");
  ptz->GotoPreset(token, 1.0);
  const PtzStatus s = WaitIdle(*ptz, &seen);
  EXPECT_NEAR(s.position.pan_deg, -20.0, 1e-9);
  EXPECT_NEAR(s.position.tilt_deg, 3.0, 1e-9);
  EXPECT_NEAR(s.position.zoom, 0.2, 1e-9);
}

TEST(SimCameraTest, FrameAfterIsRenderedAfterTAtTheTruePointing) {
  SimCameraOptions o;
  o.time_scale = 20.0;
  o.scenario_time = sim::ParseIsoTime("2026-12-21T10:00:00Z");  // the snow epoch
  Rig rig = MakeRig(o);
  auto ptz = rig.camera->MakePtzDriver();
  auto frames = rig.camera->MakeFrameSource();
  frames->Start();
  ptz->AbsoluteMove({25.0, 5.0, 0.1}, 1.0);
  std::vector<MoveStatus> seen;
  const PtzStatus idle = WaitIdle(*ptz, &seen);
  const Clock::time_point t = Clock::now();
  const auto f = frames->FrameAfter(t, milliseconds(5000));
  ASSERT_TRUE(f.has_value());
  EXPECT_GT(f->captured_at, t);
  EXPECT_EQ(f->image.size(), cv::Size(1920, 1080));
  EXPECT_EQ(f->image.type(), CV_8UC3);
  const auto truth = rig.camera->TruthFor(f->sequence);
  ASSERT_TRUE(truth.has_value());
  EXPECT_EQ(truth->ice_epoch, 2);
  EXPECT_FALSE(truth->state.moving);
  EXPECT_NEAR(truth->state.reported.pan_deg, idle.position.pan_deg, 1e-12);
  // The true pointing: mount truth + this move's error + backlash + wind, within their bounds.
  const auto& cam = rig.camera->scenario_camera();
  const sim::TruePointing expected = sim::TruePointingFor(cam, truth->state.true_pose);
  EXPECT_DOUBLE_EQ(truth->pointing.azimuth_deg, expected.azimuth_deg);
  EXPECT_DOUBLE_EQ(truth->pointing.depression_deg, expected.depression_deg);
  const double bound = 4.0 * cam.ptz.repeatability_deg + cam.ptz.backlash_deg + cam.wind.jitter_deg;
  EXPECT_NEAR(truth->pointing.azimuth_deg, cam.truth.pan_zero_azimuth_deg + 25.0, bound);
  EXPECT_NEAR(truth->pointing.depression_deg, cam.truth.tilt_offset_deg + 5.0, bound);
  EXPECT_NE(truth->pointing.azimuth_deg, cam.truth.pan_zero_azimuth_deg + 25.0);  // errors exist
  // The image is what the renderer shows at that pointing and time.
  sim::RenderOptions ro;
  const sim::RenderedFrame again = rig.renderer->Render(cam, truth->pointing, truth->scenario_time, ro);
  EXPECT_EQ(cv::norm(again.image, f->image, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(again.truth_mask, truth->truth_mask, cv::NORM_INF), 0.0);
  // A later request gets a newer frame.
  const auto g = frames->FrameAfter(f->captured_at, milliseconds(5000));
  ASSERT_TRUE(g.has_value());
  EXPECT_GT(g->sequence, f->sequence);
  EXPECT_EQ(frames->Latest()->sequence, g->sequence);
  EXPECT_EQ(frames->Health().frames, g->sequence);
  frames->Stop();
}

TEST(SimCameraTest, BackgroundReaderAndSharedRenderer) {
  SimCameraOptions o;
  o.background_fps = 20.0;
  o.noise = false;
  o.jpeg = false;
  auto scenario = std::make_shared<const sim::Scenario>(sim::LoadScenario(kPath));
  auto cams = MakeSimCameras(scenario, o);
  ASSERT_EQ(cams.size(), 2u);
  auto a = cams[0]->MakeFrameSource();
  auto b = cams[1]->MakeFrameSource();
  a->Start();
  b->Start();
  const auto fa = a->FrameAfter(Clock::now(), milliseconds(10000));
  const auto fb = b->FrameAfter(Clock::now(), milliseconds(10000));
  ASSERT_TRUE(fa && fb);
  std::this_thread::sleep_for(milliseconds(300));
  EXPECT_GE(a->Health().frames, 2u);  // the reader keeps rendering by itself
  a->Stop();
  b->Stop();
  const auto n = a->Health().frames;
  std::this_thread::sleep_for(milliseconds(200));
  EXPECT_EQ(a->Health().frames, n);  // and stops
  // A deadline that passes before t gives no frame.
  EXPECT_FALSE(a->FrameAfter(Clock::now() + std::chrono::seconds(5), milliseconds(20)).has_value());
}

}  // namespace
}  // namespace icewatch::drivers
