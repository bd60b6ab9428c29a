// The key table (ddmr/settings/config_keys.hpp) and the parsers agree: every key the parsers read has
// a row, every row is read, the ranges and choices are the rows', the defaults in the code are the
// rows'. docs/config.md against the generator: the ctest `config_doc`.
#include <cmath>
#include <set>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "ddmr/drivers/can_config.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/host/runner.hpp"
#include "ddmr/settings/config_keys.hpp"

using namespace ddmr;
using settings::ConfigKey;
using settings::KeyTable;
using settings::KeyType;

namespace {

// A YAML document setting every row of `t` whose default is one value to that value (paths
// nested into flow mappings by hand: "a.b.c" → a: {b: {c: v}}).
YAML::Node document_of_defaults(const KeyTable& t, const std::string& skip_prefix) {
    YAML::Node root(YAML::NodeType::Map);
    for (const ConfigKey& k : t.rows()) {
        if (k.def.empty() && k.type != KeyType::string) continue;
        if (!k.def.empty() && k.def.front() == '(') continue;  // a description, not a value
        if (k.type == KeyType::mapping || k.path.rfind(skip_prefix, 0) == 0) continue;
        std::vector<std::string> parts;
        std::size_t a = 0;
        for (std::size_t b; (b = k.path.find('.', a)) != std::string::npos; a = b + 1)
            parts.push_back(k.path.substr(a, b - a));
        parts.push_back(k.path.substr(a));
        YAML::Node n = root;
        for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
            if (!n[parts[i]].IsDefined()) n[parts[i]] = YAML::Node(YAML::NodeType::Map);
            n.reset(n[parts[i]]);
        }
        n[parts.back()] = k.type == KeyType::cpu_list ? YAML::Load(k.def) : YAML::Node(k.def);
    }
    return root;
}

std::set<std::string> paths_of(const KeyTable& t, const std::string& except) {
    std::set<std::string> s;
    for (const ConfigKey& k : t.rows())
        if (k.path != except) s.insert(k.path);
    return s;
}

}  // namespace

// Every application key is read by the parser (an empty file reads each, the defaults checked
// against the rows, for both backends' defaults), and a file holding every key at its row's
// default parses to the same configuration as an empty one.
TEST(ConfigKeys, TheAppParserReadsExactlyTheTableKeys) {
    const KeyTable keys = host::app_key_table();
    host::parse_app_config(YAML::Load(""), "empty.yaml", keys);
    const host::AppConfig full = host::parse_app_config(document_of_defaults(keys, "can."), "full.yaml", keys);
    host::parse_app_config(YAML::Load("{backend: can, can: {}}"), "can.yaml",
                           keys);  // the can defaults of reference:, stop_mode
    // `base` is the loader's (load_app_config), the only row the parser itself does not read.
    EXPECT_EQ(keys.read, paths_of(keys, "base"));
    // The full file states the rows' defaults: the same configuration as the code's defaults.
    const host::AppConfig empty = host::parse_app_config(YAML::Load(""), "empty.yaml");
    EXPECT_EQ(full.rate_hz, empty.rate_hz);
    EXPECT_EQ(full.dynamic.pi_kp, empty.dynamic.pi_kp);
    EXPECT_EQ(full.cycle.supervisor.stop_ramp_s, empty.cycle.supervisor.stop_ramp_s);
    EXPECT_EQ(full.plant.payload_time_s, empty.plant.payload_time_s);
    EXPECT_EQ(full.sensors.pll_bandwidth_rad_s, empty.sensors.pll_bandwidth_rad_s);
}

