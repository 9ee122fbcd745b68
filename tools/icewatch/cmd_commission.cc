// icewatch commission: what an installer runs once per site. Over each camera's own drivers (the
// daemon's: ONVIF / ISAPI / Dahua for the head, RTSP or snapshot for the frames, opened as
// icewatchd opens them), with no prior on the heads' pan zero: sweep the pan circle, find the GCP
// markers, solve a coarse mount, zoom in on each marker, solve the calibration by
// Levenberg-Marquardt (measure/gcp_survey.h, the procedure `icewatch calibrate --scenario` and
// the benchmark run), and write the calibration file where the daemon reads it.
// Every shot is recorded in --out as it is taken: a rerun after an interruption replays them and
// goes on from the first shot not taken. With --references (or --open-water), each station of a
// patrol is then shot once and measured by the daemon's own measurer into the daemon's database:
// the stations' reference keyframes and, with --open-water (the reservoir open, in autumn), their
// open-water appearance references.
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "daemon/calibration_mounts.h"
#include "daemon/camera_factory.h"
#include "daemon/config.h"
#include "daemon/patrol_runner.h"
#include "daemon/station_measurer.h"
#include "daemon/store.h"
#include "drivers/http/http_client.h"
#include "drivers/snapshot/snapshot_frame_source.h"
#include "drivers/wait_idle.h"
#include "measure/gcp_survey.h"
#include "tools/common/args.h"
#include "tools/icewatch/commands.h"

namespace icewatch::cli {

namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;
using SteadyClock = std::chrono::steady_clock;

constexpr const char* kUsage =
    "usage: icewatch commission --config SITE.json [--out DIR] [--cameras ID,...]\n"
    "         [--marker-side-m M] [--max-rms-deg D] [--move-tolerance-deg D]\n"
    "         [--tilt-range MIN,MAX] [--full-sweep] [--restart] [--save-frames]\n"
    "         [--frames auto|snapshot|rtsp] [--rtsp-lag-s S]\n"
    "         [--references [--open-water] [--patrol NAME]]\n"
    "  Calibrates the PTZ cameras of icewatchd's config SITE.json from the site's GCP markers\n"
    "  (site.gcps; the ArUco DICT_4X4_50 id printed on a GCP's board is its place in site.gcps,\n"
    "  0-based), over the cameras' drivers (cameras[].driver, url, credentials, position, lens).\n"
    "  No prior on a head's pan zero; its tilt offset within 3 deg. Per camera: sweep the pan\n"
    "  circle at a wide zoom, solve a coarse mount from the markers found, zoom in on each marker,\n"
    "  solve pan zero, tilt offset, roll, principal offset and focal scale by LM.\n"
    "  --out DIR (default: commission): report.json, <camera>/shots.jsonl (every shot, as taken:\n"
    "      a rerun resumes from it; --restart discards it), <camera>/frames/*.jpg (--save-frames)\n"
    "  --cameras: only these (others keep their entry in the calibration file)\n"
    "  --marker-side-m (0.45): the printed markers' side, black border included (the smallest)\n"
    "  --max-rms-deg (0.2): a camera whose residual RMS angle exceeds this is not written\n"
    "  --move-tolerance-deg (0.5): a head reporting farther from a commanded position has failed\n"
    "  --tilt-range (-90,90): the heads' tilt range, degrees (the sweep stays inside it)\n"
    "  --full-sweep: shoot the whole sweep (default: stop once two GCPs' markers agree)\n"
    "  --frames (auto): snapshot (fetched once the head holds still: no stream latency; auto\n"
    "      takes it when the camera offers one) or rtsp (the stream's frames from --rtsp-lag-s,\n"
    "      default 1 s, after the head holds still: more than the stream's latency)\n"
    "  --references: once every camera is calibrated, shoot each station of the patrol (--patrol,\n"
    "      default the config's first) once and measure it as icewatchd does, into the daemon's\n"
    "      database (storage.database): each station's reference keyframe per camera\n"
    "  --open-water: with --references; the reservoir is open water now (autumn): the same\n"
    "      patrol also records each station's open-water reference (the segmentation's site\n"
    "      memory; never declare it with ice on the reservoir)\n"
    "  Writes site.calibration_file (DIR/calibration.json if the config names none). Progress on\n"
    "  stderr, the report on stdout. Exit 0: every camera calibrated; 1: one failed (the report\n"
    "  and stderr say why and what to do); 2: bad input.\n";

constexpr int kShotRetries = 2;

struct CommissionOptions {
  measure::GcpSurveyOptions survey;
  double max_rms_deg = 0.2;
  double move_tolerance_deg = 0.5;
  double tilt_min_deg = -90.0, tilt_max_deg = 90.0;
  bool save_frames = false;
  bool restart = false;
  bool references = false;  // shoot the patrol's stations after the calibration
  bool open_water = false;  // and record their open-water references
  std::string patrol;       // "": the config's first
  std::string frames = "auto";  // auto (snapshot if offered) | snapshot | rtsp
  double rtsp_lag_s = 1.0;       // a stream frame counts from this long after the move
};

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

class Log {
 public:
  void operator()(const std::string& camera, const std::string& line) {
    std::lock_guard lock(mutex_);
    std::fprintf(stderr, "[%s] %s\n", camera.c_str(), line.c_str());
    std::fflush(stderr);
  }

