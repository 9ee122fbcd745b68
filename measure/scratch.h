// Per-thread reusable buffers for the measurement hot paths (internal to measure/*.cc).
// Why: a fresh full-frame buffer costs a page fault per 4 KiB on every call (glibc returns large
// blocks to the kernel on free), which on the target VMs cost more than the arithmetic itself.
// Reusing the same buffers keeps the pages mapped: ~16 MiB (two 1080p float frames) plus the
// BEV raster scratch stay resident per thread that ran a measurement.
#pragma once

#include <array>
#include <opencv2/core.hpp>

namespace icewatch::measure::internal {

// Slots: callers that may be active at the same time use different slots; the contents are
// only valid until the next use of the same slot on the same thread.
enum ScratchSlot : int {
  kScratchFrameA = 0,  // full-frame float (edge indicator / soft mask: ice)
  kScratchFrameB,      // full-frame float (edge indicator / soft mask: validity)
  kScratchRaster0,     // BEV raster buffers of BuildIceMap
  kScratchRaster1,
  kScratchRaster2,
  kScratchRaster3,
  kScratchRaster4,
  kScratchRaster5,
  kScratchSlots,
};

// A buffer of the given size and type from this thread's slot (contents undefined).
inline cv::Mat ScratchMat(ScratchSlot slot, int rows, int cols, int type) {
  thread_local std::array<cv::Mat, kScratchSlots> mats;
  cv::Mat& m = mats[slot];
  m.create(rows, cols, type);  // reuses the allocation when size and type match
  return m;                    // shares the data (no copy)
}

}  // namespace icewatch::measure::internal
