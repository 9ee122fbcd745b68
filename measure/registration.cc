#include "measure/registration.h"

#include "measure/direct_alignment.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

namespace icewatch::measure {

namespace {

constexpr double kDeg = M_PI / 180.0;

// The translation (frame - keyframe, pixels) that phase correlation finds between the masked
// regions: outside the mask both images are their masked mean (the surface changes between
// captures), and a Hann window keeps the crop's borders out of the spectrum.
cv::Vec2d PhaseShift(const cv::Mat& keyframe, const cv::Mat& frame, const cv::Mat& mask) {
  auto masked = [&](const cv::Mat& gray) {
    cv::Mat1f f;
    gray.convertTo(f, CV_32F);
    f.setTo(cv::Scalar(cv::mean(gray, mask)[0]), mask == 0);
    return f;
  };
  cv::Mat window;
  cv::createHanningWindow(window, keyframe.size(), CV_32F);
  const cv::Point2d shift = cv::phaseCorrelate(masked(keyframe), masked(frame), window);
  return {shift.x, shift.y};
}

// (I - local mean) / local standard deviation, mapped to 8 bits around 128 (40 levels per
// sigma). The floor on the deviation (3 grey levels) keeps flat, noisy regions from being
// amplified into texture.
cv::Mat LocalContrastNormalized(const cv::Mat& gray, double sigma) {
  cv::Mat1f f, mean, dev2;
  gray.convertTo(f, CV_32F);
  cv::GaussianBlur(f, mean, cv::Size(), sigma, sigma, cv::BORDER_REPLICATE);
  f -= mean;
  cv::multiply(f, f, dev2);
  cv::GaussianBlur(dev2, dev2, cv::Size(), sigma, sigma, cv::BORDER_REPLICATE);
  cv::Mat1b out(gray.size());
  for (int r = 0; r < f.rows; ++r) {
    const float* pf = f.ptr<float>(r);
    const float* pd = dev2.ptr<float>(r);
    unsigned char* po = out.ptr(r);
    for (int c = 0; c < f.cols; ++c) {
      po[c] = cv::saturate_cast<unsigned char>(128.0f + 40.0f * pf[c] /
                                               std::sqrt(std::max(pd[c], 9.0f)));
    }
  }
  return out;
}

void Require(bool ok, const char* field, double value, const char* what) {
  if (!ok) {
    throw std::invalid_argument(std::string("RegistrationOptions.") + field + " = " +
                                std::to_string(value) + ": " + what);
  }
}

double Wrap180(double deg) {
  deg = std::fmod(deg + 180.0, 360.0);
  if (deg < 0) deg += 360.0;
  return deg - 180.0;
}

bool OrbFallback(const cv::Mat& keyframe, const cv::Mat& frame, const cv::Mat& mask,
                 const RegistrationOptions& o, cv::Matx23d& key_to_frame, int& inliers,
                 double& ratio, std::string& failure) {
  auto orb = cv::ORB::create(2000);
  std::vector<cv::KeyPoint> kk, kf;
  cv::Mat dk, df;
  orb->detectAndCompute(keyframe, mask, kk, dk);
  orb->detectAndCompute(frame, cv::noArray(), kf, df);
  if (kk.size() < 8 || kf.size() < 8) {
    failure = "too few ORB features";
    return false;
  }
  cv::BFMatcher matcher(cv::NORM_HAMMING, true);
  std::vector<cv::DMatch> matches;
  matcher.match(dk, df, matches);
  std::vector<cv::Point2f> pk, pf;
  for (const auto& m : matches) {
    pk.push_back(kk[static_cast<size_t>(m.queryIdx)].pt);
    pf.push_back(kf[static_cast<size_t>(m.trainIdx)].pt);
  }
  if (pk.size() < 8) {
    failure = "too few ORB matches";
    return false;
  }
  std::vector<unsigned char> in;
  cv::Mat a = cv::estimateAffinePartial2D(pk, pf, in, cv::RANSAC, 1.5, 2000, 0.995, 10);
  inliers = static_cast<int>(std::count(in.begin(), in.end(), 1));
  ratio = static_cast<double>(inliers) / static_cast<double>(pk.size());
  if (a.empty() || inliers < o.min_inliers) {
    failure = "too few RANSAC inliers (" + std::to_string(inliers) + ")";
    return false;
  }
  // Drop the similarity's scale: the zoom is the same, so the motion is Euclidean.
  const double s = std::hypot(a.at<double>(0, 0), a.at<double>(1, 0));
  key_to_frame = cv::Matx23d(a.at<double>(0, 0) / s, a.at<double>(0, 1) / s, a.at<double>(0, 2),
                             a.at<double>(1, 0) / s, a.at<double>(1, 1) / s, a.at<double>(1, 2));
  return true;
}

Eigen::Vector3d Ray(const PinholeIntrinsics& k, double u, double v) {
  return Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0).normalized();
}

}  // namespace