 private:
  std::mutex mutex_;
};

// The shots of one camera, appended as they are taken (one JSON object a line, the first one
// naming the setup they belong to), and replayed on a rerun.
class ShotRecord {
 public:
  ShotRecord(const std::string& path, const Json& setup, bool restart) : path_(path) {
    std::error_code ec;
    if (!restart && fs::exists(path, ec)) Load(setup);
    out_.open(path, records_.empty() ? std::ios::trunc : std::ios::app);
    if (!out_) throw std::runtime_error(path + ": cannot open for writing");
    if (records_.empty()) {
      out_ << Json{{"setup", setup}}.dump() << "\n";
      out_.flush();
    }
  }
  int recorded() const { return static_cast<int>(records_.size()); }

  std::optional<measure::ShotResult> Find(const measure::ShotRequest& r) const {
    const auto it = records_.find(r.key);
    if (it == records_.end()) return std::nullopt;
    const Json& q = it->second.at("request");
    if (std::abs(q.at("pan_deg").get<double>() - r.pan_deg) > 1e-6 ||
        std::abs(q.at("tilt_deg").get<double>() - r.tilt_deg) > 1e-6 ||
        std::abs(q.at("zoom").get<double>() - r.zoom) > 1e-6) {
      throw std::runtime_error(path_ + ": shot " + r.key +
                               " was recorded at another position than this run asks for "
                               "(options changed?): rerun with --restart or another --out");
    }
    const Json& rep = it->second.at("reported");
    measure::ShotResult s;
    s.pan_deg = rep.at(0);
    s.tilt_deg = rep.at(1);
    s.zoom = rep.at(2);
    for (const Json& m : it->second.at("markers")) {
      measure::GcpDetection d;
      d.marker_id = m.at("id");
      d.center_px = Eigen::Vector2d(m.at("center").at(0).get<double>(), m.at("center").at(1).get<double>());
      d.side_px = m.at("side");
      for (int k = 0; k < 4; ++k) {
        d.corners_px[k] = Eigen::Vector2d(m.at("corners").at(k).at(0).get<double>(),
                                          m.at("corners").at(k).at(1).get<double>());
      }
      s.markers.push_back(d);
    }
    return s;
  }

  // seconds: how long the shot took (the approach move, the visit, the detection).
  void Append(const measure::ShotRequest& r, const measure::ShotResult& s, double seconds) {
    Json markers = Json::array();
    for (const auto& d : s.markers) {
      Json corners = Json::array();
      for (const auto& c : d.corners_px) corners.push_back({c.x(), c.y()});
      markers.push_back({{"id", d.marker_id},
                         {"center", {d.center_px.x(), d.center_px.y()}},
                         {"side", d.side_px},
                         {"corners", corners}});
    }
    const Json line = {
        {"key", r.key},
        {"request", {{"pan_deg", r.pan_deg}, {"tilt_deg", r.tilt_deg}, {"zoom", r.zoom},
                     {"approach_deg", r.approach_deg}}},
        {"reported", {s.pan_deg, s.tilt_deg, s.zoom}},
        {"markers", markers},
        {"seconds", seconds}};
    out_ << line.dump() << "\n";
    out_.flush();
    if (!out_) throw std::runtime_error(path_ + ": write failed");
    records_[r.key] = line;
  }

 private:
  void Load(const Json& setup) {
    std::ifstream in(path_);
    std::string text;
    bool first = true;
    while (std::getline(in, text)) {
      Json j = Json::parse(text, nullptr, false);
      if (j.is_discarded() || !j.is_object()) continue;  // a line cut by the interruption
      if (first) {
        first = false;
        if (!j.contains("setup") || j["setup"] != setup) {
          throw std::runtime_error(path_ +
                                   ": recorded for another setup (camera position, lens, GCPs or "
                                   "options changed): rerun with --restart or another --out");
        }
        continue;
      }
      if (j.contains("key") && j.contains("request") && j.contains("reported") &&
          j.contains("markers")) {
        records_[j["key"].get<std::string>()] = j;
      }
    }
  }

  std::string path_;
  std::map<std::string, Json> records_;
  std::ofstream out_;
};

// One camera's head and frames over its drivers: a move waits until the head is idle and its
// reported position has held for timeouts.steady_s (as icewatchd's station visit does); a frame
// is a snapshot fetched after that (rendered or encoded then: no stream latency), or, from a
// camera without snapshots, the stream's first frame decoded rtsp_lag_s after it that the next
// frame agrees with. Transport errors get kShotRetries more tries; every failure says what to
// check.
class CameraHead {
 public:
  CameraHead(const daemon::CameraConfig& cc, const CommissionOptions& options,
             std::function<void(const std::string&)> say)
      : cc_(cc), options_(options), say_(std::move(say)) {
    io_ = daemon::MakeCameraIo(cc);
    if (!io_.ptz) {
      throw std::runtime_error("no driver for this camera: " + io_.unavailable +
                               " (check cameras[].driver and url)");
    }
    password_ = daemon::ReadCameraPassword(cc);
  }
  ~CameraHead() {
    if (stream_) stream_->Stop();
  }

  void Move(const std::string& what, const drivers::PtzPosition& target, bool steady) {
    Retry(what, [&] {
      Connect();
      io_.ptz->AbsoluteMove(target, 1.0);
      const auto t0 = SteadyClock::now();
      if (steady) {
        WaitIdleAndSteady(what, target, t0);
        return;
      }
      drivers::WaitIdleOptions wo;
      wo.timeout = Ms(cc_.timeouts.move_s);
      wo.stable_for = std::max(Ms(cc_.timeouts.steady_s), std::chrono::milliseconds(100));
      wo.poll_interval = std::chrono::milliseconds(40);
      wo.tolerance_deg = 0.01;
      if (drivers::WaitUntilIdle(*io_.ptz, wo).outcome == drivers::WaitIdleOutcome::kTimeout) {
        throw NotAtRest(what, target);
      }
    });
    steady_at_ = drivers::Clock::now();
  }

