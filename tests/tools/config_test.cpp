// Configuration: every key validated, the error names key, value and allowed range.
#include <string>

#include <gtest/gtest.h>

#include "ddmr/host/app_config.hpp"
#include "ddmr/settings/yaml_reader.hpp"

using namespace ddmr;

namespace {
std::string error_of(const std::string& yaml) {
    try {
        host::parse_app_config(YAML::Load(yaml), "test.yaml");
    } catch (const settings::ConfigError& e) {
        return e.what();
    }
    return "";
}
}  // namespace

TEST(Config, ShippedPaperScenarioLoadsWithN8Choices) {
    const host::AppConfig c = host::load_app_config(DDMR_SOURCE_DIR "/config/paper.yaml");
    EXPECT_DOUBLE_EQ(c.rate_hz, 1000.0);
    EXPECT_DOUBLE_EQ(c.duration_s, 40.0);
    EXPECT_EQ(c.dynamic_law, fw::DynamicLaw::twotsm);
    EXPECT_EQ(c.kinematic_law, fw::KinematicLaw::kanayama);
    EXPECT_EQ(c.backend, "sim");
    EXPECT_FALSE(c.realtime);
    EXPECT_NEAR(c.model.A(), 81.0, 1e-12);
    EXPECT_NEAR(c.model.B(), 12.7, 1e-12);
    EXPECT_DOUBLE_EQ(c.plant.disturbance.frequency_rad_s, 10.0);
    EXPECT_DOUBLE_EQ(c.plant.disturbance.noise, 0.1);
}

TEST(Config, EmptyDocumentGivesTheDefaults) {
    const host::AppConfig c = host::parse_app_config(YAML::Load(""), "empty.yaml");
    EXPECT_NEAR(c.model.A(), 81.0, 1e-12);
    EXPECT_DOUBLE_EQ(c.cycle.dt_s, 1e-3);
}

TEST(Config, LatencyCompensationIsOnByDefaultAndCanBeTurnedOff) {
    EXPECT_TRUE(host::parse_app_config(YAML::Load(""), "empty.yaml").cycle.latency_compensation);
    EXPECT_FALSE(host::parse_app_config(YAML::Load("estimator: {latency_compensation: false}"), "t.yaml")
                     .cycle.latency_compensation);
}

TEST(Config, InnerEstimatorAndItsGains) {
    const host::AppConfig d = host::parse_app_config(YAML::Load(""), "empty.yaml");
    EXPECT_EQ(d.cycle.inner_estimator, fw::InnerEstimator::backward_difference);
    EXPECT_DOUBLE_EQ(d.cycle.estimator.eso_bandwidth_v_rad_s, 30.0);
    EXPECT_DOUBLE_EQ(d.cycle.estimator.eso_bandwidth_w_rad_s, 40.0);
    EXPECT_DOUBLE_EQ(d.cycle.estimator.accel_filter_hz, 100.0);
    const host::AppConfig c =
        host::parse_app_config(YAML::Load("estimator: {inner: eso, eso_bandwidth_v_rad_s: 35, eso_bandwidth_w_rad_s: "
                                          "45, levant_l_v_m_s3: 80, levant_l_w_rad_s3: 90}\n"
                                          "dynamic: {accel_filter_hz: 50}"),
                               "t.yaml");
    EXPECT_EQ(c.cycle.inner_estimator, fw::InnerEstimator::eso);
    EXPECT_DOUBLE_EQ(c.cycle.estimator.eso_bandwidth_v_rad_s, 35.0);
    EXPECT_DOUBLE_EQ(c.cycle.estimator.eso_bandwidth_w_rad_s, 45.0);
    EXPECT_DOUBLE_EQ(c.cycle.estimator.levant_l_v_m_s3, 80.0);
    EXPECT_DOUBLE_EQ(c.cycle.estimator.levant_l_w_rad_s3, 90.0);
    EXPECT_DOUBLE_EQ(c.cycle.estimator.accel_filter_hz, 50.0);
    EXPECT_EQ(host::parse_app_config(YAML::Load("estimator: {inner: levant}"), "t.yaml").cycle.inner_estimator,
              fw::InnerEstimator::levant);
}

TEST(Config, TrueRobotDefaultsToTheModelAndCanDiffer) {
    const host::AppConfig c =
        host::parse_app_config(YAML::Load("robot: {m_c_kg: 60}\nsim: {true_robot: {d_m: 0.2}}"), "t.yaml");
    EXPECT_DOUBLE_EQ(c.model.m_c_kg, 60.0);
    EXPECT_DOUBLE_EQ(c.plant.true_params.m_c_kg, 60.0);
    EXPECT_DOUBLE_EQ(c.plant.true_params.d_m, 0.2);
    EXPECT_DOUBLE_EQ(c.model.d_m, 0.15);
}

struct BadCase {
    const char* yaml;
    const char* expect;  // substring of the message
};

class ConfigRejects : public ::testing::TestWithParam<BadCase> {};

TEST_P(ConfigRejects, WithAMessageNamingKeyValueAndRange) {
    const std::string msg = error_of(GetParam().yaml);
    ASSERT_FALSE(msg.empty()) << "accepted: " << GetParam().yaml;
    EXPECT_NE(msg.find(GetParam().expect), std::string::npos) << "message: " << msg;
    EXPECT_NE(msg.find("test.yaml"), std::string::npos) << "message: " << msg;
}

