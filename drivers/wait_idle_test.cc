#include "drivers/wait_idle.h"

#include <gtest/gtest.h>

#include <deque>

namespace icewatch::drivers {
namespace {

// Replays a list of statuses; the last one repeats.
class ScriptedDriver : public PtzDriver {
 public:
  explicit ScriptedDriver(std::deque<PtzStatus> script) : script_(std::move(script)) {}
  const std::string& camera_id() const override { return id_; }
  Capabilities capabilities() const override { return {}; }
  void Connect() override {}
  PtzStatus GetStatus() override {
    ++calls;
    PtzStatus s = script_.front();
    if (script_.size() > 1) script_.pop_front();
    return s;
  }
  void AbsoluteMove(const PtzPosition&, double) override {}
  void Stop() override {}
  std::vector<Preset> GetPresets() override { return {}; }
  void GotoPreset(const std::string&, double) override {}
  std::string SetPreset(const std::string&) override { return {}; }
  int calls = 0;

 private:
  std::string id_ = "cam";
  std::deque<PtzStatus> script_;
};

PtzStatus At(double pan, MoveStatus m) {
  PtzStatus s;
  s.position.pan_deg = pan;
  s.move_status = m;
  return s;
}

WaitIdleOptions Fast() {
  WaitIdleOptions o;
  o.timeout = std::chrono::milliseconds(2000);
  o.stable_for = std::chrono::milliseconds(100);
  o.poll_interval = std::chrono::milliseconds(5);
  return o;
}

TEST(WaitIdle, IdleAfterMovingEndsAtOnce) {
  ScriptedDriver d(
      {At(0, MoveStatus::kMoving), At(5, MoveStatus::kMoving), At(10, MoveStatus::kIdle)});
  const auto r = WaitUntilIdle(d, Fast());
  EXPECT_EQ(r.outcome, WaitIdleOutcome::kIdle);
  EXPECT_EQ(r.polls, 3);
  EXPECT_DOUBLE_EQ(r.last_status->position.pan_deg, 10.0);
}

TEST(WaitIdle, StuckIdleWaitsForAStablePosition) {
  // MoveStatus says IDLE throughout while the head is still turning.
  ScriptedDriver d({At(0, MoveStatus::kIdle), At(4, MoveStatus::kIdle), At(8, MoveStatus::kIdle),
                    At(9, MoveStatus::kIdle)});
  const auto r = WaitUntilIdle(d, Fast());
  EXPECT_EQ(r.outcome, WaitIdleOutcome::kStable);
  EXPECT_DOUBLE_EQ(r.last_status->position.pan_deg, 9.0);
  EXPECT_GE(r.elapsed, std::chrono::milliseconds(100));
}

TEST(WaitIdle, NeverStableTimesOutWithinBound) {
  std::deque<PtzStatus> script;
  for (int i = 0; i < 10000; ++i) script.push_back(At(i, MoveStatus::kUnknown));
  ScriptedDriver d(script);
  WaitIdleOptions o = Fast();
  o.timeout = std::chrono::milliseconds(300);
  const auto start = std::chrono::steady_clock::now();
  const auto r = WaitUntilIdle(d, o);
  EXPECT_EQ(r.outcome, WaitIdleOutcome::kTimeout);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(1000));
}

}  // namespace
}  // namespace icewatch::drivers
