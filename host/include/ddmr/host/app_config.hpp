// ddmr/host/app_config.hpp — the whole configuration of one `ddmr` run, as plain structs.
//
// Parsed once at start-up from YAML (every key validated, unknown keys rejected: see
// yaml_reader.hpp), then overridden by the command line. Nothing here is read by the cycle;
// the runner turns it into the firmware's own config structs before the first cycle.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "ddmr/dds/settings.hpp"
#include "ddmr/firmware/cycle.hpp"
#include "ddmr/firmware/dynamic.hpp"
#include "ddmr/firmware/kinematic.hpp"
#include "ddmr/firmware/model.hpp"
#include "ddmr/host/realtime.hpp"
#include "ddmr/sim/plant.hpp"
#include "ddmr/sim/sim_robot.hpp"

namespace ddmr::settings {
class KeyTable;
}

namespace ddmr::host {

enum class TrajectoryType { circle, eight, line, waypoints };

struct TrajectoryConfig {
    TrajectoryType type = TrajectoryType::circle;
    // circle
    double circle_cx_m = 0.0, circle_cy_m = 0.0, circle_radius_m = 5.0, circle_speed_m_s = 1.0, circle_phase_rad = 0.0;
    // figure-eight
    double eight_cx_m = 0.0, eight_cy_m = 0.0, eight_size_m = 5.0, eight_period_s = 40.0;
    // line
    double line_x0_m = 0.0, line_y0_m = 0.0, line_heading_rad = 0.0, line_speed_m_s = 1.0;
    // waypoints from CSV
    std::string waypoints_file;
    double waypoints_peak_speed_m_s = 1.0;
};

// Limits on the reference (`limits:`; 0 = no limit). A configured trajectory beyond them is
// refused at load with the time and the value; a waypoint path is slowed to fit (runner.cpp).
struct MotionLimits {
    double v_m_s = 0.0;         // |v_r|
    double omega_rad_s = 0.0;   // |ω_r|
    double accel_m_s2 = 0.0;    // |v̇_r| (the trajectory's own plus its start / stop ramp)
    double alpha_rad_s2 = 0.0;  // |ω̇_r|
    double jerk_m_s3 = 0.0;     // bounds the start / stop ramps' jerk
    double angular_jerk_rad_s3 = 0.0;
};

// A start or stop ramp of the reference's path time (time_scaling.hpp), in physical units; each
// further bounded by `limits:` where one is set.
struct RampConfig {
    double accel_m_s2 = 0.5;  // |v̇_r| of the ramp term
    double jerk_m_s3 = 1.0;
    double alpha_rad_s2 = 1.0;  // |ω̇_r| of the ramp term
    double angular_jerk_rad_s3 = 2.0;
};

// `reference:` — how the reference starts and stops. Defaults depend on the backend (resolved by
// the parser): on `can` the reference starts from rest, the robot must stand within
// 0.1 m / 0.3 rad of the reference's start to arm, and the controlled stop decelerates the
// reference to rest (supervisor.stop_mode); on `sim` none of it (the paper's off-path start and its
// torque-ramp stop). A config built in code (not parsed) has the sim defaults.
struct ReferenceConfig {
    bool start_from_rest = false;
    bool relative_to_start = false;     // the trajectory's coordinates are in the robot's start frame
    double max_start_offset_m = 0.0;    // 0 = not checked
    double max_start_offset_rad = 0.0;  // 0 = not checked
    RampConfig start{};
    RampConfig stop{};
};

// `live:` — the live reference: velocity commands, paths and operator commands from a producer
// thread (DDS, or `ddmr run --commands`) instead of the configured trajectory (docs/live.md).
// Its bounds are `limits:` (all six must be set when it is on).
struct LiveAppConfig {
    bool enabled = false;
    double command_timeout_s = 0.5;  // [s] a velocity command older than this: decelerate to rest
    double path_speed_m_s = 0.5;     // [m/s] peak speed of a path without stamps
    double path_join_max_m = 0.5;    // [m] a path starting farther from the reference is refused
    double path_max_slowdown = 2.0;  // a path slower than its stamps by more is refused
    bool start_disarmed = true;      // wait, drives off, for an operator `arm`
};

struct AppConfig {
    std::string source;  // file the configuration came from ("" = built-in defaults)
    double rate_hz = 1000.0;
    double duration_s = 40.0;
    bool realtime = false;
    std::string backend = "sim";  // sim | can
    std::string out_dir = "out";
    bool telemetry = true;

    fw::RobotParams model = fw::RobotParams::paper();  // the controller's model
    fw::CycleConfig cycle{};  // cycle.initial_pose: the robot's start (and the plant's, plant.initial_pose)
    // Which of initial_pose.x_m, y_m, theta_rad the configuration gave. The others are the
    // trajectory's default start (resolve_initial_pose, runner.hpp), resolved when the run is
    // made, after the command line chose the trajectory. A config built in code gives all three.
    bool initial_pose_given[3] = {true, true, true};
    TrajectoryConfig trajectory{};
    fw::KinematicLaw kinematic_law = fw::KinematicLaw::kanayama;
    fw::KinematicGains kinematic{};
    fw::DynamicLaw dynamic_law = fw::DynamicLaw::twotsm;
    fw::DynamicGains dynamic{};
    MotionLimits motion{};  // limits.v_m_s, ... (the torque limits are in cycle)
    ReferenceConfig reference{};
    LiveAppConfig live{};
    std::string live_commands_file;  // `ddmr run --commands FILE.csv` (the scripted producer; not a key)

