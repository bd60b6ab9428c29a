// `ddmr calibrate`: UMBmark (Borenstein and Feng 1996), the formulas and their frame in
// ddmr/host/calibrate.hpp; the procedure in docs/deploy.md, "Calibration".
#include "ddmr/host/calibrate.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <stdexcept>

#include "ddmr/host/app_config.hpp"

namespace ddmr::host {

namespace {

constexpr double kPi = 3.14159265358979323846;

EndError centre_of_gravity(const std::vector<EndError>& runs, const char* which) {
    if (runs.empty())
        throw std::invalid_argument(std::string(which) + ": no run given (UMBmark needs runs in both directions)");
    EndError c;
    for (std::size_t i = 0; i < runs.size(); ++i) {
        if (!std::isfinite(runs[i].x_m) || !std::isfinite(runs[i].y_m))
            throw std::invalid_argument(std::string(which) + " run " + std::to_string(i + 1) +
                                        ": the end error is not finite");
        c.x_m += runs[i].x_m;
        c.y_m += runs[i].y_m;
    }
    c.x_m /= static_cast<double>(runs.size());
    c.y_m /= static_cast<double>(runs.size());
    return c;
}

std::string fmt(const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

}  // namespace

UmbmarkResult umbmark(double side_m, const std::vector<EndError>& cw, const std::vector<EndError>& ccw,
                      const fw::RobotParams& robot) {
    if (!(side_m > 0.0) || !std::isfinite(side_m))
        throw std::invalid_argument("--side: the square's side must be > 0 m");
    UmbmarkResult r;
    r.cg_cw = centre_of_gravity(cw, "--cw");
    r.cg_ccw = centre_of_gravity(ccw, "--ccw");
    const double S = side_m;
    // Borenstein and Feng: α and β from the centres of gravity, each from x and from y (averaged).
    const double alpha_x = (r.cg_cw.x_m + r.cg_ccw.x_m) / (-4.0 * S);
    const double alpha_y = (r.cg_cw.y_m - r.cg_ccw.y_m) / (-4.0 * S);
    const double beta_x = (r.cg_cw.x_m - r.cg_ccw.x_m) / (-4.0 * S);
    const double beta_y = (r.cg_cw.y_m + r.cg_ccw.y_m) / (-4.0 * S);
    r.alpha_rad = (alpha_x + alpha_y) / 2.0;
    r.beta_rad = (beta_x + beta_y) / 2.0;
    const double limit = 10.0 * kPi / 180.0;  // the small-angle model; beyond it the runs are not systematic errors
    if (std::fabs(r.alpha_rad) > limit || std::fabs(r.beta_rad) > limit)
        throw std::invalid_argument(
            "the end errors give alpha = " + fmt("%.2f", r.alpha_rad * 180.0 / kPi) +
            " deg, beta = " + fmt("%.2f", r.beta_rad * 180.0 / kPi) +
            " deg: beyond 10 deg the small-angle model does not hold (check --side, the units [m], "
            "the frame: x forward along the first side, y to the left)");
    // Type A: the real turn is 90° − α, so the real track is b · 90° / (90° − α).
    const double b0 = 2.0 * robot.half_track_m;
    r.E_b = (kPi / 2.0) / (kPi / 2.0 - r.alpha_rad);
    r.track_width_m = r.E_b * b0;
    // Type B: each side is an arc of radius R = (S/2) / sin(β/2); E_d = (R + b/2) / (R − b/2).
    const double sb = std::sin(r.beta_rad / 2.0), half_b = r.track_width_m / 2.0;
    if (!(S / 2.0 > half_b * std::fabs(sb)))
        throw std::invalid_argument(
            "the end errors give an arc of radius below half the track: not a systematic error");
    r.E_d = (S / 2.0 + half_b * sb) / (S / 2.0 - half_b * sb);
    // The radii: the ratio corrected by E_d, the mean kept.
    const double rr0 = robot.right_radius_m(), rl0 = robot.left_radius_m(), mean = (rr0 + rl0) / 2.0;
    const double q = r.E_d * rr0 / rl0;
    r.left_radius_m = 2.0 * mean / (q + 1.0);
    r.right_radius_m = q * r.left_radius_m;
    return r;
}

std::string format_umbmark(double side_m, std::size_t n_cw, std::size_t n_ccw, const UmbmarkResult& r,
                           const fw::RobotParams& robot) {
    std::string s;
    s += "# UMBmark (Borenstein and Feng 1996): square of side " + fmt("%g", side_m) + " m, " + std::to_string(n_cw) +
         " clockwise and " + std::to_string(n_ccw) + " counter-clockwise runs\n";
    s += "#   centre of gravity of the end errors: cw (" + fmt("%.4f", r.cg_cw.x_m) + ", " + fmt("%.4f", r.cg_cw.y_m) +
         ") m, ccw (" + fmt("%.4f", r.cg_ccw.x_m) + ", " + fmt("%.4f", r.cg_ccw.y_m) + ") m\n";
    s += "#   alpha " + fmt("%.4f", r.alpha_rad * 180.0 / kPi) + " deg (turn error), beta " +
         fmt("%.4f", r.beta_rad * 180.0 / kPi) + " deg (each side's curvature)\n";
    s += "#   E_b " + fmt("%.6f", r.E_b) + " (track " + fmt("%.6g", 2.0 * robot.half_track_m) + " m -> " +
         fmt("%.6g", r.track_width_m) + " m), E_d " + fmt("%.6f", r.E_d) + " (right/left radius " +
         fmt("%.6g", robot.right_radius_m()) + "/" + fmt("%.6g", robot.left_radius_m()) + " m -> " +
         fmt("%.6g", r.right_radius_m) + "/" + fmt("%.6g", r.left_radius_m) + " m, mean kept)\n";
    s += "# Replace the robot's wheel_radius_m (or wheel_radius_right_m / _left_m) and half_track_m (or\n";
    s += "# track_width_m) with these; then drive the square again (docs/deploy.md, \"Calibration\").\n";
    s += "robot:\n";
    s += "  wheel_radius_right_m: " + fmt("%.9g", r.right_radius_m) + "\n";
    s += "  wheel_radius_left_m: " + fmt("%.9g", r.left_radius_m) + "\n";
    s += "  track_width_m: " + fmt("%.9g", r.track_width_m) + "\n";
    return s;
}

std::vector<std::pair<double, double>> umbmark_square(double side_m, bool clockwise, double corner_radius_m,
                                                      double spacing_m) {
    if (!(side_m > 0.0)) throw std::invalid_argument("--side: the square's side must be > 0 m");
    if (!(corner_radius_m > 0.0) || !(corner_radius_m < side_m / 2.0))
        throw std::invalid_argument("--corner-radius: must be > 0 and below half the side");
    const double S = side_m, rc = corner_radius_m;
    std::vector<std::pair<double, double>> p;
    // Counter-clockwise in the robot's start frame; clockwise mirrors y. Four sides, three rounded
    // corners: the fourth turn would happen at the end point, where it moves nothing (as in the
    // paper's test, whose last turn on the spot does not change the end position).
    const double cx[3] = {S - rc, S - rc, rc}, cy[3] = {rc, S - rc, S - rc};  // the arcs' centres
    const double a0[3] = {-kPi / 2.0, 0.0, kPi / 2.0};                        // each arc's start angle
    const auto straight = [&](double x0, double y0, double x1, double y1, bool last) {
        const double len = std::hypot(x1 - x0, y1 - y0);
        const int n = std::max(1, static_cast<int>(std::ceil(len / spacing_m)));
        for (int i = 0; i < n + (last ? 1 : 0); ++i) p.emplace_back(x0 + (x1 - x0) * i / n, y0 + (y1 - y0) * i / n);
    };
    const auto arc = [&](int k) {
        const int n = std::max(2, static_cast<int>(std::ceil(rc * kPi / 2.0 / spacing_m)));
        for (int i = 0; i < n; ++i) {
            const double a = a0[k] + (kPi / 2.0) * i / n;
            p.emplace_back(cx[k] + rc * std::cos(a), cy[k] + rc * std::sin(a));
        }
    };
    straight(0.0, 0.0, S - rc, 0.0, false);
    arc(0);
    straight(S, rc, S, S - rc, false);
    arc(1);
    straight(S - rc, S, rc, S, false);
    arc(2);
    straight(0.0, S - rc, 0.0, 0.0, true);
    if (clockwise)
        for (auto& [x, y] : p) y = 0.0 - y;  // (0 - 0 = +0: no "-0.000000" in the file)
    return p;
}

int run_calibrate(const CalibrateOptions& o) {
    try {
        if (o.which == CalibrateOptions::Which::square) {
            std::string csv = "# UMBmark square, side " + fmt("%g", o.side_m) + " m, " +
                              (o.clockwise ? "clockwise" : "counter-clockwise") +
                              ", from (0, 0) heading +x (initial_pose 0, 0, 0); x,y [m]\n";
            for (const auto& [x, y] : umbmark_square(o.side_m, o.clockwise, o.corner_radius_m))
                csv += fmt("%.6f", x) + "," + fmt("%.6f", y) + "\n";
            if (o.out_file.empty()) {
                std::fputs(csv.c_str(), stdout);
            } else {
                std::ofstream f(o.out_file);
                if (!(f << csv)) throw std::invalid_argument("--out: cannot write '" + o.out_file + "'");
            }
            return 0;
        }
        const auto parse = [](const std::vector<std::string>& v, const char* opt) {
            std::vector<EndError> out;
            for (std::size_t i = 0; i < v.size(); ++i) {
                const std::string& s = v[i];
                const auto comma = s.find(',');
                EndError e;
                bool ok = comma != std::string::npos;
                if (ok) {
                    const char* b = s.data();
                    const auto [p1, e1] = std::from_chars(b, b + comma, e.x_m);
                    const auto [p2, e2] = std::from_chars(b + comma + 1, b + s.size(), e.y_m);
                    ok = comma > 0 && e1 == std::errc() && p1 == b + comma && e2 == std::errc() && p2 == b + s.size() &&
                         comma + 1 < s.size() && std::isfinite(e.x_m) && std::isfinite(e.y_m);
                }
                if (!ok)
                    throw std::invalid_argument(std::string(opt) + " run " + std::to_string(i + 1) + ": '" + s +
                                                "' is not an end error x,y in metres (e.g. 0.12,-0.03)");
                out.push_back(e);
            }
            return out;
        };
        const std::vector<EndError> cw = parse(o.cw, "--cw"), ccw = parse(o.ccw, "--ccw");
        const AppConfig cfg = load_app_config(o.config_file);
        const UmbmarkResult r = umbmark(o.side_m, cw, ccw, cfg.model);
        std::fputs(format_umbmark(o.side_m, cw.size(), ccw.size(), r, cfg.model).c_str(), stdout);
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "ddmr calibrate: %s\n", e.what());
        return 2;
    }
}

}  // namespace ddmr::host