void RegistrationOptions::Check() const {
  Require(pyramid_levels >= 0 && pyramid_levels <= 6, "pyramid_levels", pyramid_levels,
          "must be in [0, 6]");
  Require(finest_level >= 0 && finest_level <= pyramid_levels, "finest_level", finest_level,
          "must be in [0, pyramid_levels]");
  Require(max_iterations >= 1, "max_iterations", max_iterations, "must be >= 1");
  Require(eps > 0, "eps", eps, "must be > 0");
  Require(eps_px > 0, "eps_px", eps_px, "must be > 0");
  Require(max_points >= 100, "max_points", max_points, "must be >= 100");
  Require(min_correlation > 0 && min_correlation < 1, "min_correlation", min_correlation,
          "must be in (0, 1)");
  Require(max_correction_deg > 0, "max_correction_deg", max_correction_deg, "must be > 0");
  Require(max_image_rotation_deg > 0, "max_image_rotation_deg", max_image_rotation_deg,
          "must be > 0");
  Require(min_mask_fraction >= 0 && min_mask_fraction < 1, "min_mask_fraction", min_mask_fraction,
          "must be in [0, 1)");
  Require(min_inliers >= 3, "min_inliers", min_inliers, "must be >= 3");
  Require(contrast_sigma_px > 0 && contrast_sigma_px <= 200, "contrast_sigma_px",
          contrast_sigma_px, "must be in (0, 200]");
}

Eigen::Matrix3d EnuFromCamera(const Pointing& p) {
  const double az = p.azimuth_deg * kDeg, dep = p.depression_deg * kDeg, roll = p.roll_deg * kDeg;
  const Eigen::Vector3d fwd(std::sin(az) * std::cos(dep), std::cos(az) * std::cos(dep),
                            -std::sin(dep));
  const Eigen::Vector3d right0(std::cos(az), -std::sin(az), 0.0);
  const Eigen::Vector3d down0 = fwd.cross(right0);
  // Positive roll: the right axis dips (towards down).
  const Eigen::Vector3d right = std::cos(roll) * right0 + std::sin(roll) * down0;
  const Eigen::Vector3d down = -std::sin(roll) * right0 + std::cos(roll) * down0;
  Eigen::Matrix3d r;
  r.col(0) = right;
  r.col(1) = down;
  r.col(2) = fwd;
  return r;
}

Pointing PointingFromRotation(const Eigen::Matrix3d& r) {
  const Eigen::Vector3d fwd = r.col(2);
  Pointing p;
  const double az = std::atan2(fwd.x(), fwd.y());
  p.azimuth_deg = az / kDeg;
  p.depression_deg = std::asin(std::clamp(-fwd.z(), -1.0, 1.0)) / kDeg;
  const Eigen::Vector3d right0(std::cos(az), -std::sin(az), 0.0);
  const Eigen::Vector3d down0 = fwd.cross(right0);
  p.roll_deg = std::atan2(r.col(0).dot(down0), r.col(0).dot(right0)) / kDeg;
  return p;
}