// The `can:` keys: the common ones and both protocols' own, read across a minimal and a full
// configuration of each (cia402's unit-dependent keys need their unit).
TEST(ConfigKeys, TheCanParserReadsExactlyTheTableKeys) {
    const KeyTable keys = drivers::can_key_table();
    const auto parse = [&](const std::string& yaml) {
        const YAML::Node root = YAML::Load(yaml);
        settings::YamlMap m(root["can"], "t.yaml", "can");
        m.use_keys(&keys);
        (void)drivers::parse_can_config(m);
    };
    parse("can: {interface: vcan0, protocol: odrive, wheels: {right: {node_id: 0}, left: {node_id: 1}}}");
    parse(
        "can: {interface: vcan0, protocol: cia402, cia402: {max_torque_nm: 10, wheels: {right: {node: 1}, left: {node: "
        "2}}}}");
    parse(
        "can: {interface: vcan0, protocol: cia402, cia402: {max_torque_nm: 10, velocity_unit: custom,"
        " velocity_rev_s_per_unit: 0.01, torque_unit: current, torque_constant_nm_per_a: 0.5,"
        " wheels: {right: {node: 1}, left: {node: 2}}}}");
    for (const char* f : {"/config/odrive-vcan.yaml", "/config/cia402-vcan.yaml", "/config/odrive-can0.yaml",
                          "/config/cia402-zlac-can0.yaml"}) {
        const host::AppConfig c = host::load_app_config(std::string(DDMR_SOURCE_DIR) + f);
        settings::YamlMap m(c.can, f, "can");
        m.use_keys(&keys);
        EXPECT_NO_THROW((void)drivers::parse_can_config(m)) << f;
    }
    EXPECT_EQ(keys.read, paths_of(keys, ""));
}

// The checks can fail: a key without a row, a range or a default other than the row's.
TEST(ConfigKeys, AParserThatDisagreesWithItsTableIsAProgrammingError) {
    KeyTable t;
    t.add(settings::num_key("a.x_m", "1", settings::Range::positive(), "m", "x"));
    const YAML::Node doc = YAML::Load("a: {x_m: 2, y: 3}");
    settings::YamlMap top(doc, "t.yaml", "");
    top.use_keys(&t);
    settings::YamlMap a = top.map("a");
    EXPECT_EQ(a.number("x_m", 1.0), 2.0);                // the row's range, none given
    EXPECT_THROW(a.number("y", 0.0), std::logic_error);  // no row
    EXPECT_THROW(a.number("x_m", 1.0, settings::Range::non_negative()), std::logic_error);  // another range
    EXPECT_THROW(a.integer("x_m", 1, 0, 5), std::logic_error);                              // another type
    const YAML::Node empty = YAML::Load("a: {}");
    settings::YamlMap top2(empty, "t.yaml", "");
    top2.use_keys(&t);
    settings::YamlMap a2 = top2.map("a");
    EXPECT_THROW(a2.number("x_m", 1.5), std::logic_error);  // the code's default is not the row's
    EXPECT_EQ(a2.number("x_m", 1.0), 1.0);
    // Bad input stays a ConfigError with the message it always had, the range the row's.
    const YAML::Node bad = YAML::Load("a: {x_m: -1}");
    settings::YamlMap top3(bad, "t.yaml", "");
    top3.use_keys(&t);
    settings::YamlMap a3 = top3.map("a");
    try {
        a3.number("x_m", 1.0);
        ADD_FAILURE() << "no error";
    } catch (const settings::ConfigError& e) {
        EXPECT_STREQ(e.what(), "t.yaml: a.x_m = -1: must be > 0");
    }
}

// The keys that were accepted and undocumented before the table (issue 14) are in it.
TEST(ConfigKeys, TheFormerlyUndocumentedKeysHaveRows) {
    const KeyTable keys = host::app_key_table();
    for (const char* p :
         {"sim.true_robot.m_c_kg", "sim.payload.time_s", "sim.payload.mass_factor", "sim.encoder.pll_bandwidth_rad_s",
          "limits.slew_nm_s", "dynamic.pi_kp", "dynamic.pi_ki", "dynamic.un_limit_nm", "dynamic.tsm_e_floor",
          "trajectory.line.start_x_m", "trajectory.line.heading_rad", "trajectory.waypoints.file",
          "trajectory.waypoints.peak_speed_m_s", "output.telemetry_every"}) {
        const ConfigKey* k = keys.find(p);
        ASSERT_NE(k, nullptr) << p;
        EXPECT_FALSE(k->meaning.empty()) << p;
    }
    // Backend-dependent defaults are shown as such.
    EXPECT_EQ(settings::default_text(*keys.find("supervisor.stop_mode")), "sim: torque_ramp, can: decelerate");
    EXPECT_EQ(settings::default_text(*keys.find("reference.start_from_rest")), "sim: false, can: true");
    // `ddmr config --list` prints every row.
    const std::string text = settings::format_key_table(keys, false);
    for (const ConfigKey& k : keys.rows()) EXPECT_NE(text.find("\n" + k.path + " "), std::string::npos) << k.path;
}

