// Two-camera ranging on the surface plane (DESIGN.md section 3): the seed study's law of sines,
// the general weighted least-squares intersection of ground rays with covariance, the DRMS bound
// and the edge-normal precision s_n of the error model. Radians inside.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace icewatch::measure {

// Law of sines: cameras B and D a baseline d apart; alpha at B and beta at D are the interior
// angles between the baseline and the rays to the target O; gamma = pi - alpha - beta.
struct LawOfSinesResult {
  bool ok = false;
  std::string failure;
  double range_from_first_m = 0.0;   // OB = d sin(beta) / sin(gamma)
  double range_from_second_m = 0.0;  // OD = d sin(alpha) / sin(gamma)
  double gamma_rad = 0.0;
};
// min_gamma_rad: intersection angles below this are degenerate (rays nearly parallel).
LawOfSinesResult LawOfSines(double baseline_m, double alpha_rad, double beta_rad,
                            double min_gamma_rad = 1e-6);

// A ray on the surface plane: origin (camera foot, E/N) and bearing (azimuth, clockwise from
// north) with its 1-sigma bearing noise.
struct GroundRay {
  Eigen::Vector2d origin_en = Eigen::Vector2d::Zero();
  double azimuth_rad = 0.0;
  double sigma_rad = 0.0;  // <= 0: unit weight
  Eigen::Vector2d Direction() const;
};

struct RayIntersection {
  bool ok = false;
  std::string failure;
  Eigen::Vector2d point_en = Eigen::Vector2d::Zero();
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();  // m^2, from the bearing noise
  std::vector<double> ranges_m;                          // along each ray, > 0
  double gamma_rad = 0.0;  // smallest pairwise intersection angle (sin-folded into [0, pi/2])
  double drms_m = 0.0;     // sqrt(trace(covariance))
};

struct IntersectOptions {
  double min_gamma_rad = 1e-4;  // smaller: parallel rays, no fix
  double min_range_m = 0.0;     // a fix at or closer than this along any ray (or behind) fails
  void Check() const;
};

// Least squares over the perpendicular offsets from each ray, weighted by 1/(r_i sigma_i)^2
// (re-weighted once with the ranges of the first solution). Two or more rays.
RayIntersection IntersectGroundRays(const std::vector<GroundRay>& rays,
                                    const IntersectOptions& options = {});

// DRMS = sqrt(r_A^2 s_A^2 + r_B^2 s_B^2) / sin(gamma).
double DrmsBound(double range_a_m, double sigma_a_rad, double range_b_m, double sigma_b_rad,
                 double gamma_rad);

// Per-camera precision of a surface point (DESIGN.md section 3, error model).
// Lateral (bearing): s_lat = r sqrt(s_theta^2 + (s_col/fx)^2).
double LateralPrecision(double range_m, double sigma_bearing_rad, double sigma_col_px, double fx);
// Radial (depression, edge row, water level):
// s_rad = sqrt((r^2/H s_delta)^2 + (r^2/(H fy) s_row)^2 + (r s_H/H)^2).
double RadialPrecision(double range_m, double height_m, double sigma_depression_rad, double fy,
                       double sigma_row_px, double sigma_height_m);

// One camera's view of an edge point for the edge-normal precision.
struct EdgeView {
  Eigen::Vector2d line_of_sight = Eigen::Vector2d::UnitY();  // u_c, horizontal, any length
  double sigma_lateral_m = 0.0;
  double sigma_radial_m = 0.0;
};
// s_n = ( sum_c (n.n_c)^2/s_lat,c^2 + (n.u_c)^2/s_rad,c^2 )^(-1/2); n the edge normal (any
// length). Returns +inf if no view constrains n.
double EdgeNormalPrecision(const Eigen::Vector2d& edge_normal, const std::vector<EdgeView>& views);

}  // namespace icewatch::measure