  cv::Mat FreshFrame(const std::string& what) {
    cv::Mat image;
    Retry(what, [&] {
      Connect();
      if (!snapshot_uri_.empty()) {
        image = drivers::FetchSnapshot(*snapshot_http_, snapshot_uri_);
        return;
      }
      const auto after = steady_at_ + Ms(options_.rtsp_lag_s);
      std::optional<drivers::Frame> f =
          stream_->FrameAfter(after, Ms(cc_.timeouts.frame_s + options_.rtsp_lag_s +
                                        (first_frame_ ? cc_.timeouts.connect_s : 0.0)));
      for (int k = 0; f && k < 6; ++k) {
        std::optional<drivers::Frame> next =
            stream_->FrameAfter(f->captured_at, Ms(cc_.timeouts.frame_s));
        if (!next) break;
        const bool same = ThumbDiff(f->image, next->image) < 4.0;
        f = std::move(next);
        if (same) break;
      }
      if (!f) {
        throw std::runtime_error("no frame from the camera's stream after the move (" +
                                 stream_->Health().last_error +
                                 "): check the stream (cameras[].stream_url, the RTSP port)");
      }
      first_frame_ = false;
      image = f->image;
    });
    return image;
  }

  drivers::PtzPosition Position(const std::string& what) {
    drivers::PtzPosition p;
    Retry(what, [&] { p = io_.ptz->GetStatus().position; });
    return p;
  }

 private:
  struct Fatal : std::runtime_error {
    using std::runtime_error::runtime_error;
  };

  static std::chrono::milliseconds Ms(double s) {
    return std::chrono::milliseconds(static_cast<long>(s * 1000.0));
  }

  static double ThumbDiff(const cv::Mat& a, const cv::Mat& b) {
    auto thumb = [](const cv::Mat& m) {
      cv::Mat g, t;
      cv::cvtColor(m, g, cv::COLOR_BGR2GRAY);
      cv::resize(g, t, cv::Size(64, 36), 0, 0, cv::INTER_AREA);
      t.convertTo(t, CV_32F);
      return t;
    };
    return cv::mean(cv::abs(thumb(a) - thumb(b)))[0];
  }

  void Connect() {
    if (connected_) return;
    io_.ptz->Connect();
    connected_ = true;
    if (options_.frames != "rtsp") snapshot_uri_ = io_.ptz->SnapshotUri();
    if (!snapshot_uri_.empty()) {
      drivers::http::HttpOptions h;
      h.user = cc_.username;
      h.password = password_;
      h.connect_timeout = Ms(cc_.timeouts.connect_s);
      h.total_timeout = Ms(cc_.timeouts.frame_s + cc_.timeouts.connect_s);
      snapshot_http_ = std::make_unique<drivers::http::HttpClient>(cc_.id, h);
      say_("frames: snapshots from " + snapshot_uri_);
      return;
    }
    if (options_.frames == "snapshot") {
      throw Fatal("the camera offers no snapshot URI (--frames snapshot): use --frames rtsp");
    }
    if (io_.frames_after_connect) stream_ = io_.frames_after_connect(*io_.ptz);
    if (!stream_) {
      throw Fatal("the camera offers neither a snapshot nor a stream URI: set "
                  "cameras[].stream_url");
    }
    stream_->Start();
    say_("frames: the camera's stream (no snapshot URI), " + Fixed(options_.rtsp_lag_s, 1) +
         " s after each move");
  }

  Fatal NotAtRest(const std::string& what, const drivers::PtzPosition& target) const {
    return Fatal("shot " + what + " (pan " + Fixed(target.pan_deg, 2) + " tilt " +
                 Fixed(target.tilt_deg, 2) + " zoom " + Fixed(target.zoom, 3) +
                 "): the head did not come to rest within cameras[].timeouts.move_s (" +
                 Fixed(cc_.timeouts.move_s, 0) +
                 " s): check that the head moves (PTZ control allowed for this user) or raise "
                 "move_s");
  }

  // As icewatchd's station visit: idle (when the head reports it), and the reported position
  // unchanged for steady_s counted from the first poll that showed it, even one that still read
  // MOVING (a settling head reports its final position: the window overlaps the settle).
  void WaitIdleAndSteady(const std::string& what, const drivers::PtzPosition& target,
                         SteadyClock::time_point t0) {
    const auto deadline = t0 + Ms(cc_.timeouts.move_s);
    const auto steady = Ms(cc_.timeouts.steady_s);
    const bool has_status = io_.ptz->capabilities().move_status;
    std::optional<drivers::PtzPosition> last;
    auto since = SteadyClock::now();
    while (true) {
      const auto polled = SteadyClock::now();
      const drivers::PtzStatus st = io_.ptz->GetStatus();
      const drivers::PtzPosition& p = st.position;
      const bool idle = !has_status || st.move_status == drivers::MoveStatus::kIdle;
      if (!last || std::abs(p.pan_deg - last->pan_deg) > 0.005 ||
          std::abs(p.tilt_deg - last->tilt_deg) > 0.005 || std::abs(p.zoom - last->zoom) > 5e-4) {
        last = p;
        since = polled;
      }
      if (idle && polled - since >= steady) return;
      if (polled > deadline) throw NotAtRest(what, target);
      auto next = SteadyClock::now() + std::chrono::milliseconds(40);
      if (idle) next = std::min(next, since + steady + std::chrono::milliseconds(1));
      std::this_thread::sleep_until(next);
    }
  }

