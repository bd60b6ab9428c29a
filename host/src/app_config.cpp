#include "ddmr/host/app_config.hpp"

#include <arpa/inet.h>

#include <cmath>
#include <ctime>
#include <filesystem>
#include <sstream>
#include <utility>

#include "ddmr/dds/network.hpp"
#include "ddmr/dds/security.hpp"
#include "ddmr/host/paths.hpp"
#include "ddmr/host/runner.hpp"
#include "ddmr/settings/config_keys.hpp"
#include "ddmr/settings/yaml_reader.hpp"

namespace ddmr::host {

using namespace ddmr::settings;

namespace {

// Robot parameters: the six primary values of Table 1; m, I_w, I derived (docs/paper-notes.md N2)
// unless given explicitly.
fw::RobotParams parse_robot(YamlMap& m, const fw::RobotParams& def) {
    fw::RobotParams p = def;
    p.m_c_kg = m.number("m_c_kg", def.m_c_kg);
    p.m_a_kg = m.number("m_a_kg", def.m_a_kg);
    p.m_w_kg = m.number("m_w_kg", def.m_w_kg);
    // The wheels: one radius for both (wheel_radius_m), or each its own (a calibration result,
    // docs/deploy.md): R their mean, each wheel R times its scale. Not both ways.
    const bool one_r = m.has("wheel_radius_m"), right = m.has("wheel_radius_right_m"),
               left = m.has("wheel_radius_left_m");
    if (one_r && (right || left))
        m.fail(right ? "wheel_radius_right_m" : "wheel_radius_left_m",
               ": give either wheel_radius_m (both wheels) or wheel_radius_right_m and wheel_radius_left_m, not both");
    if (right != left)
        m.fail(right ? "wheel_radius_right_m" : "wheel_radius_left_m",
               std::string(": needs ") + (right ? "wheel_radius_left_m" : "wheel_radius_right_m") +
                   " too (each wheel its own radius)");
    const double rr = m.number("wheel_radius_right_m", def.right_radius_m());  // every key read (the key table's test)
    const double rl = m.number("wheel_radius_left_m", def.left_radius_m());
    const double track = m.number("track_width_m", 2.0 * def.half_track_m);
    if (right) {
        p.wheel_radius_m = (rr + rl) / 2.0;
        p.right_wheel_scale = rr / p.wheel_radius_m;
        p.left_wheel_scale = rl / p.wheel_radius_m;
    } else {
        p.wheel_radius_m = m.number("wheel_radius_m", def.wheel_radius_m);
        if (one_r) p.right_wheel_scale = p.left_wheel_scale = 1.0;  // one radius given: both wheels have it
    }
    // The track: L = half of it (N1, the paper's), or the full width as ROS writes it. Not both.
    if (m.has("half_track_m") && m.has("track_width_m"))
        m.fail("track_width_m",
               ": give either track_width_m (the full width) or half_track_m (L, half of it), not both");
    if (m.has("track_width_m")) p.half_track_m = track / 2.0;
    else p.half_track_m = m.number("half_track_m", def.half_track_m);
    p.d_m = m.number("d_m", def.d_m);
    p.derive();
    p.mass_kg = m.number("mass_kg", p.mass_kg);
    p.wheel_inertia_kgm2 = m.number("wheel_inertia_kgm2", p.wheel_inertia_kgm2);
    p.body_inertia_kgm2 = m.number("body_inertia_kgm2", p.body_inertia_kgm2);
    if (p.m_c_kg > p.mass_kg)
        m.fail("m_c_kg",
               " = " + std::to_string(p.m_c_kg) + ": must not exceed mass_kg (" + std::to_string(p.mass_kg) + ")");
    m.finish();
    return p;
}

// A ROS 2 name (topic, namespace): letters, digits, '_' and '/' between tokens; a token does not
// start with a digit; no leading, trailing or double '/'. "" = the reason it is not.
std::string ros_name_problem(const std::string& n) {
    if (n.empty()) return "must not be empty";
    if (n.front() == '/' || n.back() == '/')
        return "must not start or end with '/' (names are relative to dds.namespace)";
    if (n.find("//") != std::string::npos) return "must not contain '//'";
    for (std::size_t i = 0; i < n.size(); ++i) {
        const char ch = n[i];
        const bool ok =
            (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '_' || ch == '/';
        if (!ok) return std::string("has '") + ch + "': only letters, digits, '_' and '/' are allowed";
        if (ch >= '0' && ch <= '9' && (i == 0 || n[i - 1] == '/')) return "a name token must not start with a digit";
    }
    return {};
}

}  // namespace

AppConfig parse_app_config(const YAML::Node& root, const std::string& file) {
    const KeyTable keys = app_key_table();
    return parse_app_config(root, file, keys);
}

// Ranges and choices are the key table's (app_keys.cpp); the defaults are the structs' and are
// checked against the table's as they are taken.
AppConfig parse_app_config(const YAML::Node& root, const std::string& file, const KeyTable& keys) {
    AppConfig c;
    c.source = file;
    YamlMap top(root, file, "");
    top.use_keys(&keys);

    {
        YamlMap loop = top.map("loop");
        c.rate_hz = loop.number("rate_hz", c.rate_hz);
        c.duration_s = loop.number("duration_s", c.duration_s);
        c.realtime = loop.boolean("realtime", c.realtime);
        loop.finish();
    }
    c.backend = top.choice("backend", c.backend);
    const bool real_backend = c.backend != "sim";  // the defaults of reference: and supervisor.stop_mode
    keys.can_backend = real_backend;
    {
        YamlMap out = top.map("output");
        c.out_dir = out.string("dir", c.out_dir);
        if (c.out_dir.empty()) out.fail("dir", ": must not be empty");
        c.telemetry = out.boolean("telemetry", c.telemetry);
        c.cycle.telemetry_every = static_cast<std::uint32_t>(out.integer("telemetry_every", 1));
        out.finish();
    }
    {
        YamlMap robot = top.map("robot");
        c.model = parse_robot(robot, fw::RobotParams::paper());
    }
    {
        YamlMap p = top.map("initial_pose");
        c.cycle.initial_pose.x_m = p.number("x_m", 0.0);
        c.cycle.initial_pose.y_m = p.number("y_m", 0.0);
        c.cycle.initial_pose.theta_rad = p.number("theta_rad", 0.0);
        c.initial_pose_given[0] = p.has("x_m");  // the others: the trajectory's start (resolve_initial_pose)
        c.initial_pose_given[1] = p.has("y_m");
        c.initial_pose_given[2] = p.has("theta_rad");
        p.finish();
    }
    {
        YamlMap t = top.map("trajectory");
        TrajectoryConfig& tc = c.trajectory;
        value_in(kTrajectoryTypeNames, t.choice("type", to_string(tc.type)), tc.type);
        YamlMap ci = t.map("circle");
        tc.circle_cx_m = ci.number("center_x_m", tc.circle_cx_m);
        tc.circle_cy_m = ci.number("center_y_m", tc.circle_cy_m);
        tc.circle_radius_m = ci.number("radius_m", tc.circle_radius_m);
        tc.circle_speed_m_s = ci.number("speed_m_s", tc.circle_speed_m_s);
        tc.circle_phase_rad = ci.number("phase_rad", tc.circle_phase_rad);
        ci.finish();
        YamlMap e = t.map("eight");
        tc.eight_cx_m = e.number("center_x_m", tc.eight_cx_m);
        tc.eight_cy_m = e.number("center_y_m", tc.eight_cy_m);
        tc.eight_size_m = e.number("size_m", tc.eight_size_m);
        tc.eight_period_s = e.number("period_s", tc.eight_period_s);
        e.finish();
        YamlMap l = t.map("line");
        tc.line_x0_m = l.number("start_x_m", tc.line_x0_m);
        tc.line_y0_m = l.number("start_y_m", tc.line_y0_m);
        tc.line_heading_rad = l.number("heading_rad", tc.line_heading_rad);
        tc.line_speed_m_s = l.number("speed_m_s", tc.line_speed_m_s);
        l.finish();
        YamlMap w = t.map("waypoints");
        tc.waypoints_file = w.string("file", tc.waypoints_file);
        tc.waypoints_peak_speed_m_s = w.number("peak_speed_m_s", tc.waypoints_peak_speed_m_s);
        w.finish();
        if (tc.type == TrajectoryType::waypoints && tc.waypoints_file.empty())
            t.fail("waypoints.file", ": missing (type is waypoints)");
        t.finish();
    }
    {
        YamlMap k = top.map("kinematic");
        parse_kinematic_law(k.choice("law", to_string(c.kinematic_law)), c.kinematic_law);
        fw::KinematicGains& g = c.kinematic;
        g.K_v = k.number("K_v", g.K_v);
        g.K_w = k.number("K_w", g.K_w);
        g.K_x = k.number("K_x", g.K_x);
        g.K_y = k.number("K_y", g.K_y);
        g.K_theta = k.number("K_theta", g.K_theta);
        g.pursuit_min_distance_m = k.number("pursuit_min_distance_m", g.pursuit_min_distance_m);
        k.finish();
    }
    {
        YamlMap d = top.map("dynamic");
        parse_dynamic_law(d.choice("controller", to_string(c.dynamic_law)), c.dynamic_law);
        fw::DynamicGains& g = c.dynamic;
        g.k = d.number("k", g.k);
        g.mu = d.number("mu", g.mu);
        g.lsm_lambda = d.number("lsm_lambda", g.lsm_lambda);
        g.tsm_lambda = d.number("tsm_lambda", g.tsm_lambda);
        g.tsm_power = d.number("tsm_power", g.tsm_power);
        g.tsm_e_floor = d.number("tsm_e_floor", g.tsm_e_floor);
        g.gamma1 = d.number("gamma1", g.gamma1);
        g.alpha = d.number("alpha", g.alpha);
        g.kappa1 = d.number("kappa1", g.kappa1);
        g.kappa2 = d.number("kappa2", g.kappa2);
        g.kappa1_deadband = d.number("kappa1_deadband", g.kappa1_deadband);
        g.pi_kp = d.number("pi_kp", g.pi_kp);
        g.pi_ki = d.number("pi_ki", g.pi_ki);
        c.cycle.estimator.accel_filter_hz = d.number("accel_filter_hz", c.cycle.estimator.accel_filter_hz);
        g.un_limit_nm = d.number("un_limit_nm", g.un_limit_nm);
        d.finish();
    }
    {
        // State and reference at the cycle's actual time (fw::CycleConfig, cycle.hpp).
        YamlMap e = top.map("estimator");
        c.cycle.latency_compensation = e.boolean("latency_compensation", c.cycle.latency_compensation);
        // q̇, q̈ of the inner loop (estimator.hpp).
        value_in(kInnerEstimatorNames, e.choice("inner", to_string(c.cycle.inner_estimator)), c.cycle.inner_estimator);
        fw::EstimatorGains& eg = c.cycle.estimator;  // the observers' gains (estimator.hpp, docs/estimation.md)
        eg.eso_bandwidth_v_rad_s = e.number("eso_bandwidth_v_rad_s", eg.eso_bandwidth_v_rad_s);
        eg.eso_bandwidth_w_rad_s = e.number("eso_bandwidth_w_rad_s", eg.eso_bandwidth_w_rad_s);
        eg.levant_l_v_m_s3 = e.number("levant_l_v_m_s3", eg.levant_l_v_m_s3);
        eg.levant_l_w_rad_s3 = e.number("levant_l_w_rad_s3", eg.levant_l_w_rad_s3);
        e.finish();
    }
    {
        // How the reference starts and stops (time_scaling.hpp); defaults by backend (app_config.hpp).
        YamlMap r = top.map("reference");
        ReferenceConfig& rc = c.reference;
        rc.start_from_rest = r.boolean("start_from_rest", real_backend);
        rc.relative_to_start = r.boolean("relative_to_start", rc.relative_to_start);
        rc.max_start_offset_m = r.number("max_start_offset_m", real_backend ? 0.1 : 0.0);
        rc.max_start_offset_rad = r.number("max_start_offset_rad", real_backend ? 0.3 : 0.0);
        const auto ramp = [&](const char* key, RampConfig& rp, const char* accel_key) {
            YamlMap m = r.map(key);
            rp.accel_m_s2 = m.number(accel_key, rp.accel_m_s2);
            rp.jerk_m_s3 = m.number("jerk_m_s3", rp.jerk_m_s3);
            rp.alpha_rad_s2 = m.number("alpha_rad_s2", rp.alpha_rad_s2);
            rp.angular_jerk_rad_s3 = m.number("angular_jerk_rad_s3", rp.angular_jerk_rad_s3);
            m.finish();
        };
        ramp("start", rc.start, "accel_m_s2");
        ramp("stop", rc.stop, "decel_m_s2");
        r.finish();
    }
    {
        YamlMap l = top.map("limits");
        c.cycle.torque_limit_nm = l.number("torque_nm", c.cycle.torque_limit_nm);
        c.cycle.slew_limit_nm_s = l.number("slew_nm_s", c.cycle.slew_limit_nm_s);
        MotionLimits& ml = c.motion;
        ml.v_m_s = l.number("v_m_s", ml.v_m_s);
        ml.omega_rad_s = l.number("omega_rad_s", ml.omega_rad_s);
        ml.accel_m_s2 = l.number("accel_m_s2", ml.accel_m_s2);
        ml.alpha_rad_s2 = l.number("alpha_rad_s2", ml.alpha_rad_s2);
        ml.jerk_m_s3 = l.number("jerk_m_s3", ml.jerk_m_s3);
        ml.angular_jerk_rad_s3 = l.number("angular_jerk_rad_s3", ml.angular_jerk_rad_s3);
        l.finish();
    }
    {
        // The live reference (docs/live.md); its bounds are limits: (checked below).
        YamlMap l = top.map("live");
        LiveAppConfig& lc = c.live;
        lc.enabled = l.boolean("enabled", lc.enabled);
        lc.command_timeout_s = l.number("command_timeout_s", lc.command_timeout_s);
        lc.path_speed_m_s = l.number("path_speed_m_s", lc.path_speed_m_s);
        lc.path_join_max_m = l.number("path_join_max_m", lc.path_join_max_m);
        lc.path_max_slowdown = l.number("path_max_slowdown", lc.path_max_slowdown);
        lc.start_disarmed = l.boolean("start_disarmed", lc.start_disarmed);
        l.finish();
    }
    {
        YamlMap s = top.map("supervisor");
        fw::SupervisorConfig& sc = c.cycle.supervisor;
        sc.feedback_timeout_cycles = static_cast<int>(s.integer("feedback_timeout_cycles", sc.feedback_timeout_cycles));
        sc.trip_on_error_passive = s.boolean("trip_on_error_passive", sc.trip_on_error_passive);
        sc.saturation_time_s = s.number("saturation_time_s", sc.saturation_time_s);
        sc.max_wheel_speed_rad_s = s.number("max_wheel_speed_rad_s", sc.max_wheel_speed_rad_s);
        sc.max_tracking_error_m = s.number("max_tracking_error_m", sc.max_tracking_error_m);
        sc.stop_ramp_s = s.number("stop_ramp_s", sc.stop_ramp_s);
        // A real robot stops along its path by default; the simulation keeps the paper's torque ramp.
        const std::string mode = s.choice("stop_mode", real_backend ? "decelerate" : "torque_ramp");
        sc.stop_decelerates = mode == "decelerate";
        sc.stop_hold_s = s.number("stop_hold_s", sc.stop_hold_s);
        sc.stop_timeout_s = s.number("stop_timeout_s", sc.stop_timeout_s);
        c.cycle.stop_at_trajectory_end = s.boolean("stop_at_trajectory_end", c.cycle.stop_at_trajectory_end);
        c.overrun_budget = s.integer("overrun_budget", c.overrun_budget);
        s.finish();
    }
    {
        // The cycle thread's real-time settings (host/realtime.hpp), applied when loop.realtime.
        YamlMap r = top.map("realtime");
        RealtimeConfig& rt = c.rt;
        rt.sched_fifo_priority = static_cast<int>(r.integer("sched_fifo_priority", rt.sched_fifo_priority));
        if (r.has("cpu_affinity")) {  // one CPU number, or a list of them ([] = not requested)
            const YAML::Node aff = root["realtime"]["cpu_affinity"];
            if (aff.IsScalar()) {
                rt.cpu_affinity = {static_cast<int>(r.integer("cpu_affinity", 0))};
            } else if (aff.IsSequence()) {
                for (double v : r.numbers("cpu_affinity", {}, aff.size(), Range::closed(0.0, 1023.0))) {
                    if (v != std::floor(v)) r.fail("cpu_affinity", ": CPU numbers must be integers in [0, 1023]");
                    rt.cpu_affinity.push_back(static_cast<int>(v));
                }
            } else {
                r.fail("cpu_affinity", ": must be a CPU number or a list of CPU numbers in [0, 1023]");
            }
        }
        rt.mlockall = r.boolean("mlockall", rt.mlockall);
        rt.prefault_stack_kb = static_cast<int>(r.integer("prefault_stack_kb", rt.prefault_stack_kb));
        rt.required = r.boolean("required", rt.required);
        r.finish();
    }
    {
        YamlMap m = top.map("metrics");
        c.cycle.transient_s = m.number("transient_s", c.cycle.transient_s);
        c.cycle.converge_tol_v_m_s = m.number("converge_tol_v_m_s", c.cycle.converge_tol_v_m_s);
        c.cycle.converge_tol_w_rad_s = m.number("converge_tol_w_rad_s", c.cycle.converge_tol_w_rad_s);
        m.finish();
    }
    {
        YamlMap s = top.map("sim");
        sim::PlantConfig& p = c.plant;
        p.seed = static_cast<std::uint64_t>(s.integer("seed", 1));
        p.substep_s = s.number("substep_s", p.substep_s);
        p.torque_max_nm = s.number("torque_max_nm", p.torque_max_nm);
        YamlMap tr = s.map("true_robot");
        p.true_params = parse_robot(tr, c.model);
        YamlMap dist = s.map("disturbance");
        p.disturbance.enabled = dist.boolean("enabled", p.disturbance.enabled);
        p.disturbance.amplitude = dist.number("amplitude", p.disturbance.amplitude);
        p.disturbance.frequency_rad_s = dist.number("frequency_rad_s", p.disturbance.frequency_rad_s);
        p.disturbance.noise = dist.number("noise", p.disturbance.noise);
        dist.finish();
        YamlMap enc = s.map("encoder");
        c.sensors.counts_per_rev = enc.integer("counts_per_rev", c.sensors.counts_per_rev);
        c.sensors.pll_bandwidth_rad_s = enc.number("pll_bandwidth_rad_s", c.sensors.pll_bandwidth_rad_s);
        c.sensors.feedback_delay_s = enc.number("feedback_delay_s", c.sensors.feedback_delay_s);
        enc.finish();
        YamlMap pay = s.map("payload");
        p.payload_time_s = pay.number("time_s", p.payload_time_s);
        p.payload_mass_factor = pay.number("mass_factor", p.payload_mass_factor);
        pay.finish();
        s.finish();
        if (c.sensors.counts_per_rev > 0 && c.sensors.pll_bandwidth_rad_s * p.substep_s > 0.5)
            throw ConfigError(file +
                              ": sim.encoder.pll_bandwidth_rad_s = " + std::to_string(c.sensors.pll_bandwidth_rad_s) +
                              ": too high for sim.substep_s (bandwidth × sub-step must be <= 0.5)");
        if (p.substep_s > c.dt_s() * (1.0 + 1e-9))
            throw ConfigError(file + ": sim.substep_s = " + std::to_string(p.substep_s) +
                              ": must not exceed the loop period 1/loop.rate_hz = " + std::to_string(c.dt_s()));
    }
    // The observer predicts a delayed sample to now with the torques written since (estimator.hpp):
    // it keeps TorqueHistory::kCapacity cycles of them, so a sample the supervisor still accepts
    // must not be older.
    if (c.cycle.inner_estimator == fw::InnerEstimator::eso &&
        c.cycle.supervisor.feedback_timeout_cycles >= static_cast<int>(fw::TorqueHistory::kCapacity))
        throw ConfigError(file + ": supervisor.feedback_timeout_cycles = " +
                          std::to_string(c.cycle.supervisor.feedback_timeout_cycles) + ": must be below " +
                          std::to_string(fw::TorqueHistory::kCapacity) +
                          " with estimator.inner = eso (the observer keeps the torques of the last " +
                          std::to_string(fw::TorqueHistory::kCapacity) + " cycles to predict a delayed sample)");
    if (c.live.enabled) {
        // The live reference's bounds are the limits: a velocity-commanded robot without them
        // would take any command (docs/live.md).
        const MotionLimits& ml = c.motion;
        const std::pair<const char*, double> need[] = {
            {"v_m_s", ml.v_m_s},           {"omega_rad_s", ml.omega_rad_s},
            {"accel_m_s2", ml.accel_m_s2}, {"alpha_rad_s2", ml.alpha_rad_s2},
            {"jerk_m_s3", ml.jerk_m_s3},   {"angular_jerk_rad_s3", ml.angular_jerk_rad_s3}};
        for (const auto& [key, value] : need)
            if (!(value > 0.0))
                throw ConfigError(file + ": limits." + key + " = " + std::to_string(value) +
                                  ": live.enabled needs every motion limit > 0 (the live reference's bounds)");
        if (c.live.path_speed_m_s > ml.v_m_s)
            throw ConfigError(file + ": live.path_speed_m_s = " + std::to_string(c.live.path_speed_m_s) +
                              ": must not exceed limits.v_m_s = " + std::to_string(ml.v_m_s));
        if (!c.cycle.supervisor.stop_decelerates)
            throw ConfigError(file +
                              ": supervisor.stop_mode is torque_ramp: live.enabled needs decelerate (the live "
                              "reference brings itself to rest on a stop)");
    }
    {
        // The ROS 2 interface over DDS (dds/, docs/ros2.md).
        YamlMap d = top.map("dds");
        dds::Settings& ds = c.dds;
        ds.enabled = d.boolean("enabled", ds.enabled);
#if !DDMR_HAVE_DDS
        if (ds.enabled)
            d.fail("enabled",
                   " = true: this ddmr was built without the DDS interface (CMake option DDMR_DDS off, or Cyclone DDS "
                   "not found: Debian cyclonedds-dev); set it false or rebuild with Cyclone DDS");
#endif
        ds.domain_id = static_cast<std::uint32_t>(d.integer("domain_id", ds.domain_id));
        ds.ns = d.string("namespace", ds.ns);
        if (!ds.ns.empty())
            if (const std::string why = ros_name_problem(ds.ns); !why.empty())
                d.fail("namespace", " = '" + ds.ns + "': " + why);
        ds.interface = d.string("interface", ds.interface);
        if (ds.interface.empty() || ds.interface.size() > 15)
            d.fail("interface", " = '" + ds.interface + "': must be a network interface name of 1 to 15 characters");
        ds.peers = d.string("peers", ds.peers);
        ds.multicast = d.boolean("multicast", ds.multicast);
        {
            YamlMap t = d.map("topic");
            const auto topic = [&t](const char* key, std::string& v) {
                v = t.string(key, v);
                if (const std::string why = ros_name_problem(v); !why.empty()) t.fail(key, " = '" + v + "': " + why);
            };
            topic("cmd_vel", ds.cmd_vel_topic);
            topic("path", ds.path_topic);
            topic("command", ds.command_topic);
            topic("odom", ds.odom_topic);
            topic("tf", ds.tf_topic);
            topic("joint_states", ds.joint_states_topic);
            topic("diagnostics", ds.diagnostics_topic);
            topic("record", ds.record_topic);
            t.finish();
        }
        const auto frame = [&d](const char* key, std::string& v) {
            v = d.string(key, v);
            if (v.empty()) d.fail(key, ": must not be empty");
        };
        frame("odom_frame", ds.odom_frame);
        frame("base_frame", ds.base_frame);
        frame("right_wheel_joint", ds.right_wheel_joint);
        frame("left_wheel_joint", ds.left_wheel_joint);
        if (ds.odom_frame == ds.base_frame)
            d.fail("base_frame", " = '" + ds.base_frame + "': must differ from odom_frame");
        ds.cmd_vel_stamped = d.boolean("cmd_vel_stamped", ds.cmd_vel_stamped);
        ds.publish_tf = d.boolean("publish_tf", ds.publish_tf);
        ds.odom_rate_hz = d.number("odom_rate_hz", ds.odom_rate_hz);
        ds.diagnostics_rate_hz = d.number("diagnostics_rate_hz", ds.diagnostics_rate_hz);
        ds.record_decimation = static_cast<std::uint32_t>(d.integer("record_decimation", ds.record_decimation));
        ds.stamp_past_s = d.number("stamp_past_s", ds.stamp_past_s);
        ds.stamp_future_s = d.number("stamp_future_s", ds.stamp_future_s);
        ds.path_future_s = d.number("path_future_s", ds.path_future_s);
        ds.path_max_poses = static_cast<std::uint32_t>(d.integer("path_max_poses", ds.path_max_poses));
        ds.max_string_bytes = static_cast<std::uint32_t>(d.integer("max_string_bytes", ds.max_string_bytes));
        ds.check_frames = d.boolean("check_frames", ds.check_frames);
        {
            // DDS Security (docs/ros2.md "Security"): every file checked now, before anything starts.
            YamlMap sec = d.map("security");
            dds::SecuritySettings& ss = ds.security;
            ss.keystore = sec.string("keystore", ss.keystore);
            ss.enclave = sec.string("enclave", ss.enclave);
            ss.plugin_dir = sec.string("plugin_dir", ss.plugin_dir);
            sec.finish();
            if (ss.enabled()) {
                if (const std::string why = dds::enclave_problem(ss.enclave); !why.empty())
                    throw ConfigError(file + ": dds.security.enclave = '" + ss.enclave + "': " + why);
                if (const std::string why =
                        dds::check_security(ss, std::time(nullptr), ds.domain_id, dds::command_topics(ds));
                    !why.empty())
                    throw ConfigError(file + ": dds.security: " + why);
            } else if (!ss.enclave.empty()) {
                throw ConfigError(
                    file + ": dds.security.enclave is set but dds.security.keystore is not (security would be off)");
            } else if (!ss.plugin_dir.empty()) {
                throw ConfigError(
                    file + ": dds.security.plugin_dir is set but dds.security.keystore is not (security would be off)");
            }
        }
        ds.allow_insecure_network = d.boolean("allow_insecure_network", ds.allow_insecure_network);
        d.finish();
        if (const std::string why = dds_network_refusal(ds); !why.empty()) throw ConfigError(file + ": " + why);
        // DDS inputs reach the cycle only through the live mailboxes (docs/ros2.md).
        if (ds.enabled && !c.live.enabled)
            throw ConfigError(file +
                              ": dds.enabled = true needs live.enabled: true (the DDS commands reach the cycle "
                              "through the live inputs, docs/live.md)");
    }
    c.plant.initial_pose = c.cycle.initial_pose;
    // The start pose left out: the trajectory's (runner.hpp), now, so that whoever reads the
    // plant's start reads it resolved; a waypoint file only when the run is made (run() resolves
    // again, after the command line).
    if (c.trajectory.type != TrajectoryType::waypoints) resolve_initial_pose(c);
    c.cycle.dt_s = c.dt_s();  // the one source of the period (the cycle hands it on)
    c.cycle.supervisor.tracking_check_after_s = c.cycle.transient_s;
    // The `can:` section is validated by the CAN backend; here it is only kept, and only allowed
    // as a mapping.
    if (top.has("can")) {
        YamlMap can = top.map("can");  // marks it used; checks it is a mapping
        c.can = root["can"];
        (void)can;
    }
    top.finish();
    return c;
}

namespace {
// `base: other.yaml` (relative to the including file, then /etc/ddmr, then the shipped
// configurations: host/paths.hpp): the other file's keys, overridden by this file's, mapping by
// mapping. Bounded depth; a cycle is an error.
YAML::Node merge(const YAML::Node& base, const YAML::Node& over) {
    if (!base.IsMap() || !over.IsMap()) return YAML::Clone(over);
    YAML::Node out = YAML::Clone(base);
    for (auto it = over.begin(); it != over.end(); ++it) {
        const std::string k = it->first.Scalar();
        out[k] = out[k].IsDefined() ? merge(out[k], it->second) : YAML::Clone(it->second);
    }
    return out;
}

YAML::Node load_with_base(const std::string& file, int depth) {
    YAML::Node root = load_yaml_file(file);
    if (!root.IsMap() || !root["base"].IsDefined()) return root;
    const YAML::Node b = root["base"];
    if (!b.IsScalar() || b.Scalar().empty()) throw ConfigError(file + ": base: must be the path of a YAML file");
    if (depth >= 4) throw ConfigError(file + ": base = '" + b.Scalar() + "': too many nested base files (at most 4)");
    std::string bp;
    try {
        bp = resolve_config_file(b.Scalar(), std::filesystem::path(file).parent_path().string());
    } catch (const ConfigError& e) {
        throw ConfigError(file + ": base = '" + b.Scalar() + "': " + e.what());
    }
    const YAML::Node base = load_with_base(bp, depth + 1);
    YAML::Node own = YAML::Clone(root);
    own.remove("base");
    return merge(base, own);
}
}  // namespace

// The file itself is looked up as host/paths.hpp says (the working directory, /etc/ddmr, the
// shipped configurations), so `--config odrive-can0.yaml` finds the shipped one from anywhere.
AppConfig load_app_config(const std::string& file) {
    const std::string path = resolve_config_file(file, "");
    return parse_app_config(load_with_base(path, 0), path);
}

// ---- safe by default: the DDS network (docs/safety.md "The network") ----

namespace {
std::string first_remote_peer(const dds::Settings& s) {
    for (const std::string& p : dds::split_peers(s.peers))
        if (!dds::is_loopback_address(p)) return p;
    return {};
}
}  // namespace

// The loopback interface is "lo" (Linux's name for it; the participant binds it by name).
bool dds_leaves_loopback(const dds::Settings& s) { return s.interface != "lo" || !first_remote_peer(s).empty(); }

// DDS Security is on when dds.security names a keystore (its files checked by the parser).
bool dds_security_on(const dds::Settings& s) { return s.security.enabled(); }

std::string dds_network_refusal(const dds::Settings& s) {
    if (!dds_leaves_loopback(s) || dds_security_on(s) || s.allow_insecure_network) return {};
    const std::string what = s.interface != "lo"
                                 ? "dds.interface = '" + s.interface + "' is not the loopback interface (lo)"
                                 : "dds.peers: '" + first_remote_peer(s) + "' is not a loopback address";
    return what +
           ", and DDS security is off: anyone on that network could command the robot; set "
           "dds.allow_insecure_network: true to accept that (docs/safety.md \"The network\")";
}

std::string dds_network_line(const dds::Settings& s) {
    std::string l = "dds: domain " + std::to_string(s.domain_id) + ", interface " + s.interface + ", peers " + s.peers;
    if (!dds_leaves_loopback(s))
        return l + (dds_security_on(s) ? ": loopback only, DDS security on" : ": loopback only, DDS security off");
    if (dds_security_on(s)) return l + ": leaves this machine, DDS security on";
    return l +
           ": INSECURE, leaves this machine without DDS security (dds.allow_insecure_network): anyone on that "
           "network can command the robot";
}

}  // namespace ddmr::host
