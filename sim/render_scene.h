// The per-frame shading of the renderer, split from renderer.cc to keep files small.
#pragma once

#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "sim/bev_raster.h"
#include "sim/camera_rays.h"
#include "sim/renderer.h"
#include "sim/scene_objects.h"
#include "sim/textures.h"

namespace icewatch::sim {

// Everything that does not change from frame to frame of one scenario.
struct StaticScene {
  BevGrid grid;
  cv::Mat shore;  // BuildShoreRaster
  std::vector<GcpBoard> boards;
  std::vector<cv::Mat> marker_cells;
  std::vector<BoxObject> boxes;
  NoiseTexture land;
  NoiseTexture land_coarse;
  NoiseTexture ripple;
  std::vector<float> gauss;  // standard normal samples for sensor noise (65536 + 3 x widest)
};

StaticScene MakeStaticScene(const Scenario& scenario, const RenderOptions& options);

struct FrameContext {
  const Scenario* scenario = nullptr;
  const StaticScene* scene = nullptr;
  const cv::Mat* raster = nullptr;  // BuildSceneRaster of the epoch
  IceSurface surface = IceSurface::kGrey;
  Appearance appearance;
  double time_s = 0.0;  // seconds, for animation (ripples)
};

// Draws ground, water, ice and sky into image/mask (sized like the camera sensor).
void RenderGround(const FrameContext& ctx, const CameraRays& rays, cv::Mat* image, cv::Mat* mask);
// Draws the upright objects (landmark boxes, GCP posts and boards) over the ground.
void RenderObjects(const FrameContext& ctx, const CameraRays& rays, cv::Mat* image, cv::Mat* mask);

}  // namespace icewatch::sim