INSTANTIATE_TEST_SUITE_P(
    Table, ConfigRejects,
    ::testing::Values(
        BadCase{"colour: red", "colour: unknown key"}, BadCase{"robot: {m_c: 70}", "robot.m_c: unknown key"},
        BadCase{"robot: {m_c_kg: -70}", "robot.m_c_kg = -70: must be > 0"},
        BadCase{"robot: {m_c_kg: heavy}", "robot.m_c_kg = 'heavy': not a number"},
        BadCase{"robot: {m_c_kg: 90, mass_kg: 80}", "robot.m_c_kg"},
        BadCase{"loop: {rate_hz: 0}", "loop.rate_hz = 0: must be in [1, 20000]"},
        BadCase{"loop: {rate_hz: -1000}", "loop.rate_hz = -1000"},
        BadCase{"loop: {duration_s: 0}", "loop.duration_s = 0: must be in (0, 86400]"},
        BadCase{"loop: {realtime: maybe}", "loop.realtime = 'maybe': must be true or false"},
        BadCase{"dynamic: {alpha: 1.0}", "dynamic.alpha = 1.0: must be in (0, 1)"},
        BadCase{"dynamic: {alpha: 0}", "dynamic.alpha = 0: must be in (0, 1)"},
        BadCase{"dynamic: {controller: smc}", "dynamic.controller = 'smc': must be one of lsm, tsm, 2tsm, pi"},
        BadCase{"dynamic: {mu: 0}", "dynamic.mu = 0: must be > 0"},
        BadCase{"dynamic: {kappa1: -1}", "dynamic.kappa1 = -1: must be in [0, 10000]"},
        BadCase{"dynamic: {kappa2: 2e6}", "dynamic.kappa2 = 2e6: must be in [0, 1000000]"},
        BadCase{"dynamic: {kappa2: fast}", "dynamic.kappa2"},
        BadCase{"dynamic: {kappa1_deadband: 11}", "dynamic.kappa1_deadband = 11: must be in [0, 10]"},
        BadCase{"kinematic: {law: pid}", "kinematic.law = 'pid'"},
        BadCase{"trajectory: {type: spiral}", "trajectory.type = 'spiral'"},
        BadCase{"trajectory: {type: waypoints}", "trajectory.waypoints.file: missing"},
        BadCase{"trajectory: {circle: {radius_m: 0}}", "trajectory.circle.radius_m = 0: must be > 0"},
        BadCase{"backend: serial", "backend = 'serial': must be one of sim, can"},
        BadCase{"estimator: {inner: eso}\nsupervisor: {feedback_timeout_cycles: 32}",
                "supervisor.feedback_timeout_cycles = 32: must be below 32 with estimator.inner = eso"},
        BadCase{"estimator: {inner: kalman}",
                "estimator.inner = 'kalman': must be one of backward_difference, eso, levant"},
        BadCase{"estimator: {eso_bandwidth_v_rad_s: 0}",
                "estimator.eso_bandwidth_v_rad_s = 0: must be in [0.1, 10000]"},
        BadCase{"estimator: {eso_bandwidth_w_rad_s: fast}", "estimator.eso_bandwidth_w_rad_s = 'fast'"},
        BadCase{"estimator: {eso_bandwidth_rad_s: 20}", "estimator.eso_bandwidth_rad_s: unknown key"},
        BadCase{"estimator: {levant_l_v_m_s3: -5}", "estimator.levant_l_v_m_s3 = -5: must be in [0.001, 1000000]"},
        BadCase{"estimator: {levant_l_w_rad_s3: 2e6}",
                "estimator.levant_l_w_rad_s3 = 2e6: must be in [0.001, 1000000]"},
        BadCase{"sim: {seed: -3}", "sim.seed = -3: must be an integer"},
        BadCase{"sim: {seed: 1.5}", "sim.seed = '1.5': must be an integer"},
        BadCase{"sim: {substep_s: 0.002}", "sim.substep_s = 0.002"},
        BadCase{"sim: {encoder: {counts_per_rev: -1}}", "sim.encoder.counts_per_rev = -1"},
        BadCase{"sim: {payload: {mass_factor: 0}}", "sim.payload.mass_factor = 0"},
        BadCase{"sim: {true_robot: {wheel_radius_m: 0}}", "sim.true_robot.wheel_radius_m = 0: must be > 0"},
        BadCase{"initial_pose: [1, 2]", "initial_pose: must be a mapping"},
        BadCase{"limits: {torque_nm: .nan}", "limits.torque_nm"},
        BadCase{"estimator: {latency_compensation: sometimes}",
                "estimator.latency_compensation = 'sometimes': must be true or false"},
        BadCase{"estimator: {predict: true}", "estimator.predict: unknown key"},
        BadCase{"robot: 5", "robot: must be a mapping"}),
    [](const ::testing::TestParamInfo<BadCase>& i) { return "case" + std::to_string(i.index); });

TEST(Config, MissingFileIsNamed) {
    try {
        host::load_app_config("/nonexistent/x.yaml");
        FAIL() << "no error";
    } catch (const settings::ConfigError& e) {
        EXPECT_NE(std::string(e.what()).find("/nonexistent/x.yaml: cannot open"), std::string::npos);
    }
}

TEST(Config, InvalidYamlNamesTheLine) {
    const std::string path = ::testing::TempDir() + "bad.yaml";
    FILE* f = std::fopen(path.c_str(), "w");
    std::fputs("loop:\n  rate_hz: [1, 2\n", f);
    std::fclose(f);
    try {
        host::load_app_config(path);
        FAIL() << "no error";
    } catch (const settings::ConfigError& e) {
        EXPECT_NE(std::string(e.what()).find("not valid YAML: line"), std::string::npos) << e.what();
    }
}