  // Runs f; a driver or stream failure other than Fatal gets kShotRetries more tries.
  void Retry(const std::string& what, const std::function<void()>& f) {
    for (int attempt = 0;; ++attempt) {
      try {
        f();
        return;
      } catch (const Fatal&) {
        throw;
      } catch (const std::exception& e) {
        if (attempt >= kShotRetries) {
          const auto* d = dynamic_cast<const drivers::DriverError*>(&e);
          std::string hint;
          if (d && d->kind() == drivers::ErrorKind::kAuth) {
            hint = ": check cameras[].username and password_file";
          } else if (d && (d->kind() == drivers::ErrorKind::kUnreachable ||
                           d->kind() == drivers::ErrorKind::kTimeout)) {
            hint = ": check cameras[].url and the network";
          } else if (d && d->kind() == drivers::ErrorKind::kUnsupported) {
            hint = ": the camera cannot do this (its driver or profile)";
          }
          throw std::runtime_error("shot " + what + ": " + e.what() + hint);
        }
        say_("shot " + what + ": " + e.what() + "; retrying");
        connected_ = connected_ && dynamic_cast<const drivers::DriverError*>(&e) == nullptr;
      }
    }
  }

  const daemon::CameraConfig& cc_;
  const CommissionOptions& options_;
  std::function<void(const std::string&)> say_;
  daemon::CameraIo io_;
  std::string password_;
  bool connected_ = false;
  std::string snapshot_uri_;
  std::unique_ptr<drivers::http::HttpClient> snapshot_http_;
  std::unique_ptr<drivers::FrameSource> stream_;
  bool first_frame_ = true;
  drivers::Clock::time_point steady_at_{};
};

struct CameraOutcome {
  std::string id;
  bool ok = false;
  bool write = false;  // the calibration goes into the file
  std::string error;
  std::vector<std::string> warnings;
  std::optional<measure::GcpSurveyResult> result;
  int shots_taken = 0, shots_replayed = 0;
  double elapsed_s = 0.0;
  double rms_deg = 0.0;
};

double RmsAngleDeg(const measure::CameraCalibration& c) {
  double s2 = 0.0;
  for (const auto& r : c.residuals) s2 += std::pow(r.residual_m / r.range_m, 2);
  return c.residuals.empty() ? 0.0
                             : std::sqrt(s2 / c.residuals.size()) * 180.0 / M_PI;
}

// Residuals gathered per GCP.
Json PerGcp(const measure::CameraCalibration& c) {
  std::map<std::string, std::vector<const measure::CalibrationResidual*>> by;
  for (const auto& r : c.residuals) by[r.gcp_id].push_back(&r);
  Json out = Json::object();
  for (const auto& [id, list] : by) {
    double px2 = 0.0, m2 = 0.0, a2 = 0.0, worst_px = 0.0;
    for (const auto* r : list) {
      px2 += r->residual_px_norm * r->residual_px_norm;
      m2 += r->residual_m * r->residual_m;
      a2 += std::pow(r->residual_m / r->range_m, 2);
      worst_px = std::max(worst_px, r->residual_px_norm);
    }
    const double n = static_cast<double>(list.size());
    out[id] = {{"observations", list.size()},
               {"rms_px", std::sqrt(px2 / n)},
               {"max_px", worst_px},
               {"rms_m", std::sqrt(m2 / n)},
               {"rms_deg", std::sqrt(a2 / n) * 180.0 / M_PI},
               {"range_m", list.front()->range_m}};
  }
  return out;
}

Json SetupJson(const daemon::CameraConfig& cc, const std::vector<measure::SurveyGcp>& gcps,
               const CommissionOptions& o) {
  Json g = Json::array();
  for (const auto& x : gcps) g.push_back({x.id, x.marker_id, x.enu.x(), x.enu.y(), x.enu.z()});
  Json zc = Json::array();
  for (const auto& [z, f] : cc.lens.zoom_curve_mm) zc.push_back({z, f});
  return {{"camera", cc.id},
          {"enu", {cc.position_enu.x(), cc.position_enu.y(), cc.position_enu.z()}},
          {"sensor", {cc.lens.width_px, cc.lens.height_px, cc.lens.pixel_um}},
          {"zoom_curve_mm", zc},
          {"gcps", g},
          {"marker_side_m", o.survey.sweep.marker_side_m},
          {"tilt_range", {o.tilt_min_deg, o.tilt_max_deg}},
          {"full_sweep", o.survey.sweep_stop_gcps == 0}};
}

measure::SurveyCamera SurveyCameraFromConfig(const daemon::CameraConfig& cc,
                                             const CommissionOptions& o) {
  measure::SurveyCamera sc;
  sc.id = cc.id;
  sc.center_in_enu = cc.position_enu;
  sc.lens.width = cc.lens.width_px;
  sc.lens.height = cc.lens.height_px;
  sc.lens.pixel_um = cc.lens.pixel_um;
  sc.lens.zoom_curve_mm = measure::Curve(cc.lens.zoom_curve_mm.begin(), cc.lens.zoom_curve_mm.end());
  sc.lens.k1 = measure::Curve(cc.lens.k1.begin(), cc.lens.k1.end());
  sc.lens.k2 = measure::Curve(cc.lens.k2.begin(), cc.lens.k2.end());
  sc.tilt_min_deg = o.tilt_min_deg;
  sc.tilt_max_deg = o.tilt_max_deg;
  return sc;
}

std::string FileKey(const std::string& key) {
  std::string s = key;
  for (char& c : s) {
    if (c == '/' || c == '+') c = '_';
  }
  return s;
}

CameraOutcome CommissionCamera(const daemon::CameraConfig& cc,
                               const std::vector<measure::SurveyGcp>& gcps,
                               const CommissionOptions& options, const std::string& out_dir,
                               Log& log) {
  CameraOutcome oc;
  oc.id = cc.id;
  const auto t0 = SteadyClock::now();
  auto say = [&](const std::string& line) { log(cc.id, line); };
  try {
    const std::string cam_dir = out_dir + "/" + cc.id;
    fs::create_directories(cam_dir + (options.save_frames ? "/frames" : ""));
    ShotRecord record(cam_dir + "/shots.jsonl", SetupJson(cc, gcps, options), options.restart);
    if (record.recorded() > 0) {
      say("resuming: " + std::to_string(record.recorded()) + " shots recorded in " + cam_dir +
          "/shots.jsonl");
    }
    CameraHead head(cc, options, say);
    std::optional<drivers::PtzPosition> last_reported;
    bool tilt_limit_warned = false;
    auto check_arrived = [&](const std::string& what, const drivers::PtzPosition& want,
                             const drivers::PtzPosition& p) {
      const double dpan = std::abs(measure::WrapDeg180(p.pan_deg - want.pan_deg));
      const bool tilt_short = std::abs(p.tilt_deg - want.tilt_deg) > options.move_tolerance_deg;
      if (dpan <= options.move_tolerance_deg && std::abs(p.zoom - want.zoom) <= 0.05 &&
          tilt_short && last_reported) {
        // Pan and zoom went where told, the tilt stopped short: the head's tilt limit (the
        // config does not give the range). The frame is used at the reported tilt.
        if (!tilt_limit_warned) {
          oc.warnings.push_back("the head stopped at tilt " + Fixed(p.tilt_deg, 2) +
                                " deg when told " + Fixed(want.tilt_deg, 2) +
                                ": taken as its tilt limit (--tilt-range keeps the shots inside "
                                "it); such frames are used at the reported tilt");
          say("warning: " + oc.warnings.back());
          tilt_limit_warned = true;
        }
        last_reported = p;
        return;
      }
      if (dpan > options.move_tolerance_deg || tilt_short ||
          std::abs(p.zoom - want.zoom) > 0.05) {
        const bool stuck = last_reported && std::abs(last_reported->pan_deg - p.pan_deg) < 0.01 &&
                           std::abs(last_reported->tilt_deg - p.tilt_deg) < 0.01 &&
                           std::abs(last_reported->zoom - p.zoom) < 0.001;
        throw std::runtime_error(
            "shot " + what + ": commanded pan " + Fixed(want.pan_deg, 2) + " tilt " +
            Fixed(want.tilt_deg, 2) + " zoom " + Fixed(want.zoom, 3) + ", the head reports pan " +
            Fixed(p.pan_deg, 2) + " tilt " + Fixed(p.tilt_deg, 2) + " zoom " + Fixed(p.zoom, 3) +
            (stuck ? ": the head does not move (is PTZ control allowed for this user? is the "
                     "head locked or in a tour?)"
                   : ": the head does not go where it is told (check its pan/tilt range, give "
                     "--tilt-range, or raise --move-tolerance-deg)"));
      }
      last_reported = p;
    };
    auto shoot = [&](const measure::ShotRequest& r) -> measure::ShotResult {
      if (auto replay = record.Find(r)) {
        ++oc.shots_replayed;
        return *replay;
      }
      const auto shot_t0 = SteadyClock::now();
      if (r.approach_deg != 0.0) {
        head.Move(r.key + " (approach)",
                  {measure::WrapDeg180(r.pan_deg + r.approach_deg),
                   std::clamp(r.tilt_deg + r.approach_deg, options.tilt_min_deg,
                              options.tilt_max_deg),
                   r.zoom},
                  false);
      }
      const drivers::PtzPosition want{r.pan_deg, r.tilt_deg, r.zoom};
      head.Move(r.key, want, true);
      const cv::Mat frame = head.FreshFrame(r.key);
      const drivers::PtzPosition at = head.Position(r.key);
      check_arrived(r.key, want, at);
      measure::ShotResult s;
      s.pan_deg = at.pan_deg;
      s.tilt_deg = at.tilt_deg;
      s.zoom = at.zoom;
      s.markers = measure::DetectGcpMarkers(frame, options.survey.detection);
      if (options.save_frames) cv::imwrite(cam_dir + "/frames/" + FileKey(r.key) + ".jpg", frame);
      record.Append(r, s, std::chrono::duration<double>(SteadyClock::now() - shot_t0).count());
      ++oc.shots_taken;
      return s;
    };
    measure::GcpSurveyResult res = measure::SurveyGcps(SurveyCameraFromConfig(cc, options), gcps,
                                                       shoot, options.survey, say);
    oc.rms_deg = RmsAngleDeg(res.calibration);
    for (const auto& id : res.gcps_never_seen) {
      oc.warnings.push_back("marker of " + id + " never seen when aimed at: its board may face "
                            "away from this camera or be hidden, or its surveyed position is "
                            "wrong (the calibration uses the other GCPs)");
    }
    if (!res.calibration.converged) {
      oc.warnings.push_back("the LM solve did not converge within its iterations");
    }
    if (oc.rms_deg > options.max_rms_deg) {
      std::string worst;
      const Json per = PerGcp(res.calibration);
      double w = -1.0;
      for (const auto& [id, g] : per.items()) {
        if (g["rms_deg"].get<double>() > w) {
          w = g["rms_deg"].get<double>();
          worst = id;
        }
      }
      oc.error = "residual RMS " + Fixed(oc.rms_deg, 3) + " deg over the bound " +
                 Fixed(options.max_rms_deg, 3) + " deg (--max-rms-deg); worst GCP " + worst +
                 " (" + Fixed(w, 3) +
                 " deg): check its surveyed coordinates and that its board has not moved; a head "
                 "whose repeatability is worse than the bound needs a larger one";
    } else {
      oc.ok = true;
      oc.write = true;
    }
    oc.result = std::move(res);
  } catch (const std::exception& e) {
    oc.error = e.what();
  }
  oc.elapsed_s = std::chrono::duration<double>(SteadyClock::now() - t0).count();
  if (!oc.ok) say("FAILED: " + oc.error);
  return oc;
}

// After the calibration: each station of the patrol shot once (all cameras at a station move
// together, as icewatchd's visit) and measured by icewatchd's own measurer into its database, so
// that the daemon starts with every station's keyframe and, with open_water, its open-water
// reference. config: the site config with the calibration file just written.
Json ShootPatrolReferences(daemon::Config config, const std::string& cal_path,
                           const CommissionOptions& options, Log& log) {
  config.site.calibration_file = cal_path;
  for (const auto& p : daemon::ApplyCalibrationMounts(&config)) {
    log("references", "calibration: " + p);
  }
  if (config.measurement.method != "stereo") {
    throw tools::UsageError("--references: $.measurement.method is \"" +
                            config.measurement.method + "\"; references need \"stereo\"");
  }
  if (config.patrols.empty()) throw tools::UsageError("--references: $.patrols: none");
  const daemon::PatrolConfig* patrol =
      options.patrol.empty() ? &config.patrols.front() : config.FindPatrol(options.patrol);
  if (patrol == nullptr) {
    throw tools::UsageError("--patrol: " + options.patrol + " is not a patrol of the config");
  }
  const std::vector<daemon::StationConfig> stations = daemon::PatrolStations(config, *patrol);
  std::map<std::string, std::unique_ptr<CameraHead>> heads;
  for (const auto& c : config.cameras) {
    heads[c.id] = std::make_unique<CameraHead>(c, options, [&log, id = c.id](const std::string& m) {
      log(id, m);
    });
  }
  const std::string& db = config.storage.database;
  if (!fs::path(db).parent_path().empty()) fs::create_directories(fs::path(db).parent_path());
  daemon::Store store(db);
  if (options.open_water) {
    daemon::OpenWaterDeclaration d;
    d.declared = daemon::Clock::now();
    d.expires = d.declared + std::chrono::hours(1);
    d.patrols = 1;
    d.note = "icewatch commission --open-water";
    store.DeclareOpenWater(d);
  }
  const daemon::Clock::time_point started = daemon::Clock::now();
  daemon::PatrolRunRecord run;
  run.id = store.BeginPatrolRun(patrol->name, "commission", started);
  const std::unique_ptr<daemon::StationMeasurer> measurer =
      daemon::MakeStationMeasurer(config, &store);
  const std::unique_ptr<daemon::PatrolMeasurement> measuring = measurer->Begin(config);
  Json views = Json::array();
  for (const auto& st : stations) {
    daemon::StationObservations obs;
    obs.station = st.name;
    std::vector<std::string> ids;
    for (const auto& [id, target] : st.targets) {
      if (heads.count(id) && target.position) ids.push_back(id);
      if (!target.position) log(id, "station " + st.name + ": a preset target: not shot");
    }
    obs.captures.resize(ids.size());
    std::vector<std::thread> threads;
    for (std::size_t k = 0; k < ids.size(); ++k) {
      threads.emplace_back([&, k] {
        daemon::StationCapture& cap = obs.captures[k];
        cap.camera_id = ids[k];
        cap.station = st.name;
        const std::string what = "station " + st.name;
        try {
          CameraHead& head = *heads.at(ids[k]);
          head.Move(what, *st.targets.at(ids[k]).position, true);
          cv::Mat image = head.FreshFrame(what);
          cap.frame = drivers::Frame{image, drivers::Clock::now(), 0};
          cap.reported = head.Position(what);
        } catch (const std::exception& e) {
          cap.status = "camera_down";
          cap.detail = e.what();
          log(ids[k], "FAILED: " + std::string(e.what()));
        }
      });
    }
    for (auto& t : threads) t.join();
    bool ok = !obs.captures.empty();
    for (const auto& c : obs.captures) ok = ok && c.ok();
    (ok ? run.stations_ok : run.stations_failed) += 1;
    for (const auto& s : measuring->AddStation(obs)) {
      views.push_back({{"station", s.station},
                       {"camera_id", s.camera_id},
                       {"decision", s.segmentation.value("decision", "")},
                       {"ice_fraction", s.segmentation.value("ice_fraction", 0.0)}});
    }
    log("references", "station " + st.name + (ok ? " shot" : " incomplete"));
  }
  const daemon::IceMeasurement m = measuring->Finish();
  run.patrol = patrol->name;
  run.finished = daemon::Clock::now();
  run.status = run.stations_failed == 0 ? "ok" : (run.stations_ok > 0 ? "partial" : "failed");
  run.duration_s = std::chrono::duration<double>(*run.finished - started).count();
  run.detail = options.open_water ? "commission --open-water" : "commission --references";
  store.FinishPatrolRun(run);
  int keyframes = 0, open_water = 0;
  const std::vector<daemon::ReferenceRecord> all_keyframes = store.ReferenceList();
  for (const auto& r : all_keyframes) keyframes += r.time >= started ? 1 : 0;
  for (const auto& a : store.AppearanceList()) open_water += a.updated >= started ? 1 : 0;
  return {{"database", db},
          {"patrol", patrol->name},
          {"patrol_run_id", run.id},
          {"stations", stations.size()},
          {"stations_ok", run.stations_ok},
          {"keyframes_stored", keyframes},  // built by this run (a rerun registers to them)
          {"keyframes_total", all_keyframes.size()},
          {"open_water_declared", options.open_water},
          {"open_water_references_stored", open_water},
          {"area_m2", m.area_m2 ? Json(*m.area_m2) : Json()},
          {"views", views}};
}

Json OutcomeJson(const CameraOutcome& oc) {
  Json j;
  j["status"] = oc.ok ? "ok" : "failed";
  if (!oc.error.empty()) j["error"] = oc.error;
  j["warnings"] = oc.warnings;
  j["elapsed_s"] = oc.elapsed_s;
  j["shots_taken"] = oc.shots_taken;
  j["shots_replayed"] = oc.shots_replayed;
  if (oc.result) {
    const auto& r = *oc.result;
    j["calibration"] = measure::SurveyCalibrationJson(r);
    j["rms_deg"] = oc.rms_deg;
    j["per_gcp"] = PerGcp(r.calibration);
    j["frames"] = r.frames;
    j["sweep"] = {{"frames_planned", r.sweep.poses.size()},
                  {"frames_shot", r.sweep_frames},
                  {"zoom", r.sweep.zoom},
                  {"fov_deg", {r.sweep.hfov_deg, r.sweep.vfov_deg}},
                  {"sightings", r.sightings.size()}};
  }
  return j;
}

// Reads the existing calibration file (to keep the cameras not commissioned now), or a new one.
Json ExistingCalibration(const std::string& path) {
  Json j = {{"format", "icewatch-calibration/1"}, {"cameras", Json::object()}};
  std::ifstream in(path);
  if (!in) return j;
  Json old = Json::parse(in, nullptr, false);
  if (old.is_object() && old.value("format", "") == "icewatch-calibration/1" &&
      old.contains("cameras") && old["cameras"].is_object()) {
    return old;
  }
  return j;
}

void WriteAtomically(const std::string& path, const Json& j) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw std::runtime_error(path + ": cannot open " + tmp + " for writing");
    out << j.dump(2) << "\n";
    if (!out) throw std::runtime_error(path + ": write failed");
  }
  fs::rename(tmp, path);
}

