// Overlay images on disk (image_dir/YYYY-MM-DD/<run>-<station>-<camera>.jpg) with retention by
// age and total size; the database forgets files retention removed.
#pragma once

#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "daemon/config.h"
#include "daemon/store.h"

namespace icewatch::daemon {

// Returns the written path; throws std::runtime_error naming the path on failure.
std::string WriteOverlay(const std::string& image_dir, std::int64_t run_id,
                         const std::string& station, const std::string& camera_id,
                         Clock::time_point time, const cv::Mat& image);

struct PruneResult {
  int removed = 0;
  std::uintmax_t bytes_left = 0;
};
// Deletes files older than max_age_days, then the oldest until under max_total_mb.
PruneResult PruneImages(const std::string& image_dir, const RetentionConfig& retention,
                        Store* store);

}  // namespace icewatch::daemon
