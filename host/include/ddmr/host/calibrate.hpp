// ddmr/host/calibrate.hpp — `ddmr calibrate`: the robot's systematic odometry errors measured
// with Borenstein and Feng's UMBmark (J. Borenstein, L. Feng, "Measurement and correction of
// systematic odometry errors in mobile robots", IEEE Trans. Robotics and Automation 12(6), 1996),
// turned into the corrected wheel radii and track width (docs/deploy.md, "Calibration").
//
// The test: the robot drives a square of side S, n times clockwise and n times counter-clockwise,
// each run from the same start, its forward axis along the first side. After each run the builder
// measures where the robot really is relative to the start: the end error (x, y), x forward along
// the first side, y to the left. Odometry cannot see these errors (it believes it is back at the
// start); only a tape measure (or the simulation's truth) can.
//
// Two systematic errors, small angles (the paper's linear model, in this frame):
//   - type A, the track width b is wrong: every 90° turn the odometry believes in is really
//     90° − α (α > 0: the real robot turns less, its real track is wider);
//   - type B, the wheels' radii differ (E_d = D_R / D_L ≠ 1): every side the odometry believes
//     straight is really an arc that turns by β (β > 0: to the left, the right wheel is larger).
// A square then ends, to first order in α and β,
//   clockwise at         (x, y) = (−2S(α + β), −2S(α + β)),
//   counter-clockwise at (x, y) = ( 2S(β − α), −2S(β − α)),
// so the centres of gravity of the n end errors of each direction give (Borenstein and Feng's
// eq. for α and β, from x and from y; the two are averaged here)
//   α = (x_cw + x_ccw) / (−4S) = (y_cw − y_ccw) / (−4S),
//   β = (x_cw − x_ccw) / (−4S) = (y_cw + y_ccw) / (−4S),
// and from them
//   E_b = 90° / (90° − α)        the real track is E_b times the one configured,
//   R = (S/2) / sin(β/2)         the radius of the arc each "straight" side really is,
//   E_d = (R + b/2) / (R − b/2)  the ratio of the real wheel radii beyond the configured one
//                                (b the corrected track), computed as
//                                (S/2 + (b/2) sin(β/2)) / (S/2 − (b/2) sin(β/2)) (no 1/0 at β = 0).
// The corrected radii keep the configured mean radius r (UMBmark does not see it: a robot with
// both wheels too large still closes the square; measure r by rolling, docs/deploy.md):
//   q = E_d · r_R / r_L,   r_L' = 2r / (q + 1),   r_R' = q · r_L'
// (with equal configured wheels: r_L' = r · 2/(E_d + 1), r_R' = r · 2/(1/E_d + 1), the paper's
// correction factors). Start-up tool code: allocates, throws; never in the cycle.
#pragma once

#include <string>
#include <vector>

#include "ddmr/firmware/model.hpp"

namespace ddmr::host {

struct EndError {
    double x_m = 0.0;  // [m] forward along the first side of the square
    double y_m = 0.0;  // [m] to the left of it
};

struct UmbmarkResult {
    EndError cg_cw{}, cg_ccw{};   // centres of gravity of the end errors
    double alpha_rad = 0.0;       // type A: the real turn is 90° − α
    double beta_rad = 0.0;        // type B: each side really turns by β
    double E_b = 1.0;             // real track / configured track
    double E_d = 1.0;             // real r_R/r_L over the configured r_R/r_L
    double track_width_m = 0.0;   // corrected (full) track b
    double right_radius_m = 0.0;  // corrected wheel radii (their mean kept)
    double left_radius_m = 0.0;
};

// `robot` is the configuration the runs were driven with (its radii and track are corrected).
// Throws std::invalid_argument naming what is wrong: side not > 0, no run in a direction, a
// non-finite error, errors so large that the model (small angles) does not hold (|α| or |β| above
// 10°, or the track beyond the arc's radius).
UmbmarkResult umbmark(double side_m, const std::vector<EndError>& cw, const std::vector<EndError>& ccw,
                      const fw::RobotParams& robot);

// The corrected robot keys as YAML, ready to paste into the robot: section (with the figures).
std::string format_umbmark(double side_m, std::size_t n_cw, std::size_t n_ccw, const UmbmarkResult& r,
                           const fw::RobotParams& robot);

// The square as a waypoint path ("x,y" rows, trajectory.waypoints.file): from (0, 0) heading +x,
// side `side_m`, the corners rounded with radius `corner_radius_m` (a spline through the points
// every `spacing_m` along the sides and arcs), clockwise or counter-clockwise, back to (0, 0).
std::vector<std::pair<double, double>> umbmark_square(double side_m, bool clockwise, double corner_radius_m = 0.25,
                                                      double spacing_m = 0.25);

// `ddmr calibrate umbmark` / `ddmr calibrate square` (cli.hpp): 0 done, 2 bad input.
struct CalibrateOptions {
    enum class Which { none, umbmark, square } which = Which::none;
    double side_m = 4.0;
    std::vector<std::string> cw, ccw;  // "x,y" [m] each
    std::string config_file;           // the robot the runs were driven with
    bool clockwise = true;             // square
    double corner_radius_m = 0.25;     // square
    std::string out_file;              // square: the CSV ("" = stdout)
};
int run_calibrate(const CalibrateOptions& o);

}  // namespace ddmr::host
