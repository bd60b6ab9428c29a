// The reference's start, stop and limits in the configuration (`reference:`, `limits:`,
// `supervisor.stop_*`): defaults by backend, every key read and validated, and the load-time
// checks of plan_reference (limits with time and value, a waypoint path slowed to fit, the start
// offset that refuses to arm, naming both poses).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "ddmr/host/app_config.hpp"
#include "ddmr/host/runner.hpp"
#include "ddmr/settings/yaml_reader.hpp"

using namespace ddmr;

namespace {
host::AppConfig parse(const std::string& yaml) { return host::parse_app_config(YAML::Load(yaml), "test.yaml"); }
std::string error_of(const std::string& yaml) {
    try {
        parse(yaml);
    } catch (const settings::ConfigError& e) {
        return e.what();
    }
    return "";
}
std::string plan_error(const host::AppConfig& c) {
    try {
        (void)host::plan_reference(c);
    } catch (const settings::ConfigError& e) {
        return e.what();
    }
    return "";
}
}  // namespace

TEST(ReferenceConfig, TheSimulationKeepsThePaperStartAndStop) {
    const host::AppConfig c = host::load_app_config(DDMR_SOURCE_DIR "/config/paper.yaml");
    EXPECT_FALSE(c.reference.start_from_rest);
    EXPECT_FALSE(c.reference.relative_to_start);
    EXPECT_EQ(c.reference.max_start_offset_m, 0.0);
    EXPECT_EQ(c.reference.max_start_offset_rad, 0.0);
    EXPECT_FALSE(c.cycle.supervisor.stop_decelerates);
    EXPECT_EQ(c.motion.v_m_s, 0.0);
    const host::ReferencePlan p = host::plan_reference(c);
    EXPECT_FALSE(p.time_scaled);  // the trajectory as it is: the paper's figures unchanged
    EXPECT_TRUE(p.note.empty());
}

TEST(ReferenceConfig, ARealBackendStartsFromRestChecksTheOffsetAndDecelerates) {
    const host::AppConfig c = parse("backend: can");
    EXPECT_TRUE(c.reference.start_from_rest);
    EXPECT_DOUBLE_EQ(c.reference.max_start_offset_m, 0.1);
    EXPECT_DOUBLE_EQ(c.reference.max_start_offset_rad, 0.3);
    EXPECT_TRUE(c.cycle.supervisor.stop_decelerates);
    // The shipped emulator configurations state the sim's behaviour (the HIL table's scenario).
    for (const char* f : {"/config/odrive-vcan.yaml", "/config/cia402-vcan.yaml"}) {
        const host::AppConfig v = host::load_app_config(std::string(DDMR_SOURCE_DIR) + f);
        EXPECT_EQ(v.backend, "can") << f;
        EXPECT_FALSE(v.reference.start_from_rest) << f;
        EXPECT_FALSE(v.cycle.supervisor.stop_decelerates) << f;
        EXPECT_EQ(v.reference.max_start_offset_m, 0.0) << f;
    }
}

