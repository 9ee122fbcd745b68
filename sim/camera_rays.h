// Per-frame ray generation for the true camera: pixel -> undistorted normalised coordinate
// (inverting OpenCV's radial model through a lookup table) -> ray in ENU.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "sim/renderer.h"

namespace icewatch::sim {

struct CameraRays {
  TrueIntrinsics k;
  int width = 0;
  int height = 0;
  Eigen::Vector3d centre_enu = Eigen::Vector3d::Zero();
  // Camera axes in ENU: x right, y down, z forward (enu_from_cam columns).
  Eigen::Vector3d right = Eigen::Vector3d::UnitX();
  Eigen::Vector3d down = -Eigen::Vector3d::UnitZ();
  Eigen::Vector3d forward = Eigen::Vector3d::UnitY();
  std::vector<double> xd;  // distorted normalised x per column
  std::vector<double> yd;  // distorted normalised y per row
  // r_u / r_d as a function of r_d^2 on [0, rd2_max].
  std::vector<double> undistort_scale;
  double rd2_max = 0.0;
  double ru_max = 0.0;  // undistorted radius at rd2_max

  // Undistorted normalised coordinate of pixel (u, v) (integer pixels).
  void Undistorted(int u, int v, double* xu, double* yu) const {
    UndistortedAt(xd[u], yd[v], xu, yu);
  }
  void UndistortedAt(double x, double y, double* xu, double* yu) const {
    const double r2 = x * x + y * y;
    double f = r2 * lut_scale_;
    const int n = static_cast<int>(undistort_scale.size()) - 1;
    if (f >= n) f = n - 1e-9;
    const int i = static_cast<int>(f);
    const double w = f - i;
    const double s = undistort_scale[i] + w * (undistort_scale[i + 1] - undistort_scale[i]);
    *xu = x * s;
    *yu = y * s;
  }
  // Pinhole + distortion forward projection of an undistorted normalised coordinate (radius
  // clamped to ru_max so far-off points stay outside the image instead of folding back).
  Eigen::Vector2d Distort(double xu, double yu) const;
  Eigen::Vector3d Ray(double xu, double yu) const { return forward + xu * right + yu * down; }

  double lut_scale_ = 0.0;
};

CameraRays MakeCameraRays(const ScenarioCamera& camera, const TruePointing& pointing);

}  // namespace icewatch::sim