// The start pose left out is the trajectory's (resolve_initial_pose): on the paper circle exactly
// the pose config/paper.yaml used to state; on the eight 0.5 m behind and left of its start, not
// the circle's 4.5 m away.
TEST(ConfigKeys, EachTrajectoryHasItsOwnDefaultStart) {
    host::AppConfig c = host::load_app_config(DDMR_SOURCE_DIR "/config/paper.yaml");
    host::AppConfig circle = c;
    host::resolve_initial_pose(circle);
    EXPECT_EQ(circle.cycle.initial_pose.x_m, 4.5);
    EXPECT_EQ(circle.cycle.initial_pose.y_m, -0.5);
    EXPECT_EQ(circle.cycle.initial_pose.theta_rad, 1.0471975511965976);
    EXPECT_EQ(circle.plant.initial_pose.theta_rad, 1.0471975511965976);

    host::AppConfig eight = c;
    eight.trajectory.type = host::TrajectoryType::eight;  // what `--trajectory eight` does
    host::resolve_initial_pose(eight);
    // The eight starts at its centre heading 45° (x' = aΩ, y' = aΩ): 0.5 m behind, 0.5 m left.
    EXPECT_NEAR(eight.cycle.initial_pose.x_m, -std::sqrt(0.5), 1e-12);
    EXPECT_NEAR(eight.cycle.initial_pose.y_m, 0.0, 1e-12);
    EXPECT_NEAR(eight.cycle.initial_pose.theta_rad, M_PI / 4 - M_PI / 6, 1e-12);

    host::AppConfig line = c;  // a line from (1, 2) heading 90°: start at (1.5, 1.5), heading 60°
    line.trajectory.type = host::TrajectoryType::line;
    line.trajectory.line_x0_m = 1.0;
    line.trajectory.line_y0_m = 2.0;
    line.trajectory.line_heading_rad = M_PI / 2;
    host::resolve_initial_pose(line);
    EXPECT_NEAR(line.cycle.initial_pose.x_m, 0.5, 1e-12);
    EXPECT_NEAR(line.cycle.initial_pose.y_m, 1.5, 1e-12);
    EXPECT_NEAR(line.cycle.initial_pose.theta_rad, M_PI / 3, 1e-12);

    // With the arming check on (the can default): on the reference's start; relative: the origin.
    host::AppConfig armed = eight;
    for (bool& g : armed.initial_pose_given) g = false;
    armed.reference.max_start_offset_m = 0.1;
    host::resolve_initial_pose(armed);
    EXPECT_NEAR(armed.cycle.initial_pose.x_m, 0.0, 1e-12);
    EXPECT_NEAR(armed.cycle.initial_pose.theta_rad, M_PI / 4, 1e-12);
    host::AppConfig rel = eight;
    for (bool& g : rel.initial_pose_given) g = false;
    rel.reference.relative_to_start = true;
    host::resolve_initial_pose(rel);
    EXPECT_EQ(rel.cycle.initial_pose.x_m, 0.0);

    // A key given is kept; the others are the default's.
    const host::AppConfig partial = host::parse_app_config(YAML::Load("initial_pose: {x_m: 7}"), "t.yaml");
    host::AppConfig p = partial;
    host::resolve_initial_pose(p);
    EXPECT_EQ(p.cycle.initial_pose.x_m, 7.0);
    EXPECT_EQ(p.cycle.initial_pose.y_m, -0.5);
}