    sim::PlantConfig plant{};  // true robot, disturbance, payload, seed
    sim::SensorConfig sensors{};

    RealtimeConfig rt{};               // `realtime:` — the cycle thread's settings (real-time runs only)
    std::int64_t overrun_budget = -1;  // supervisor.overrun_budget: overruns tolerated, the next faults; -1 = none

    dds::Settings dds{};  // `dds:` — the ROS 2 interface (dds/, docs/ros2.md)

    YAML::Node can;  // the `can:` section, parsed by the CAN backend when backend == can

    double dt_s() const { return 1.0 / rate_hz; }
};

// Parse a YAML document (already loaded) into an AppConfig. `file` names it in errors.
// Throws ConfigError (message: file, key path, value, allowed range).
AppConfig parse_app_config(const YAML::Node& root, const std::string& file);
// The same against a given key table (settings/config_keys.hpp; its `read` records the keys the
// parse read).
AppConfig parse_app_config(const YAML::Node& root, const std::string& file, const settings::KeyTable& keys);
// The application's keys: everything but the inside of `can:` (host/src/app_keys.cpp).
settings::KeyTable app_key_table();
// A file may start from another: `base: paper.yaml` (path relative to the file) takes every key
// of the base file and overrides it with this file's, mapping by mapping.
AppConfig load_app_config(const std::string& file);

// Safe by default (docs/safety.md "The network", docs/ros2.md "Network"). DDS leaves the
// machine when dds.interface is not lo or a peer is not a loopback address. Without DDS security
// that needs dds.allow_insecure_network: true; dds_network_refusal() is then "", else the reason
// (naming dds.interface or dds.peers, and dds.allow_insecure_network). The parser applies it to
// the file; `ddmr teleop / send-path / echo` again after their options.
bool dds_leaves_loopback(const dds::Settings& s);
bool dds_security_on(const dds::Settings& s);
std::string dds_network_refusal(const dds::Settings& s);
// The start-up line of the DDS interface: the interface, "loopback only" or "INSECURE", security.
std::string dds_network_line(const dds::Settings& s);

// The names of the laws and trajectory types, spelled here once: the YAML parser's choices, the
// command line's (tools/cli.hpp), the summaries and the case names of `ddmr compare` use them.
template <class E>
struct NamedValue {
    const char* name;
    E value;
};
inline constexpr NamedValue<fw::DynamicLaw> kDynamicLawNames[] = {{"lsm", fw::DynamicLaw::lsm},
                                                                  {"tsm", fw::DynamicLaw::tsm},
                                                                  {"2tsm", fw::DynamicLaw::twotsm},
                                                                  {"pi", fw::DynamicLaw::pi}};
inline constexpr NamedValue<fw::KinematicLaw> kKinematicLawNames[] = {{"pursuit", fw::KinematicLaw::pursuit},
                                                                      {"kanayama", fw::KinematicLaw::kanayama}};
inline constexpr NamedValue<fw::InnerEstimator> kInnerEstimatorNames[] = {
    {"backward_difference", fw::InnerEstimator::backward_difference},
    {"eso", fw::InnerEstimator::eso},
    {"levant", fw::InnerEstimator::levant}};
inline constexpr NamedValue<TrajectoryType> kTrajectoryTypeNames[] = {{"circle", TrajectoryType::circle},
                                                                      {"eight", TrajectoryType::eight},
                                                                      {"line", TrajectoryType::line},
                                                                      {"waypoints", TrajectoryType::waypoints}};

// The name of `v` in `table` ("?" if absent).
template <class E, std::size_t N>
const char* name_in(const NamedValue<E> (&table)[N], E v) {
    for (const NamedValue<E>& n : table)
        if (n.value == v) return n.name;
    return "?";
}
// The value named `s` in `table`; false if none is.
template <class E, std::size_t N>
bool value_in(const NamedValue<E> (&table)[N], const std::string& s, E& out) {
    for (const NamedValue<E>& n : table)
        if (s == n.name) {
            out = n.value;
            return true;
        }
    return false;
}
// Every name of `table`, in its order.
template <class E, std::size_t N>
std::vector<std::string> names_in(const NamedValue<E> (&table)[N]) {
    std::vector<std::string> v;
    for (const NamedValue<E>& n : table) v.emplace_back(n.name);
    return v;
}

inline const char* to_string(fw::DynamicLaw law) { return name_in(kDynamicLawNames, law); }
inline const char* to_string(fw::KinematicLaw law) { return name_in(kKinematicLawNames, law); }
inline const char* to_string(fw::InnerEstimator e) { return name_in(kInnerEstimatorNames, e); }
inline const char* to_string(TrajectoryType t) { return name_in(kTrajectoryTypeNames, t); }
inline bool parse_dynamic_law(const std::string& s, fw::DynamicLaw& out) { return value_in(kDynamicLawNames, s, out); }
inline bool parse_kinematic_law(const std::string& s, fw::KinematicLaw& out) {
    return value_in(kKinematicLawNames, s, out);
}

}  // namespace ddmr::host