TEST(ReferenceConfig, EveryKeyIsRead) {
    const host::AppConfig c = parse(
        "limits: {v_m_s: 1.5, omega_rad_s: 2.5, accel_m_s2: 0.7, alpha_rad_s2: 1.7, jerk_m_s3: 3, angular_jerk_rad_s3: "
        "4}\n"
        "reference:\n"
        "  start_from_rest: true\n"
        "  relative_to_start: true\n"
        "  max_start_offset_m: 0.05\n"
        "  max_start_offset_rad: 0.2\n"
        "  start: {accel_m_s2: 0.3, jerk_m_s3: 0.6, alpha_rad_s2: 0.9, angular_jerk_rad_s3: 1.2}\n"
        "  stop: {decel_m_s2: 0.4, jerk_m_s3: 0.8, alpha_rad_s2: 1.1, angular_jerk_rad_s3: 1.3}\n"
        "supervisor: {stop_mode: decelerate, stop_hold_s: 1.5, stop_timeout_s: 12}\n");
    EXPECT_EQ(c.motion.v_m_s, 1.5);
    EXPECT_EQ(c.motion.omega_rad_s, 2.5);
    EXPECT_EQ(c.motion.accel_m_s2, 0.7);
    EXPECT_EQ(c.motion.alpha_rad_s2, 1.7);
    EXPECT_EQ(c.motion.jerk_m_s3, 3.0);
    EXPECT_EQ(c.motion.angular_jerk_rad_s3, 4.0);
    EXPECT_TRUE(c.reference.start_from_rest);
    EXPECT_TRUE(c.reference.relative_to_start);
    EXPECT_EQ(c.reference.max_start_offset_m, 0.05);
    EXPECT_EQ(c.reference.max_start_offset_rad, 0.2);
    EXPECT_EQ(c.reference.start.accel_m_s2, 0.3);
    EXPECT_EQ(c.reference.start.jerk_m_s3, 0.6);
    EXPECT_EQ(c.reference.start.alpha_rad_s2, 0.9);
    EXPECT_EQ(c.reference.start.angular_jerk_rad_s3, 1.2);
    EXPECT_EQ(c.reference.stop.accel_m_s2, 0.4);
    EXPECT_EQ(c.reference.stop.jerk_m_s3, 0.8);
    EXPECT_EQ(c.reference.stop.alpha_rad_s2, 1.1);
    EXPECT_EQ(c.reference.stop.angular_jerk_rad_s3, 1.3);
    EXPECT_TRUE(c.cycle.supervisor.stop_decelerates);
    EXPECT_EQ(c.cycle.supervisor.stop_hold_s, 1.5);
    EXPECT_EQ(c.cycle.supervisor.stop_timeout_s, 12.0);
    EXPECT_FALSE(parse("backend: can\nsupervisor: {stop_mode: torque_ramp}").cycle.supervisor.stop_decelerates);
    EXPECT_FALSE(parse("backend: can\nreference: {start_from_rest: false}").reference.start_from_rest);
}

struct BadKey {
    const char* yaml;
    const char* expect;
};
class ReferenceConfigRejects : public ::testing::TestWithParam<BadKey> {};
TEST_P(ReferenceConfigRejects, NamingTheKeyAndWhatIsAllowed) {
    const std::string m = error_of(GetParam().yaml);
    ASSERT_FALSE(m.empty()) << "accepted: " << GetParam().yaml;
    EXPECT_NE(m.find(GetParam().expect), std::string::npos) << m;
    EXPECT_NE(m.find("test.yaml"), std::string::npos) << m;
}
INSTANTIATE_TEST_SUITE_P(
    Table, ReferenceConfigRejects,
    ::testing::Values(
        BadKey{"limits: {v_m_s: -1}", "limits.v_m_s = -1: must be >= 0"},
        BadKey{"limits: {omega_rad_s: fast}", "limits.omega_rad_s = 'fast': not a number"},
        BadKey{"limits: {accel_m_s2: -0.1}", "limits.accel_m_s2 = -0.1"},
        BadKey{"limits: {alpha_rad_s2: -2}", "limits.alpha_rad_s2 = -2"},
        BadKey{"limits: {jerk_m_s3: -1}", "limits.jerk_m_s3 = -1"},
        BadKey{"limits: {angular_jerk_rad_s3: -1}", "limits.angular_jerk_rad_s3 = -1"},
        BadKey{"limits: {speed: 1}", "limits.speed: unknown key"},
        BadKey{"reference: {start_from_rest: maybe}", "reference.start_from_rest = 'maybe'"},
        BadKey{"reference: {relative_to_start: 2}", "reference.relative_to_start"},
        BadKey{"reference: {max_start_offset_m: -0.1}", "reference.max_start_offset_m = -0.1"},
        BadKey{"reference: {max_start_offset_rad: 5}", "reference.max_start_offset_rad = 5: must be in [0, 4]"},
        BadKey{"reference: {start: {accel_m_s2: 0}}", "reference.start.accel_m_s2 = 0: must be in [0.001, 1000]"},
        BadKey{"reference: {start: {jerk_m_s3: -1}}", "reference.start.jerk_m_s3 = -1"},
        BadKey{"reference: {start: {alpha_rad_s2: 0}}", "reference.start.alpha_rad_s2 = 0"},
        BadKey{"reference: {start: {angular_jerk_rad_s3: 1e9}}", "reference.start.angular_jerk_rad_s3"},
        BadKey{"reference: {start: {decel_m_s2: 1}}", "reference.start.decel_m_s2: unknown key"},
        BadKey{"reference: {stop: {decel_m_s2: 0}}", "reference.stop.decel_m_s2 = 0"},
        BadKey{"reference: {stop: {accel_m_s2: 1}}", "reference.stop.accel_m_s2: unknown key"},
        BadKey{"reference: {stop: {jerk_m_s3: 0}}", "reference.stop.jerk_m_s3 = 0"},
        BadKey{"reference: {stop: 3}", "reference.stop: must be a mapping"},
        BadKey{"reference: {hold_s: 1}", "reference.hold_s: unknown key"},
        BadKey{"supervisor: {stop_mode: coast}",
               "supervisor.stop_mode = 'coast': must be one of decelerate, torque_ramp"},
        BadKey{"supervisor: {stop_hold_s: -1}", "supervisor.stop_hold_s = -1: must be in [0, 60]"},
        BadKey{"supervisor: {stop_timeout_s: 0}", "supervisor.stop_timeout_s = 0: must be in [0.1, 3600]"}),
    [](const ::testing::TestParamInfo<BadKey>& i) { return "case" + std::to_string(i.index); });