ImageMotion EstimateImageMotion(const cv::Mat& keyframe, const cv::Mat& frame,
                                const cv::Mat& land_mask, const PinholeIntrinsics& k,
                                const RegistrationOptions& options) {
  options.Check();
  if (keyframe.empty() || keyframe.type() != CV_8U || frame.type() != CV_8U ||
      frame.size() != keyframe.size()) {
    throw std::invalid_argument("EstimateImageMotion: keyframe and frame must be CV_8U, same size");
  }
  if (!land_mask.empty() && (land_mask.size() != keyframe.size() || land_mask.type() != CV_8U)) {
    throw std::invalid_argument("EstimateImageMotion: land mask must be CV_8U of the frame size");
  }
  ImageMotion m;
  const cv::Mat mask = land_mask.empty() ? cv::Mat(keyframe.size(), CV_8U, cv::Scalar(255))
                                         : cv::Mat(land_mask != 0);
  const double frac = static_cast<double>(cv::countNonZero(mask)) / mask.total();
  if (frac < options.min_mask_fraction) {
    m.failure = "land mask covers " + std::to_string(100 * frac) + " % of the frame";
    return m;
  }
  // ECC works on whole images: crop both to the land's bounding box (plus a margin for the
  // motion) so its cost follows the land area, not the frame.
  cv::Rect box = cv::boundingRect(mask);
  const int margin = 48;
  box = cv::Rect(box.x - margin, box.y - margin, box.width + 2 * margin, box.height + 2 * margin) &
        cv::Rect(0, 0, mask.cols, mask.rows);
  internal::DirectAlignOptions dao;
  dao.pyramid_levels = options.pyramid_levels;
  dao.finest_level = options.finest_level;
  dao.max_iterations = options.max_iterations;
  dao.max_points = options.max_points;
  dao.eps_px = options.eps_px;
  internal::DirectAlignResult da =
      internal::AlignEuclidean(keyframe(box), frame(box), mask(box), dao);
  bool searched = false;
  if (!(da.ok && da.correlation >= options.min_correlation) && options.translation_search_retry) {
    internal::DirectAlignOptions from_shift = dao;
    from_shift.initial_shift_px = PhaseShift(keyframe(box), frame(box), mask(box));
    // A start within a pixel of no motion is the alignment that just failed: not run again.
    if (cv::norm(from_shift.initial_shift_px) >= 1.0) {
      internal::DirectAlignResult ds =
          internal::AlignEuclidean(keyframe(box), frame(box), mask(box), from_shift);
      if (ds.ok && ds.correlation >= options.min_correlation) {
        da = ds;
        searched = true;
      }
    }
  }
  double rho = da.correlation;
  std::string failure = da.failure;
  bool normalized = false;
  internal::DirectAlignResult dn;
  if (!(da.ok && rho >= options.min_correlation) && options.contrast_normalized_retry) {
    dn = internal::AlignEuclidean(LocalContrastNormalized(keyframe(box), options.contrast_sigma_px),
                                  LocalContrastNormalized(frame(box), options.contrast_sigma_px),
                                  mask(box), dao);
    if (dn.ok && dn.correlation >= options.min_correlation) {
      normalized = true;
      rho = dn.correlation;
    } else {
      if (failure.empty()) failure = "ECC correlation " + std::to_string(rho) + " too low";
      failure += "; normalised: " + (dn.failure.empty() ? "correlation " +
                                                               std::to_string(dn.correlation)
                                                         : dn.failure);
    }
  }
  if ((da.ok && rho >= options.min_correlation) || normalized) {
    // Back to full-frame coordinates: frame = A (key - o) + b + o, with o the crop origin.
    cv::Matx23d k2f = normalized ? dn.key_to_frame : da.key_to_frame;
    const double ox = box.x, oy = box.y;
    k2f(0, 2) += ox - (k2f(0, 0) * ox + k2f(0, 1) * oy);
    k2f(1, 2) += oy - (k2f(1, 0) * ox + k2f(1, 1) * oy);
    m.keyframe_to_frame = k2f;
    m.correlation = rho;
    m.method = normalized ? "ecc-normalized" : searched ? "ecc-searched" : "ecc";
    m.ok = true;
  } else {
    if (failure.empty()) failure = "ECC correlation " + std::to_string(rho) + " too low";
    m.failure = failure;
    int inliers = 0;
    double ratio = 0;
    cv::Matx23d k2f;
    if (options.feature_fallback &&
        OrbFallback(keyframe, frame, mask, options, k2f, inliers, ratio, failure)) {
      m.keyframe_to_frame = k2f;
      m.inliers = inliers;
      m.correlation = ratio;
      m.method = "orb";
      m.ok = true;
      m.failure.clear();
    } else if (options.feature_fallback) {
      m.failure += "; fallback: " + failure;
    }
  }
  const cv::Matx23d& w = m.keyframe_to_frame;
  m.dx_px = w(0, 0) * k.cx + w(0, 1) * k.cy + w(0, 2) - k.cx;
  m.dy_px = w(1, 0) * k.cx + w(1, 1) * k.cy + w(1, 2) - k.cy;
  m.rotation_deg = std::atan2(w(1, 0), w(0, 0)) / kDeg;
  return m;
}

