// ddmr/firmware/trajectory.hpp — reference trajectories with analytic derivatives.
//
// Every generator gives, at time t, the reference robot's pose (x_r, y_r, θ_r), its velocities
// v_r, ω_r and their time derivatives v̇_r, ω̇_r, all analytic (no finite differences), so the
// kinematic laws can form q̈_r exactly (docs/paper-notes.md N5/N6). sample() is allocation-free and
// O(1) (the waypoint spline is O(log n), n fixed at start-up).
//
// Curves given as p(t) use one formula (reference_from_curve): for a plane curve with
// derivatives p', p'', p''' w.r.t. its parameter u and a time law u(t):
//   θ = atan2(y', x'),  κ' = (x'y'' − y'x'')/|p'|²   (dθ/du)
//   v = |p'| u̇,  ω = κ' u̇,  v̇ = (p'·p''/|p'|) u̇² + |p'| ü,  ω̇ = κ'' u̇² + κ' ü
//
// No exceptions, no heap (the core builds with -fno-exceptions for a microcontroller): every
// generator validates its parameters in its constructor and keeps the verdict, status(), which
// the owner checks before the first cycle (tools/ turns it into a bad-input error, exit 2). What an
// invalid generator samples is not meant to be used (it may be finite: an eight of negative size
// is still a curve); the owner must not run one whose status() is not ok. The waypoint path
// keeps its points in fixed storage of kMaxWaypoints.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <span>

#include "ddmr/firmware/types.hpp"

namespace ddmr::fw {

struct Reference {
    Pose pose{};
    double v_m_s = 0.0;      // v_r
    double w_rad_s = 0.0;    // ω_r
    double dv_m_s2 = 0.0;    // v̇_r
    double dw_rad_s2 = 0.0;  // ω̇_r
    bool finished = false;   // past the end of a finite trajectory (holds the last pose)
};

// p and its first three derivatives with respect to the curve parameter u; u̇, ü of the time law.
Reference reference_from_curve(const Eigen::Vector2d& p, const Eigen::Vector2d& d1, const Eigen::Vector2d& d2,
                               const Eigen::Vector2d& d3, double u_dot, double u_ddot) noexcept;

enum class TrajectoryError : std::uint8_t {
    none = 0,
    bad_radius,           // circle radius not > 0
    bad_eight,            // figure-eight size or period not > 0
    too_few_waypoints,    // fewer than 2 (index: how many)
    too_many_waypoints,   // more than kMaxWaypoints (index: how many)
    non_finite_waypoint,  // index: the waypoint (1-based)
    repeated_waypoint,    // index: the first of the two equal consecutive waypoints (1-based)
    bad_peak_speed,       // waypoint peak speed not > 0
};

// A generator's construction-time verdict: ok, or what is wrong as one sentence (formatted into
// fixed storage: no allocation, no stdio).
struct TrajectoryStatus {
    TrajectoryError error = TrajectoryError::none;
    std::uint32_t index = 0;  // see TrajectoryError
    char message[80] = {};    // "" when ok
    bool ok() const noexcept { return error == TrajectoryError::none; }
    static TrajectoryStatus make(TrajectoryError e, std::uint32_t index = 0) noexcept;
};

class Trajectory {
public:
    virtual ~Trajectory() = default;
    virtual Reference sample(double t_s) const noexcept = 0;
    // [s] natural end (for a finite path), or a negative number for an endless one.
    virtual double duration_s() const noexcept { return -1.0; }
    // The constructor's validation of the parameters (check before running the trajectory).
    const TrajectoryStatus& status() const noexcept { return status_; }

protected:
    TrajectoryStatus status_{};
};

// Circle of radius r around (cx, cy) at constant speed; starts at angle phase0, counter-clockwise
// for speed > 0.
class CircleTrajectory final : public Trajectory {
public:
    CircleTrajectory(double cx_m, double cy_m, double radius_m, double speed_m_s, double phase0_rad) noexcept;
    Reference sample(double t_s) const noexcept override;

private:
    double cx_, cy_, r_, v_, phase0_;
};

// Figure-eight (lemniscate of Gerono): x = cx + a sin(Ωt), y = cy + (a/2) sin(2Ωt), Ω = 2π/period.
class EightTrajectory final : public Trajectory {
public:
    EightTrajectory(double cx_m, double cy_m, double size_m, double period_s) noexcept;
    Reference sample(double t_s) const noexcept override;

private:
    double cx_, cy_, a_, w_;
};

// Straight line from (x0, y0) with heading θ at constant speed.
class LineTrajectory final : public Trajectory {
public:
    LineTrajectory(double x0_m, double y0_m, double heading_rad, double speed_m_s) noexcept;
    Reference sample(double t_s) const noexcept override;

private:
    double x0_, y0_, th_, v_;
};

// Waypoints joined by a natural cubic spline (chord-length parameter), run from rest to rest
// with a quintic time law whose highest speed is `peak_speed_m_s`:
//   u(t) = S σ(t/T), σ(τ) = 10τ³ − 15τ⁴ + 6τ⁵,
// T chosen so that max_t |p'(u)| u̇ = peak_speed_m_s (the spline's |p'| is not 1 between the
// knots: T = 15 S/(8 v_peak), right for a straight path, would overshoot by up to ~17 %).
// The path's total chord length is S. After T the reference holds the last point (finished).
// Validation: 2 to kMaxWaypoints finite points, no two consecutive ones equal (closer than 1 nm),
// peak speed > 0. The points are copied into the object (fixed storage, about 40 B per point of
// capacity: ~10 KB); construction is O(n) (the spline's tridiagonal solve, then the speed on
// kPeakSamplesPerSegment points per segment), sample() O(log n).
inline constexpr std::size_t kMaxWaypoints = 256;
inline constexpr std::size_t kPeakSamplesPerSegment = 64;

class WaypointTrajectory final : public Trajectory {
public:
    WaypointTrajectory(std::span<const Eigen::Vector2d> points, double peak_speed_m_s) noexcept;
    WaypointTrajectory(std::initializer_list<Eigen::Vector2d> points, double peak_speed_m_s) noexcept
        : WaypointTrajectory(std::span<const Eigen::Vector2d>(points.begin(), points.size()), peak_speed_m_s) {}
    Reference sample(double t_s) const noexcept override;
    double duration_s() const noexcept override { return T_; }
    std::size_t size() const noexcept { return n_; }

private:
    void eval(double u, Eigen::Vector2d& p, Eigen::Vector2d& d1, Eigen::Vector2d& d2,
              Eigen::Vector2d& d3) const noexcept;
    std::size_t n_ = 0;  // points in use (0 when invalid)
    std::array<Eigen::Vector2d, kMaxWaypoints> pts_{};
    std::array<double, kMaxWaypoints> knots_{};            // cumulative chord length [m]
    std::array<Eigen::Vector2d, kMaxWaypoints> second_{};  // spline second derivatives at the knots
    double S_ = 0.0;
    double T_ = 0.0;
};

}  // namespace ddmr::fw