TEST(ReferencePlan, ATrajectoryBeyondALimitIsRefusedWithTheTimeAndTheValue) {
    host::AppConfig c = parse("trajectory: {type: circle, circle: {speed_m_s: 1.5}}\nlimits: {v_m_s: 1.0}");
    EXPECT_NE(
        plan_error(c).find("test.yaml: trajectory (circle): |v_r| = 1.5 m/s at t = 0.000 s exceeds limits.v_m_s = 1"),
        std::string::npos)
        << plan_error(c);
    c = parse("trajectory: {type: eight, eight: {size_m: 5, period_s: 10}}\nlimits: {alpha_rad_s2: 0.5}");
    const std::string m = plan_error(c);
    EXPECT_NE(m.find("|domega_r/dt| = "), std::string::npos) << m;
    EXPECT_NE(m.find("exceeds limits.alpha_rad_s2 = 0.5"), std::string::npos) << m;
    const fw::EightTrajectory e(0, 0, 5, 10);
    const fw::TrajectoryPeaks pk = fw::sample_peaks(e, 40.0, 1e-3);
    char expect[64];
    std::snprintf(expect, sizeof expect, "at t = %.3f s", pk.t_dw);
    EXPECT_NE(m.find(expect), std::string::npos) << m << " (expected " << expect << ")";
    // Within the limits: accepted.
    EXPECT_EQ(plan_error(parse("limits: {v_m_s: 1.0, omega_rad_s: 0.2, accel_m_s2: 0.1}")), "");
}

TEST(ReferencePlan, AWaypointPathIsSlowedToFit) {
    const std::filesystem::path csv = std::filesystem::path(::testing::TempDir()) / "ddmr_fit.csv";
    std::ofstream(csv) << "0,0\n2,0\n4,1\n6,0\n";
    host::AppConfig c = parse("trajectory: {type: waypoints, waypoints: {file: " + csv.string() +
                              ", peak_speed_m_s: 2.0}}\nlimits: {v_m_s: 0.8, accel_m_s2: 0.5}");
    const host::ReferencePlan p = host::plan_reference(c);
    EXPECT_LE(p.peaks.v, 0.8);
    EXPECT_LE(p.peaks.dv, 0.5);
    EXPECT_GT(p.peaks.v, 0.5);  // slowed, not stopped
    EXPECT_NE(p.note.find("waypoints slowed to fit the limits"), std::string::npos) << p.note;
    EXPECT_NE(p.note.find("(configured 2)"), std::string::npos) << p.note;
}

