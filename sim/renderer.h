// The scene renderer: what a scenario camera really sees at time t (DESIGN.md sections 2, 6, 7).
// Projection is implemented here by ray casting from the scenario's truth, independently of
// measure/, so a geometry mistake there shows up as an error instead of being mirrored.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include <opencv2/core.hpp>

#include "sim/ptz_mechanics.h"
#include "sim/scenario.h"

namespace icewatch::sim {

// Truth-mask codes.
enum MaskClass : std::uint8_t { kMaskSky = 0, kMaskLand = 1, kMaskWater = 2, kMaskIce = 3 };

// How the camera really points, all mount truth already applied. Degrees.
struct TruePointing {
  double azimuth_deg = 0.0;     // optical axis, clockwise from true north
  double depression_deg = 0.0;  // optical axis below the horizon, positive down
  double roll_deg = 0.0;        // about the optical axis, positive clockwise seen from behind
  double zoom = 0.0;            // normalised 0..1 (selects the true focal and distortion)
};

// Applies the camera's truth mount offsets to a pose in the head's own frame (reported pose
// plus the head's pointing error): azimuth = pan_zero_azimuth + pan + error.pan, depression =
// tilt + tilt_offset + error.tilt, roll = truth roll.
TruePointing TruePointingFor(const ScenarioCamera& camera, const PtzPose& pose,
                             const PointingError& error = {});

// The true intrinsics at zoom z: fx = fy = nominal focal * focal_scale / pixel size, principal
// point = image centre + principal_offset_px, k1/k2 from the lens curves.
struct TrueIntrinsics {
  double f_px = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  double k1 = 0.0;
  double k2 = 0.0;
};
TrueIntrinsics TrueIntrinsicsAt(const ScenarioCamera& camera, double zoom);

struct RenderOptions {
  bool noise = true;       // sensor noise (appearance noise_sigma)
  bool jpeg = true;        // encode+decode at the appearance jpeg_quality (artefacts)
  bool truth_mask = true;  // also produce the truth mask
  std::uint64_t noise_seed = 0;  // combined with the time so successive frames differ
  double bev_cell_m = 0.2;  // classification raster cell; edges are exact, interpolated
  void Check() const;            // throws std::invalid_argument naming the bad field
};

struct RenderedFrame {
  cv::Mat image;       // BGR 8UC3, sensor size
  cv::Mat truth_mask;  // CV_8U MaskClass per pixel (empty if not requested)
  TruePointing pointing;
  Clock::time_point time;
  int ice_epoch = -1;  // index into Scenario::ice, -1 before the first epoch
};

// Caches the per-epoch classification raster (reservoir + ice, with the slush band) and the
// textures; one Renderer may serve several cameras and threads at once (Render is const and
// thread-safe). The scenario must outlive the renderer.
class Renderer {
 public:
  explicit Renderer(const Scenario& scenario, RenderOptions options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  RenderedFrame Render(const ScenarioCamera& camera, const TruePointing& pointing,
                       Clock::time_point t) const;
  RenderedFrame Render(const ScenarioCamera& camera, const TruePointing& pointing,
                       Clock::time_point t, const RenderOptions& options) const;
  // Like Render, but reuses frame's image and mask buffers when they have the right size and
  // nobody else shares them (saves the page faults of fresh 8 MB allocations per frame).
  void RenderInto(const ScenarioCamera& camera, const TruePointing& pointing,
                  Clock::time_point t, const RenderOptions& options, RenderedFrame* frame) const;

  const Scenario& scenario() const { return scenario_; }
  const RenderOptions& options() const { return options_; }

 private:
  struct Impl;
  const Scenario& scenario_;
  RenderOptions options_;
  std::unique_ptr<Impl> impl_;
};

// One-shot convenience (builds a Renderer: slower than reusing one).
RenderedFrame RenderFrame(const Scenario& scenario, const ScenarioCamera& camera,
                          const TruePointing& pointing, Clock::time_point t,
                          const RenderOptions& options = {});

}  // namespace icewatch::sim
