// Random rendered frames for the learned segmentation's data and its benchmark (issue 18): views
// of a scenario at random pointings and zooms over its ice epochs, each with a random appearance
// (sim::RandomAppearance for the frame's surface) and, optionally, another ice surface on the
// same geometry. Used by bench/seg_dataset.cc (the
// training data) and bench/seg_model_quality.cc (model vs classical on held-out seeds).
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "sim/renderer.h"
#include "sim/scenario.h"

namespace icewatch::bench {

struct SegFrameOptions {
  int frames_per_epoch = 24;    // frames drawn per ice epoch (some are skipped, see below)
  unsigned seed = 1;            // every draw (pointing, appearance, surface, noise) follows it
  double surface_swap = 0.5;    // probability that an epoch with ice gets another surface
  double min_roi_share = 0.05;  // frames whose reservoir surface covers less are skipped
  double max_zoom = 0.6;        // zoom drawn uniformly in [0, max_zoom]
};

struct SegFrame {
  const sim::RenderedFrame* frame = nullptr;
  const sim::IceEpoch* epoch = nullptr;  // with the surface and appearance used for this frame
  std::string camera;
  std::string scenario;  // file stem
  int index = 0;         // frame number within the scenario, counting only frames kept
  nlohmann::json meta;   // epoch, surface, camera, pointing, appearance, truth ice share
};

// A short class name for reports: sim::AppearanceClass (e.g. "snow dull, overcast, water dark
// mirror, haze"); for an epoch without ice "open water, water <tint>[ mirror][, fog|haze]".
std::string SegFrameClass(const sim::IceEpoch& epoch);

// Renders the frames of one scenario file and calls visit for each kept frame. Returns the
// number of frames skipped (reservoir under min_roi_share of the frame).
int ForEachSegFrame(const std::string& scenario_path, const SegFrameOptions& options,
                    const std::function<void(const SegFrame&)>& visit);

}  // namespace icewatch::bench
