// UMBmark (host/calibrate.hpp, docs/deploy.md "Calibration"): the formulas against an exact
// kinematic square, the whole procedure on the simulated robot with a deliberately wrong true
// robot (odometry cannot see it: the end errors are the plant's TRUE end positions), the YAML keys
// of the measured robot, and the command's bad input.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ddmr/host/app_config.hpp"
#include "ddmr/host/calibrate.hpp"
#include "ddmr/host/runner.hpp"
#include "ddmr/settings/yaml_reader.hpp"
#include "run_shell.hpp"

using namespace ddmr;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;

// The exact arc of a differential drive whose wheels roll dR, dL [m] on track b.
void arc(double& x, double& y, double& th, double dR, double dL, double b) {
    const double ds = (dR + dL) / 2.0, dth = (dR - dL) / b;
    if (std::fabs(dth) < 1e-12) {
        x += ds * std::cos(th);
        y += ds * std::sin(th);
    } else {
        x += ds / dth * (std::sin(th + dth) - std::sin(th));
        y -= ds / dth * (std::cos(th + dth) - std::cos(th));
    }
    th += dth;
}

// The paper's test, exactly: the robot believes (configured radii r0, track b0) it drives four
// straight sides of S and turns 90° on the spot after each; the true robot (rR, rL, bT) turns its
// wheels by the same angles. Returns the true end error in the start frame.
host::EndError exact_square(bool cw, double S, double r0, double b0, double rR, double rL, double bT) {
    double x = 0, y = 0, th = 0;
    const double phi = S / r0;                         // wheel angle of a side [rad]
    const double psi = (kPi / 2.0) * (b0 / 2.0) / r0;  // wheel angle of a 90° turn on the spot
    const double s = cw ? -1.0 : 1.0;
    for (int i = 0; i < 4; ++i) {
        arc(x, y, th, rR * phi, rL * phi, bT);
        arc(x, y, th, s * rR * psi, -s * rL * psi, bT);
    }
    return {x, y};
}

fw::RobotParams paper() { return fw::RobotParams::paper(); }

}  // namespace

// The formulas and their signs, against the exact square of a robot with a 2.5 % wider track and
// wheels 1 % apart: the corrected values are the true ones to first order in α, β (α ≈ 2.2°,
// β ≈ 1.1°): what is left is the neglected second order, of relative size α + β ≈ 0.06 rad, so
// each correction must be right to 5 % of itself (0.0025 m of the 0.05 m track error, 5e-4 of the
// 0.01 radius ratio error; measured 0.001 m and 2.8e-4).
TEST(Umbmark, RecoversTheTrueTrackAndWheelRatioOfAnExactSquare) {
    const double S = 4.0, r0 = 0.25, b0 = 2.0, rR = 0.25125, rL = 0.24875, bT = 2.05;
    const host::EndError cw = exact_square(true, S, r0, b0, rR, rL, bT);
    const host::EndError ccw = exact_square(false, S, r0, b0, rR, rL, bT);
    const host::UmbmarkResult r = host::umbmark(S, {cw}, {ccw}, paper());
    EXPECT_GT(r.alpha_rad, 0.0);  // wider true track: the real turns are short
    EXPECT_GT(r.beta_rad, 0.0);   // larger right wheel: the sides curve left
    EXPECT_NEAR(r.track_width_m, bT, 0.0025) << "E_b " << r.E_b;
    EXPECT_NEAR(r.right_radius_m / r.left_radius_m, rR / rL, 5e-4) << "E_d " << r.E_d;
    std::printf("exact square: track %.5f m (true %.5f), ratio %.6f (true %.6f)\n", r.track_width_m, bT,
                r.right_radius_m / r.left_radius_m, rR / rL);
    EXPECT_NEAR((r.right_radius_m + r.left_radius_m) / 2.0, 0.25, 1e-12);  // the mean is kept
    // Correct robot: no error, no correction.
    const host::UmbmarkResult z = host::umbmark(S, {{0, 0}}, {{0, 0}}, paper());
    EXPECT_DOUBLE_EQ(z.E_b, 1.0);
    EXPECT_DOUBLE_EQ(z.E_d, 1.0);
    EXPECT_DOUBLE_EQ(z.track_width_m, 2.0);
}