PoseCorrection MotionToPoseCorrection(const ImageMotion& motion, const PinholeIntrinsics& k,
                                      const Pointing& keyframe_pointing,
                                      const Pointing& frame_reported,
                                      const RegistrationOptions& options) {
  options.Check();
  if (!(k.fx > 0 && k.fy > 0))
    throw std::invalid_argument("MotionToPoseCorrection: fx, fy must be > 0");
  PoseCorrection c;
  c.motion = motion;
  if (!motion.ok) {
    c.reason = "registration failed: " + motion.failure;
    return c;
  }
  // Ray pairs over a grid around the principal point: key-camera ray -> frame-camera ray.
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  const double span_u = k.cx, span_v = k.cy;
  for (int i = -2; i <= 2; ++i) {
    for (int j = -2; j <= 2; ++j) {
      const double u = k.cx + 0.4 * i * span_u, v = k.cy + 0.4 * j * span_v;
      const cv::Matx23d& w = motion.keyframe_to_frame;
      const double u2 = w(0, 0) * u + w(0, 1) * v + w(0, 2);
      const double v2 = w(1, 0) * u + w(1, 1) * v + w(1, 2);
      h += Ray(k, u, v) * Ray(k, u2, v2).transpose();
    }
  }
  // Kabsch: frame_from_key = argmin sum |r_frame - R r_key|^2.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Eigen::Matrix3d frame_from_key = svd.matrixV() * d * svd.matrixU().transpose();
  // r_frame = R_frame^T R_key r_key  =>  R_frame = R_key frame_from_key^T.
  const Eigen::Matrix3d enu_from_frame =
      EnuFromCamera(keyframe_pointing) * frame_from_key.transpose();
  c.refined = PointingFromRotation(enu_from_frame);
  c.dpan_deg = Wrap180(c.refined.azimuth_deg - frame_reported.azimuth_deg);
  c.dtilt_deg = c.refined.depression_deg - frame_reported.depression_deg;
  c.droll_deg = Wrap180(c.refined.roll_deg - frame_reported.roll_deg);
  c.quality = std::clamp(motion.correlation, 0.0, 1.0);
  if (std::abs(motion.rotation_deg) > options.max_image_rotation_deg) {
    c.reason = "implausible image rotation " + std::to_string(motion.rotation_deg) +
               " deg (|.| > max_image_rotation_deg " +
               std::to_string(options.max_image_rotation_deg) + ")";
    return c;
  }
  const double worst =
      std::max({std::abs(c.dpan_deg), std::abs(c.dtilt_deg), std::abs(c.droll_deg)});
  if (worst > options.max_correction_deg) {
    c.reason = "implausible correction " + std::to_string(worst) + " deg > max_correction_deg " +
               std::to_string(options.max_correction_deg);
    return c;
  }
  c.accepted = true;
  c.reason = "ok";
  return c;
}

void KeyframeStore::Set(const std::string& station, const std::string& camera, Keyframe keyframe) {
  if (keyframe.gray.empty() || keyframe.gray.type() != CV_8U) {
    throw std::invalid_argument("KeyframeStore::Set: keyframe for station '" + station +
                                "', camera '" + camera + "' must be a CV_8U grey image");
  }
  frames_[{station, camera}] = std::move(keyframe);
}

const KeyframeStore::Keyframe* KeyframeStore::Find(const std::string& station,
                                                   const std::string& camera) const {
  auto it = frames_.find({station, camera});
  return it == frames_.end() ? nullptr : &it->second;
}

std::optional<PoseCorrection> KeyframeStore::Refine(const std::string& station,
                                                    const std::string& camera,
                                                    const cv::Mat& frame_gray,
                                                    const Pointing& reported,
                                                    const RegistrationOptions& options) const {
  const Keyframe* kf = Find(station, camera);
  if (!kf) return std::nullopt;
  const ImageMotion m =
      EstimateImageMotion(kf->gray, frame_gray, kf->land_mask, kf->intrinsics, options);
  return MotionToPoseCorrection(m, kf->intrinsics, kf->pointing, reported, options);
}

}  // namespace icewatch::measure