TEST(ReferencePlan, TheStartOffsetRefusesToArmNamingBothPoses) {
    // A real robot at the origin; the paper circle starts 5 m away. (initial_pose left out would
    // put it on the reference's start: the default with the arming check on.)
    host::AppConfig c = parse("backend: can\nloop: {realtime: true}\ninitial_pose: {x_m: 0, y_m: 0, theta_rad: 0}");
    const std::string m = plan_error(c);
    EXPECT_NE(m.find("test.yaml: refusing to arm: the robot stands at (x 0.000 m, y 0.000 m, theta 0.000 rad) "
                     "(initial_pose), the reference starts at (x 5.000 m, y 0.000 m, theta 1.571 rad): 5.000 m and "
                     "1.571 rad apart, beyond reference.max_start_offset_m = 0.1 / max_start_offset_rad = 0.3"),
              std::string::npos)
        << m;
    // Relative to the start: a line straight ahead begins where the robot stands.
    c = parse(
        "backend: can\ninitial_pose: {x_m: 3, y_m: 4, theta_rad: 2}\ntrajectory: {type: line}\n"
        "reference: {relative_to_start: true}");
    const host::ReferencePlan p = host::plan_reference(c);
    EXPECT_TRUE(p.time_scaled);
    EXPECT_NE(p.note.find("starts from rest (2.500 s ramp)"), std::string::npos) << p.note;
    EXPECT_NE(p.note.find("relative to the start pose"), std::string::npos) << p.note;
    // The heading bound alone.
    c = parse("backend: can\ninitial_pose: {theta_rad: 0.5}\ntrajectory: {type: line}");
    EXPECT_NE(plan_error(c).find("0.000 m and 0.500 rad apart"), std::string::npos) << plan_error(c);
}

TEST(ReferencePlan, TheRampBoundsKeepTheTrajectoryWithinItsLimits) {
    // 0.5 m/s line: the start ramp's s̈ bound is accel / v, the stop's decel / v, capped by what the
    // limit leaves (the line's own acceleration is 0).
    host::AppConfig c = parse(
        "backend: can\ntrajectory: {type: line, line: {speed_m_s: 0.5}}\n"
        "limits: {accel_m_s2: 0.2, jerk_m_s3: 0.4}\n"
        "reference: {stop: {decel_m_s2: 0.1, jerk_m_s3: 1.0}}");
    const host::ReferencePlan p = host::plan_reference(c);
    EXPECT_DOUBLE_EQ(p.scaling.start_sdd_max, 0.2 / 0.5);   // min(0.5, 0.2) / 0.5
    EXPECT_DOUBLE_EQ(p.scaling.start_sddd_max, 0.4 / 0.5);  // min(1.0, 0.4) / 0.5
    EXPECT_DOUBLE_EQ(p.scaling.stop_sdd_max, 0.1 / 0.5);
    EXPECT_DOUBLE_EQ(p.scaling.stop_sddd_max, 0.4 / 0.5);
    // A trajectory that uses the whole of a limit itself leaves nothing for the ramps: refused.
    const fw::TrajectoryPeaks pk = fw::sample_peaks(fw::EightTrajectory(0, 0, 5, 40), 40.0, 1e-3);
    char yaml[512];
    std::snprintf(yaml, sizeof yaml,
                  "backend: can\ninitial_pose: {theta_rad: 0.7853981633974483}\n"
                  "trajectory: {type: eight, eight: {size_m: 5, period_s: 40}}\nlimits: {alpha_rad_s2: %.17g}",
                  pk.dw);
    const std::string m = plan_error(parse(yaml));
    EXPECT_NE(m.find("leaves nothing of limits.accel_m_s2 / alpha_rad_s2 for the start ramp"), std::string::npos) << m;
}