std::vector<std::string> SplitComma(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

CommissionOptions ParseOptions(const tools::Args& args) {
  CommissionOptions o;
  o.survey.sweep.marker_side_m = args.Num("marker-side-m", o.survey.sweep.marker_side_m);
  o.max_rms_deg = args.Num("max-rms-deg", o.max_rms_deg);
  o.move_tolerance_deg = args.Num("move-tolerance-deg", o.move_tolerance_deg);
  if (!(o.max_rms_deg > 0.0)) throw tools::UsageError("--max-rms-deg: must be > 0");
  if (!(o.move_tolerance_deg > 0.0)) throw tools::UsageError("--move-tolerance-deg: must be > 0");
  if (auto tr = args.OptStr("tilt-range")) {
    const auto parts = SplitComma(*tr);
    try {
      if (parts.size() != 2) throw std::invalid_argument("two numbers");
      o.tilt_min_deg = std::stod(parts[0]);
      o.tilt_max_deg = std::stod(parts[1]);
    } catch (const std::exception&) {
      throw tools::UsageError("--tilt-range: must be MIN,MAX in degrees, got " + *tr);
    }
    if (!(o.tilt_max_deg > o.tilt_min_deg)) {
      throw tools::UsageError("--tilt-range: MAX must be above MIN, got " + *tr);
    }
  }
  if (args.Flag("full-sweep")) o.survey.sweep_stop_gcps = 0;
  o.save_frames = args.Flag("save-frames");
  o.frames = args.Str("frames", o.frames);
  if (o.frames != "auto" && o.frames != "snapshot" && o.frames != "rtsp") {
    throw tools::UsageError("--frames: must be auto, snapshot or rtsp, got " + o.frames);
  }
  o.rtsp_lag_s = args.Num("rtsp-lag-s", o.rtsp_lag_s);
  if (!(o.rtsp_lag_s >= 0.0 && o.rtsp_lag_s <= 30.0)) {
    throw tools::UsageError("--rtsp-lag-s: must be in [0, 30]");
  }
  o.restart = args.Flag("restart");
  o.open_water = args.Flag("open-water");
  o.references = args.Flag("references") || o.open_water;
  o.patrol = args.Str("patrol", "");
  if (!o.references && !o.patrol.empty()) {
    throw tools::UsageError("--patrol: only with --references or --open-water");
  }
  try {
    o.survey.Check();
  } catch (const std::invalid_argument& e) {
    throw tools::UsageError(std::string("options: ") + e.what());
  }
  return o;
}

}  // namespace