// Only the track wrong: E_d stays 1; only the wheels: E_b stays 1 (to second order).
TEST(Umbmark, SeparatesTheTwoErrorTypes) {
    const double S = 4.0;
    const host::UmbmarkResult a = host::umbmark(S, {exact_square(true, S, 0.25, 2.0, 0.25, 0.25, 1.96)},
                                                {exact_square(false, S, 0.25, 2.0, 0.25, 0.25, 1.96)}, paper());
    EXPECT_LT(a.alpha_rad, 0.0);
    EXPECT_NEAR(a.E_d, 1.0, 1e-4);
    EXPECT_NEAR(a.track_width_m, 1.96, 0.002);
    const host::UmbmarkResult b = host::umbmark(S, {exact_square(true, S, 0.25, 2.0, 0.249, 0.251, 2.0)},
                                                {exact_square(false, S, 0.25, 2.0, 0.249, 0.251, 2.0)}, paper());
    EXPECT_LT(b.beta_rad, 0.0);
    EXPECT_NEAR(b.E_b, 1.0, 2e-4);
    EXPECT_NEAR(b.right_radius_m / b.left_radius_m, 0.249 / 0.251, 5e-4);
}

TEST(Umbmark, RefusesWhatIsNotAUmbmarkMeasurement) {
    const auto what = [](double S, std::vector<host::EndError> cw, std::vector<host::EndError> ccw) {
        try {
            host::umbmark(S, cw, ccw, paper());
        } catch (const std::invalid_argument& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    EXPECT_NE(what(0.0, {{0, 0}}, {{0, 0}}).find("--side"), std::string::npos);
    EXPECT_NE(what(4.0, {}, {{0, 0}}).find("--cw"), std::string::npos);
    EXPECT_NE(what(4.0, {{0, 0}}, {}).find("--ccw"), std::string::npos);
    EXPECT_NE(what(4.0, {{0, 0}}, {{NAN, 0}}).find("--ccw run 1"), std::string::npos);
    EXPECT_NE(what(4.0, {{4.0, 4.0}}, {{4.0, -4.0}}).find("small-angle"), std::string::npos);  // metres as cm?
}

TEST(Umbmark, TheSquarePathStartsAndEndsAtTheOriginHeadingAlongX) {
    for (bool cw : {true, false}) {
        const auto p = host::umbmark_square(4.0, cw);
        ASSERT_GT(p.size(), 40u);
        EXPECT_DOUBLE_EQ(p.front().first, 0.0);
        EXPECT_DOUBLE_EQ(p.front().second, 0.0);
        EXPECT_NEAR(p.back().first, 0.0, 1e-12);
        EXPECT_NEAR(p.back().second, 0.0, 1e-12);
        EXPECT_GT(p[1].first, 0.0);
        EXPECT_DOUBLE_EQ(p[1].second, 0.0);
        double ymax = 0, ymin = 0;
        for (const auto& [x, y] : p) ymax = std::max(ymax, y), ymin = std::min(ymin, y);
        EXPECT_NEAR(cw ? -ymin : ymax, 4.0, 1e-9);  // clockwise: the square lies to the right
    }
}

// The builder's keys: the measured robot as it is measured (full track, each wheel's radius),
// the paper's half track still read, both ways at once refused.
TEST(Umbmark, RobotKeysOfTheMeasuredRobot) {
    const auto parse = [](const std::string& y) { return host::parse_app_config(YAML::Load(y), "t.yaml"); };
    const host::AppConfig a =
        parse("robot: {wheel_radius_right_m: 0.251, wheel_radius_left_m: 0.249, track_width_m: 2.1}");
    EXPECT_DOUBLE_EQ(a.model.wheel_radius_m, 0.25);
    EXPECT_NEAR(a.model.right_radius_m(), 0.251, 1e-15);
    EXPECT_NEAR(a.model.left_radius_m(), 0.249, 1e-15);
    EXPECT_DOUBLE_EQ(a.model.half_track_m, 1.05);
    EXPECT_DOUBLE_EQ(a.plant.true_params.half_track_m, 1.05);  // the true robot is the model unless given
    EXPECT_NEAR(a.plant.true_params.right_radius_m(), 0.251, 1e-15);
    const host::AppConfig b = parse("robot: {track_width_m: 2.0}\nsim: {true_robot: {wheel_radius_m: 0.26}}");
    EXPECT_EQ(b.model.half_track_m, 1.0);
    EXPECT_EQ(b.plant.true_params.right_wheel_scale, 1.0);
    EXPECT_EQ(b.plant.true_params.wheel_radius_m, 0.26);
    // The paper's file: equal wheels (scale exactly 1: the paper's arithmetic), L = 1.
    const host::AppConfig p = host::load_app_config(DDMR_SOURCE_DIR "/config/paper.yaml");
    EXPECT_EQ(p.model.right_wheel_scale, 1.0);
    EXPECT_EQ(p.model.left_wheel_scale, 1.0);
    EXPECT_EQ(p.model.half_track_m, 1.0);
    const auto error_of = [&](const std::string& y) {
        try {
            parse(y);
        } catch (const settings::ConfigError& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    EXPECT_NE(error_of("robot: {half_track_m: 1, track_width_m: 2}").find("robot.track_width_m: give either"),
              std::string::npos);
    EXPECT_NE(error_of("robot: {wheel_radius_m: 0.25, wheel_radius_left_m: 0.25, wheel_radius_right_m: 0.25}")
                  .find("not both"),
              std::string::npos);
    EXPECT_NE(
        error_of("robot: {wheel_radius_right_m: 0.25}").find("robot.wheel_radius_right_m: needs wheel_radius_left_m"),
        std::string::npos);
    EXPECT_NE(error_of("sim: {true_robot: {track_width_m: 0}}").find("sim.true_robot.track_width_m"),
              std::string::npos);
}

// ---- the procedure on the simulated robot ----

namespace {

struct SquareRun {
    host::EndError err;    // true end position − the nominal end (the start)
    double odo_end_m = 0;  // where the firmware's odometry ended, from the start [m]
};

// One square on the simulated robot: the firmware configured with `model`, the plant `truth`.
SquareRun drive_square(bool cw, const fw::RobotParams& model, const fw::RobotParams& truth, const fs::path& dir) {
    host::AppConfig cfg = host::load_app_config(DDMR_SOURCE_DIR "/config/paper.yaml");
    cfg.model = model;
    cfg.plant.true_params = truth;
    const fs::path csv = dir / (cw ? "cw.csv" : "ccw.csv");
    {
        std::ofstream f(csv);
        for (const auto& [x, y] : host::umbmark_square(4.0, cw)) f << x << "," << y << "\n";
    }
    cfg.trajectory.type = host::TrajectoryType::waypoints;
    cfg.trajectory.waypoints_file = csv.string();
    cfg.trajectory.waypoints_peak_speed_m_s = 0.5;
    cfg.cycle.initial_pose = {0.0, 0.0, 0.0};
    cfg.plant.initial_pose = cfg.cycle.initial_pose;
    cfg.initial_pose_given[0] = cfg.initial_pose_given[1] = cfg.initial_pose_given[2] = true;
    cfg.duration_s = 120.0;  // the path ends first (its controlled stop ends the run)
    cfg.out_dir = (dir / (cw ? "out-cw" : "out-ccw")).string();
    cfg.cycle.telemetry_every = 10;
    const host::RunResult res = host::run(cfg);
    EXPECT_NE(res.state, fw::SupervisorState::fault);
    // The last telemetry row: the true pose (x_true, y_true) and the odometry's (x, y).
    std::ifstream in(res.telemetry_path);
    std::string header, line, last;
    std::getline(in, header);
    while (std::getline(in, line))
        if (!line.empty()) last = line;
    const auto split = [](const std::string& s) {
        std::vector<std::string> v;
        std::stringstream ss(s);
        for (std::string t; std::getline(ss, t, ',');) v.push_back(t);
        return v;
    };
    const std::vector<std::string> h = split(header), row = split(last);
    const auto col = [&](const std::string& name) {
        for (std::size_t i = 0; i < h.size(); ++i)
            if (h[i].rfind(name + "[", 0) == 0) return std::stod(row.at(i));
        ADD_FAILURE() << "no column " << name;
        return 0.0;
    };
    SquareRun r;
    r.err = {col("x_true"), col("y_true")};
    r.odo_end_m = std::hypot(col("x"), col("y"));
    return r;
}

}  // namespace

// The firmware is configured with the paper robot (r = 0.25 m both, track 2 m); the real robot's
// right wheel is 0.6 % larger than its left (mean kept) and its track 2.5 % wider. The runs end,
// by the odometry, at the start (its residual is printed); the true robot does not. UMBmark on
// one run each way (the simulation repeats itself: n = 1 is its centre of gravity) gives the
// corrected robot; the corrected values must be closer to the truth than 15 % of the error they
// corrected (the square is driven with rounded corners, 0.25 m, on a spline, not turned on the
// spot: the formulas' first-order geometry is an approximation of it), and the square driven
// again with them must end at least 5 times closer to the start.
TEST(UmbmarkOnTheSimulatedRobot, CorrectsAWrongTrackAndUnequalWheels) {
    const fs::path dir = fs::temp_directory_path() / ("ddmr-umbmark-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const fw::RobotParams model = paper();
    fw::RobotParams truth = paper();
    truth.right_wheel_scale = 1.003;
    truth.left_wheel_scale = 0.997;
    truth.half_track_m = 1.025;
    const SquareRun cw = drive_square(true, model, truth, dir), ccw = drive_square(false, model, truth, dir);
    const host::UmbmarkResult r = host::umbmark(4.0, {cw.err}, {ccw.err}, model);
    std::printf("before: cw end error (%.4f, %.4f) m, ccw (%.4f, %.4f) m; odometry ends %.4f, %.4f m from the start\n",
                cw.err.x_m, cw.err.y_m, ccw.err.x_m, ccw.err.y_m, cw.odo_end_m, ccw.odo_end_m);
    std::printf("%s", host::format_umbmark(4.0, 1, 1, r, model).c_str());
    const double true_ratio = truth.right_radius_m() / truth.left_radius_m();
    const double ratio = r.right_radius_m / r.left_radius_m;
    EXPECT_LT(std::fabs(r.track_width_m - 2.0 * truth.half_track_m), 0.15 * std::fabs(2.0 - 2.0 * truth.half_track_m));
    EXPECT_LT(std::fabs(ratio - true_ratio), 0.15 * std::fabs(1.0 - true_ratio));
    const double before = std::max(std::hypot(cw.err.x_m, cw.err.y_m), std::hypot(ccw.err.x_m, ccw.err.y_m));
    EXPECT_GT(before, 0.2);  // the error is there to be corrected

    // The printed keys, pasted as they are: the corrected robot.
    const fw::RobotParams corrected =
        host::parse_app_config(YAML::Load(host::format_umbmark(4.0, 1, 1, r, model)), "pasted.yaml").model;
    EXPECT_NEAR(corrected.right_radius_m(), r.right_radius_m, 1e-9);
    EXPECT_NEAR(corrected.left_radius_m(), r.left_radius_m, 1e-9);
    EXPECT_NEAR(2.0 * corrected.half_track_m, r.track_width_m, 1e-8);
    const SquareRun cw2 = drive_square(true, corrected, truth, dir), ccw2 = drive_square(false, corrected, truth, dir);
    const double after = std::max(std::hypot(cw2.err.x_m, cw2.err.y_m), std::hypot(ccw2.err.x_m, ccw2.err.y_m));
    std::printf("after: cw end error (%.4f, %.4f) m, ccw (%.4f, %.4f) m: worst %.4f m -> %.4f m (%.1fx)\n", cw2.err.x_m,
                cw2.err.y_m, ccw2.err.x_m, ccw2.err.y_m, before, after, before / after);
    EXPECT_LT(after, before / 5.0);
    fs::remove_all(dir);
}

// `ddmr calibrate`: the keys printed, and bad input exit 2 naming the argument.
TEST(CalibrateCommand, PrintsTheKeysAndRefusesBadInput) {
    const auto run = [](const std::string& a) {
        return ddmr::test::run_shell(std::string(DDMR_EXE) + " calibrate " + a);
    };
    const auto ok = run("umbmark --side 4 --cw -0.2,-0.2 -0.22,-0.18 --ccw 0.1,-0.1");
    EXPECT_EQ(ok.code, 0) << ok.out;
    EXPECT_NE(ok.out.find("robot:\n  wheel_radius_right_m: "), std::string::npos) << ok.out;
    EXPECT_NE(ok.out.find("track_width_m: "), std::string::npos);
    EXPECT_NE(ok.out.find("1 counter-clockwise"), std::string::npos);
    EXPECT_NE(ok.out.find("2 clockwise"), std::string::npos);
    struct Bad {
        const char* args;
        const char* names;
    };
    for (const Bad& b :
         {Bad{"umbmark --side 4 --ccw 0.1,0.1", "--cw"}, Bad{"umbmark --side 4 --cw 0.1,0.1", "--ccw"},
          Bad{"umbmark --side 0 --cw 0.1,0.1 --ccw 0,0", "--side"},
          Bad{"umbmark --side four --cw 0.1,0.1 --ccw 0,0", "--side"},
          Bad{"umbmark --side 4 --cw 0.1,abc --ccw 0,0", "--cw"}, Bad{"umbmark --side 4 --cw 0.1 --ccw 0,0", "--cw"},
          Bad{"umbmark --cw 0.1,0.1 --ccw 0,0", "--side"}, Bad{"umbmark --side 4 --cw 3,3 --ccw 3,-3", "small-angle"},
          Bad{"umbmark --side 4 --cw 0,0 --ccw 0,0 --config /nonexistent.yaml", "nonexistent"}, Bad{"", "umbmark"},
          Bad{"square --corner-radius 3 --side 4", "--corner-radius"}}) {
        const auto r = run(b.args);
        EXPECT_EQ(r.code, 2) << b.args << "\n" << r.out;
        EXPECT_NE(r.out.find(b.names), std::string::npos) << b.args << "\n" << r.out;
    }
    const auto sq = run("square --side 2 --ccw");
    EXPECT_EQ(sq.code, 0) << sq.out;
    EXPECT_NE(sq.out.find("\n0.000000,0.000000\n"), std::string::npos) << sq.out;
}