TEST(ReferencePlan, AStopLongerThanTheSupervisorsTimeoutIsRefused) {
    // 1 m/s line, decel 0.05 m/s², jerk 1 m/s³: 1/A + A/J = 20.05 s (A = 0.05/s, J = 1/s²), plus
    // the start's unwind 0.5 s, against a 10 s timeout.
    const host::AppConfig c = parse(
        "backend: can\ntrajectory: {type: line}\n"
        "reference: {stop: {decel_m_s2: 0.05}}\nsupervisor: {stop_timeout_s: 10}");
    EXPECT_NE(plan_error(c).find("test.yaml: the decelerating stop takes up to 20.550 s, not less than "
                                 "supervisor.stop_timeout_s = 10"),
              std::string::npos)
        << plan_error(c);
    EXPECT_EQ(plan_error(parse("backend: can\ntrajectory: {type: line}\nreference: {stop: {decel_m_s2: 0.05}}")), "");
}

TEST(ReferencePlan, TheTimeScaledReferenceItselfIsCheckedAgainstTheJerkLimit) {
    // A line (constant speed): the ramp's jerk is v·s⃛ exactly, within the limit it was made from.
    EXPECT_EQ(plan_error(parse("backend: can\ntrajectory: {type: line}\nlimits: {jerk_m_s3: 1.0, accel_m_s2: 0.6}")),
              "");
    // The eight's own speed changes add cross terms (3 v' ṡ s̈ ...) to the ramp's jerk: a jerk limit
    // equal to the ramp's own is exceeded somewhere, named with the phase, time and value.
    const std::string m =
        plan_error(parse("backend: can\ninitial_pose: {theta_rad: 0.7853981633974483}\n"
                         "trajectory: {type: eight, eight: {size_m: 3, period_s: 8}}\nlimits: {jerk_m_s3: 1.0}"));
    EXPECT_NE(m.find("|jerk| = "), std::string::npos) << m;
    EXPECT_NE(m.find("exceeds limits.jerk_m_s3 = 1"), std::string::npos) << m;
    EXPECT_NE(m.find(" at t = "), std::string::npos) << m;
}

// Issue 13 point 10: the can0 examples are complete first-motion configurations as they are —
// real-time loop, from rest where the robot stands, a short slow straight line with a
// decelerating stop, a low torque limit within the drives' own, motion limits — and they pass
// every start-up check (the drives' torque limit, the bus budget, the reference's limits, the
// start offset) without a robot file around them.
TEST(ReferenceConfig, TheCan0ExamplesAreSafeFirstMotionConfigurations) {
    for (const char* name : {"odrive-can0.yaml", "cia402-zlac-can0.yaml"}) {
        SCOPED_TRACE(name);
        const host::AppConfig c = host::load_app_config(std::string(DDMR_SOURCE_DIR "/config/") + name);
        EXPECT_EQ(c.backend, "can");
        EXPECT_TRUE(c.realtime);
        EXPECT_TRUE(c.reference.start_from_rest);
        EXPECT_TRUE(c.reference.relative_to_start);
        EXPECT_GT(c.reference.max_start_offset_m, 0.0);
        EXPECT_LE(c.reference.max_start_offset_m, 0.1);
        EXPECT_EQ(c.trajectory.type, host::TrajectoryType::line);
        EXPECT_GT(c.trajectory.line_speed_m_s, 0.0);
        EXPECT_LE(c.trajectory.line_speed_m_s, 0.2);                 // slow
        EXPECT_LE(c.trajectory.line_speed_m_s * c.duration_s, 1.5);  // short [m]
        EXPECT_LE(c.cycle.torque_limit_nm, 5.0);                     // low [Nm]
        EXPECT_TRUE(c.cycle.supervisor.stop_decelerates);
        EXPECT_GT(c.motion.v_m_s, 0.0);
        EXPECT_GT(c.motion.accel_m_s2, 0.0);
        EXPECT_GT(c.motion.jerk_m_s3, 0.0);
        EXPECT_GT(c.cycle.supervisor.max_wheel_speed_rad_s, 0.0);
        EXPECT_EQ(plan_error(c), "");  // motion limits, start offset: arms
    }
}