int RunCommission(const Argv& argv) {
  const tools::Args args(argv, {"help", "full-sweep", "restart", "save-frames", "references",
                                "open-water"});
  if (args.HelpRequested()) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  args.RejectUnknown({"help", "config", "out", "cameras", "marker-side-m", "max-rms-deg",
                      "move-tolerance-deg", "tilt-range", "full-sweep", "restart", "save-frames",
                      "frames", "rtsp-lag-s", "references", "open-water", "patrol"});
  const std::string config_path = args.Str("config");
  daemon::Config config;
  try {
    config = daemon::LoadConfig(config_path);
  } catch (const daemon::ConfigError& e) {
    throw tools::UsageError(std::string("--config: ") + e.what());
  }
  const CommissionOptions options = ParseOptions(args);
  const std::string out_dir = args.Str("out", "commission");
  std::vector<const daemon::CameraConfig*> cameras;
  if (auto list = args.OptStr("cameras")) {
    for (const auto& id : SplitComma(*list)) {
      const daemon::CameraConfig* c = config.FindCamera(id);
      if (!c) throw tools::UsageError("--cameras: " + id + " is not a camera of " + config_path);
      cameras.push_back(c);
    }
  } else {
    for (const auto& c : config.cameras) cameras.push_back(&c);
  }
  if (cameras.empty()) throw tools::UsageError(config_path + ": $.cameras: no camera to commission");
  if (config.site.gcps.size() < 3) {
    throw tools::UsageError(config_path + ": $.site.gcps: " +
                            std::to_string(config.site.gcps.size()) +
                            " GCP(s); a calibration needs at least 3 surveyed GCP markers");
  }
  if (config.site.gcps.size() > 50) {
    throw tools::UsageError(config_path + ": $.site.gcps: more than 50 (DICT_4X4_50 ids)");
  }
  std::vector<measure::SurveyGcp> gcps;
  for (std::size_t i = 0; i < config.site.gcps.size(); ++i) {
    gcps.push_back({config.site.gcps[i].id, static_cast<int>(i), config.site.gcps[i].enu});
  }
  for (const auto* c : cameras) {
    if (c->driver == "fake" || c->driver == "sim") {
      throw tools::UsageError(config_path + ": camera " + c->id + ": driver \"" + c->driver +
                              "\" is in-process; commissioning runs over a camera's network "
                              "drivers (onvif, hikvision, dahua)");
    }
  }
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw tools::UsageError("--out " + out_dir + ": " + ec.message());
  const std::string cal_path = config.site.calibration_file.empty()
                                   ? out_dir + "/calibration.json"
                                   : config.site.calibration_file;
  spdlog::set_level(spdlog::level::warn);  // the drivers' info lines; the progress is ours
  Log log;
  const auto t0 = SteadyClock::now();
  std::vector<CameraOutcome> outcomes(cameras.size());
  {
    std::vector<std::thread> threads;
    for (std::size_t i = 0; i < cameras.size(); ++i) {
      threads.emplace_back([&, i] {
        outcomes[i] = CommissionCamera(*cameras[i], gcps, options, out_dir, log);
      });
    }
    for (auto& t : threads) t.join();
  }
  const double elapsed = std::chrono::duration<double>(SteadyClock::now() - t0).count();

  Json cal = ExistingCalibration(cal_path);
  bool any_written = false, all_ok = true;
  for (const auto& oc : outcomes) {
    all_ok = all_ok && oc.ok;
    if (oc.write) {
      cal["cameras"][oc.id] = measure::SurveyCalibrationJson(*oc.result);
      any_written = true;
    }
  }
  if (any_written) {
    fs::create_directories(fs::path(cal_path).parent_path().empty()
                               ? fs::path(".")
                               : fs::path(cal_path).parent_path(),
                           ec);
    WriteAtomically(cal_path, cal);
  }
  Json report;
  report["format"] = "icewatch-commission-report/1";
  report["config"] = config_path;
  report["calibration_file"] = any_written ? cal_path : "";
  report["elapsed_s"] = elapsed;
  report["cameras"] = Json::object();
  for (const auto& oc : outcomes) report["cameras"][oc.id] = OutcomeJson(oc);
  bool references_ok = true;
  if (options.references) {
    if (!all_ok || !any_written) {
      report["references"] = {{"error", "not shot: a camera was not calibrated"}};
      references_ok = false;
    } else {
      log("references", "shooting the patrol's stations for the daemon's references");
      try {
        report["references"] = ShootPatrolReferences(config, cal_path, options, log);
        references_ok = report["references"]["stations_ok"].get<int>() ==
                        report["references"]["stations"].get<int>();
      } catch (const tools::UsageError&) {
        throw;
      } catch (const std::exception& e) {
        report["references"] = {{"error", e.what()}};
        log("references", std::string("FAILED: ") + e.what());
        references_ok = false;
      }
    }
  }
  WriteAtomically(out_dir + "/report.json", report);
  std::printf("%s\n", report.dump(2).c_str());
  for (const auto& oc : outcomes) {
    if (oc.ok) {
      log(oc.id, "calibrated in " + Fixed(oc.elapsed_s, 1) + " s: rms " + Fixed(oc.rms_deg, 3) +
                     " deg (" + Fixed(oc.result->calibration.rms_px, 2) + " px, " +
                     Fixed(oc.result->calibration.rms_m, 3) + " m)");
    }
    for (const auto& w : oc.warnings) log(oc.id, "warning: " + w);
  }
  if (any_written) {
    std::fprintf(stderr, "calibration written to %s%s\n", cal_path.c_str(),
                 config.site.calibration_file.empty()
                     ? " (set site.calibration_file in the config to this path)"
                     : "");
  }
  std::fprintf(stderr, "commissioning took %.1f s; report in %s/report.json\n", elapsed,
               out_dir.c_str());
  if (!all_ok) {
    std::fprintf(stderr, "some cameras failed (see above); fix the cause and rerun the same "
                         "command: the shots taken are replayed from %s\n", out_dir.c_str());
  }
  if (options.references && references_ok) {
    const Json& r = report["references"];
    std::fprintf(stderr,
                 "references: %d keyframe(s) built (%d in all), %d open-water reference(s) "
                 "recorded, in %s\n",
                 r["keyframes_stored"].get<int>(), r["keyframes_total"].get<int>(),
                 r["open_water_references_stored"].get<int>(),
                 r["database"].get<std::string>().c_str());
  }
  return all_ok && references_ok ? 0 : 1;
}

}  // namespace icewatch::cli
