#include "daemon/image_store.h"

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include <opencv2/imgcodecs.hpp>

namespace icewatch::daemon {

namespace fs = std::filesystem;

std::string WriteOverlay(const std::string& image_dir, std::int64_t run_id,
                         const std::string& station, const std::string& camera_id,
                         Clock::time_point time, const cv::Mat& image) {
  fs::path dir = fs::path(image_dir) / FormatIso(time).substr(0, 10);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("images: cannot create " + dir.string() + ": " + ec.message());
  fs::path file = dir / (std::to_string(run_id) + "-" + station + "-" + camera_id + ".jpg");
  if (!cv::imwrite(file.string(), image, {cv::IMWRITE_JPEG_QUALITY, 85})) {
    throw std::runtime_error("images: cannot write " + file.string());
  }
  return file.string();
}

PruneResult PruneImages(const std::string& image_dir, const RetentionConfig& retention,
                        Store* store) {
  PruneResult result;
  std::error_code ec;
  if (!fs::is_directory(image_dir, ec)) return result;
  struct Entry {
    fs::path path;
    fs::file_time_type mtime;
    std::uintmax_t size;
  };
  std::vector<Entry> files;
  for (auto it = fs::recursive_directory_iterator(image_dir, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (it->is_regular_file(ec) && it->path().extension() == ".jpg") {
      files.push_back({it->path(), it->last_write_time(ec), it->file_size(ec)});
    }
  }
  std::sort(files.begin(), files.end(), [](const Entry& a, const Entry& b) { return a.mtime < b.mtime; });
  std::uintmax_t total = 0;
  for (const auto& f : files) total += f.size;
  const auto file_now = fs::file_time_type::clock::now();
  const auto max_age = std::chrono::duration_cast<fs::file_time_type::duration>(
      std::chrono::duration<double>(retention.max_age_days * 86400.0));
  const auto max_bytes = static_cast<std::uintmax_t>(retention.max_total_mb * 1024 * 1024);
  for (const auto& f : files) {
    const bool too_old = file_now - f.mtime > max_age;
    if (!too_old && total <= max_bytes) break;  // sorted oldest first: the rest stay
    if (fs::remove(f.path, ec)) {
      total -= f.size;
      result.removed++;
      if (store) store->ForgetOverlay(f.path.string());
    }
  }
  result.bytes_left = total;
  return result;
}

}  // namespace icewatch::daemon
