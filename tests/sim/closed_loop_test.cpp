// Closed-loop scenarios on the simulated robot: the paper's claims as tests.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <gtest/gtest.h>

#include "ddmr/firmware/cycle.hpp"
#include "ddmr/firmware/dynamic.hpp"
#include "ddmr/firmware/executive.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/host/runner.hpp"
#include "ddmr/sim/plant.hpp"
#include "ddmr/sim/sim_drives.hpp"

using namespace ddmr;

namespace {

struct VelocityLoopTrace {
    double max_step_nm = 0.0;        // largest |Δτ| over the run (after the first step)
    double max_excess_nm = -1e9;     // max of |Δτ| − bound (must be ≤ 0 for 2TSM)
    int big_jumps = 0;               // steps with |Δτ| > 5 Nm
    double max_ed_after = 0.0;       // max |ė| after t_settle
    double first_time_small = -1.0;  // first time ‖ė‖∞ < tol and stays
};

// The inner loop alone: constant reference velocity, the paper's disturbance, ideal sensing.
VelocityLoopTrace run_velocity_loop(fw::DynamicLaw law, double seconds, double t_settle, double tol) {
    const double dt = 1e-3;
    const fw::Model model(fw::RobotParams::paper());
    fw::DynamicGains g;
    fw::DynamicController c(law, model, g);
    fw::BackwardDifference bd(fw::EstimatorGains{}.accel_filter_hz);  // q̈ as the paper scenario estimates it
    sim::PlantConfig pc;                                              // disturbance on (N8)
    sim::Plant plant(pc);
    const fw::Vec2 qd_r(0.5, 0.1), qdd_r(0.0, 0.0);
    const int no_sat[2] = {0, 0};
    const double bound_un = (g.k + g.mu) * dt * model.C_inv_M.cwiseAbs().rowwise().sum().maxCoeff();
    VelocityLoopTrace tr;
    fw::Vec2 prev_tau(0, 0), prev_ueq(0, 0);
    double last_big = 0.0;
    const int n = static_cast<int>(seconds / dt);
    for (int k = 0; k < n; ++k) {
        const double t = k * dt;
        const fw::Vec2 qd(plant.state().v, plant.state().w);
        const fw::StateEstimate est{qd, bd.update(qd, dt), fw::Vec2::Zero()};
        const fw::DynamicOutput o = c.update(est, qd_r, qdd_r, no_sat, dt);
        if (k > 0) {
            const double step = (o.tau - prev_tau).cwiseAbs().maxCoeff();
            const double ueq_step = (o.u_eq - prev_ueq).cwiseAbs().maxCoeff();
            tr.max_step_nm = std::max(tr.max_step_nm, step);
            tr.max_excess_nm = std::max(tr.max_excess_nm, step - (bound_un + ueq_step));
            if (step > 5.0) ++tr.big_jumps;
        }
        prev_tau = o.tau;
        prev_ueq = o.u_eq;
        if (o.ed.cwiseAbs().maxCoeff() >= tol) last_big = t;
        if (t >= t_settle) tr.max_ed_after = std::max(tr.max_ed_after, o.ed.cwiseAbs().maxCoeff());
        const double tau[2] = {o.tau[0], o.tau[1]};
        for (int i = 0; i < 10; ++i) plant.substep(tau);
    }
    tr.first_time_small = last_big;
    return tr;
}

host::AppConfig paper_config() {
    host::AppConfig c = host::load_app_config(DDMR_SOURCE_DIR "/config/paper.yaml");
    c.telemetry = false;
    return c;
}

std::string read_file(const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

}  // namespace

TEST(TwoTsmVelocityLoop, DisturbedVelocityErrorsReachNearZeroInFiniteTime) {
    const VelocityLoopTrace tr = run_velocity_loop(fw::DynamicLaw::twotsm, 10.0, 5.0, 1e-3);
    // Errors from rest (0.5 m/s, 0.1 rad/s) are below 1 mm/s for good well before 5 s…
    EXPECT_GT(tr.first_time_small, 0.0);
    EXPECT_LT(tr.first_time_small, 5.0);
    // …and stay near zero under the disturbance.
    EXPECT_LT(tr.max_ed_after, 1e-3);
}

TEST(TwoTsmVelocityLoop, TorqueIsContinuous) {
    const VelocityLoopTrace tr = run_velocity_loop(fw::DynamicLaw::twotsm, 10.0, 5.0, 1e-3);
    // Each step's change is at most (k+μ)·dt·‖C⁻¹M‖∞ plus the change of u_eq.
    EXPECT_LE(tr.max_excess_nm, 1e-9);
    EXPECT_EQ(tr.big_jumps, 0);
}

TEST(LsmVelocityLoop, TorqueSwitches) {
    const VelocityLoopTrace tr = run_velocity_loop(fw::DynamicLaw::lsm, 10.0, 5.0, 1e-3);
    // The switching term flips between ±(k+μ)C⁻¹M: jumps of about 2·1.3·(81/8) ≈ 26 Nm.
    EXPECT_GT(tr.max_step_nm, 20.0);
    EXPECT_GT(tr.big_jumps, 1000);
}

TEST(PaperCircle, KanayamaWithTwoTsmTracksWithinFiveMillimetres) {
    host::AppConfig c = paper_config();
    c.kinematic_law = fw::KinematicLaw::kanayama;
    c.dynamic_law = fw::DynamicLaw::twotsm;
    const host::RunResult r = host::run(c);
    EXPECT_EQ(r.state, fw::SupervisorState::run);
    EXPECT_EQ(r.exec.cycles, 40000u);
    EXPECT_LE(r.metrics.rms_distance(), 0.005);
    EXPECT_GT(r.metrics.samples_after_transient, 30000u);
}

TEST(PaperCircle, PursuitLawSettlesVrOverKvBehind) {
    host::AppConfig c = paper_config();
    c.kinematic_law = fw::KinematicLaw::pursuit;
    for (fw::DynamicLaw law : {fw::DynamicLaw::lsm, fw::DynamicLaw::tsm, fw::DynamicLaw::twotsm}) {
        c.dynamic_law = law;
        const host::RunResult r = host::run(c);
        const double expected = c.trajectory.circle_speed_m_s / c.kinematic.K_v;
        EXPECT_NEAR(r.metrics.rms_distance(), expected, 0.1 * expected) << host::to_string(law);
    }
}

TEST(Telemetry, EveryRecordTheCycleProducedIsOnDisk) {
    host::AppConfig c = paper_config();
    c.telemetry = true;
    c.duration_s = 5.0;
    c.out_dir = (std::filesystem::temp_directory_path() / "ddmr_telemetry_complete").string();
    std::filesystem::remove_all(c.out_dir);
    const host::RunResult r = host::run(c);
    ASSERT_EQ(r.exec.cycles, 5000u);
    EXPECT_EQ(r.telemetry_written, r.exec.cycles);
    EXPECT_EQ(r.metrics.telemetry_dropped, 0u);
    const std::string text = read_file(r.telemetry_path);
    const auto lines = std::count(text.begin(), text.end(), '\n');
    EXPECT_EQ(lines, 5001);  // header + one row per cycle
    // The last row is the last cycle.
    const auto last = text.rfind('\n', text.size() - 2);
    EXPECT_EQ(text.substr(last + 1, 5), "4999,");
}

TEST(Determinism, SameSeedAndConfigGiveByteIdenticalTelemetry) {
    host::AppConfig c = paper_config();
    c.telemetry = true;
    c.duration_s = 3.0;
    const auto base = std::filesystem::temp_directory_path() / "ddmr_determinism";
    std::filesystem::remove_all(base);
    c.out_dir = (base / "a").string();
    const auto ra = host::run(c);
    c.out_dir = (base / "b").string();
    const auto rb = host::run(c);
    c.out_dir = (base / "c").string();
    c.plant.seed = 2;
    const auto rc = host::run(c);
    const std::string a = read_file(ra.telemetry_path), b = read_file(rb.telemetry_path),
                      d = read_file(rc.telemetry_path);
    ASSERT_GT(a.size(), 100000u);
    EXPECT_TRUE(a == b) << "same seed, different bytes";
    EXPECT_FALSE(a == d) << "another seed must change the noise";
}

// Honest metrics (issue 14 item 3): the simulated robot reports its true state, the Cycle
// records it and measures the robot, not its estimate of it.
TEST(HonestMetrics, IdealSensorsTheTruthAndTheOdometryAgree) {
    host::AppConfig c = paper_config();
    c.duration_s = 10.0;
    c.telemetry = true;
    c.out_dir = (std::filesystem::temp_directory_path() / "ddmr_truth_ideal").string();
    std::filesystem::remove_all(c.out_dir);
    const host::RunResult r = host::run(c);
    const fw::RunMetrics& m = r.metrics;
    ASSERT_TRUE(m.truth);
    ASSERT_GT(m.samples_after_transient, 4000u);
    // Ideal encoders: the exact-arc odometry follows the RK4 plant to well under a micrometre.
    EXPECT_LT(m.odo_pos.max, 1e-6);
    EXPECT_NEAR(m.best_rms_distance(), m.rms_distance(), 1e-6);
    EXPECT_GT(m.best_rms_distance(), 0.0);
    // The circle at 1 m/s, 0.2 rad/s: the true velocities track the trajectory's too.
    EXPECT_LT(m.rms(m.ev_traj_true), 1e-3);
    EXPECT_LT(m.rms(m.ew_traj_true), 1e-3);
    // The telemetry carries the true state: columns after the firmware's, finite, on the circle.
    const std::string text = read_file(r.telemetry_path);
    const std::string header = text.substr(0, text.find('\n'));
    EXPECT_NE(header.find(",x_true[m],y_true[m],theta_true[rad],v_true[m/s],omega_true[rad/s]"), std::string::npos);
    const auto last = text.rfind('\n', text.size() - 2);
    std::istringstream row(text.substr(last + 1));
    std::vector<double> f;
    for (std::string cell; std::getline(row, cell, ',');) f.push_back(std::stod(cell));
    ASSERT_GE(f.size(), 5u);
    const double x = f[f.size() - 5], y = f[f.size() - 4], v = f[f.size() - 2];
    EXPECT_NEAR(std::hypot(x, y), 5.0, 0.01);  // on the circle of radius 5
    EXPECT_NEAR(v, 1.0, 0.01);
    EXPECT_EQ(static_cast<int>(f[3]) & 8, 8);  // flags bit3: true state known
    const std::string s = host::format_summary(c, r);
    EXPECT_NE(s.find("(true pose to the reference)"), std::string::npos) << s;
    EXPECT_NE(s.find("odometry error          position RMS"), std::string::npos) << s;
    EXPECT_NE(s.find("vs trajectory velocity"), std::string::npos) << s;
}

TEST(HonestMetrics, WithEncodersTheEstimatesFlatter) {
    host::AppConfig c = paper_config();
    c.duration_s = 15.0;
    c.sensors.counts_per_rev = 4096;
    c.sensors.feedback_delay_s = 0.002;
    const host::RunResult r = host::run(c);
    const fw::RunMetrics& m = r.metrics;
    ASSERT_TRUE(m.truth);
    // The odometry drifts from the truth: its own error is a figure of its own, > 0.
    EXPECT_GT(m.rms(m.odo_pos), 1e-6);
    EXPECT_NE(m.best_rms_distance(), m.rms_distance());
    // The measured velocity errors are mostly the PLL's noise: several times the true ones.
    EXPECT_GT(m.rms_ev(), 3.0 * m.rms(m.ev_true)) << m.rms_ev() << " vs " << m.rms(m.ev_true);
    EXPECT_DOUBLE_EQ(m.best_rms_ev(), m.rms(m.ev_true));
}

namespace {
// A backend without a true state (as every CAN backend): the simulated drives, truth hidden.
class NoTruthDrives final : public hal::WheelDrives {
public:
    explicit NoTruthDrives(hal::WheelDrives& inner) : in_(inner) {}
    hal::StartResult start() override { return in_.start(); }
    hal::LinkStatus read(std::int64_t now, hal::DriveFeedback& out) noexcept override { return in_.read(now, out); }
    void write(std::int64_t now, const hal::TorqueCommand& c) noexcept override { in_.write(now, c); }
    hal::StopResult stop() noexcept override { return in_.stop(); }

private:
    hal::WheelDrives& in_;
};
}  // namespace

TEST(HonestMetrics, ABackendWithoutTruthRecordsNanAndReportsTheEstimate) {
    const fw::Model model(fw::RobotParams::paper());
    const fw::CircleTrajectory traj(0, 0, 5, 1, 0);
    const fw::KinematicController kin(fw::KinematicLaw::kanayama, {});
    fw::DynamicController dyn(fw::DynamicLaw::twotsm, model, {});
    sim::PlantConfig pc;
    pc.initial_pose = {4.5, -0.5, 1.0};
    sim::SimRobot robot(pc, {});
    sim::SimWheelDrives sim_drives(robot);
    ASSERT_NE(sim_drives.ground_truth(), nullptr);
    NoTruthDrives drives(sim_drives);
    EXPECT_EQ(drives.ground_truth(), nullptr);
    sim::LockStepClock clock;
    fw::CycleConfig cc;
    cc.initial_pose = pc.initial_pose;
    cc.transient_s = 0.5;
    fw::Cycle cycle(cc, model, drives, traj, kin, dyn, nullptr, &clock);
    ASSERT_TRUE(cycle.begin(clock.now_ns()));
    fw::run_fixed_rate(clock, cycle, 1000);
    const fw::RunMetrics& m = cycle.metrics();
    EXPECT_FALSE(m.truth);
    EXPECT_TRUE(std::isnan(cycle.last().x_true) && std::isnan(cycle.last().omega_true));
    EXPECT_EQ(cycle.last().flags & 8u, 0u);
    EXPECT_GT(m.samples_after_transient, 0u);
    EXPECT_EQ(m.best_rms_distance(), m.rms_distance());
    EXPECT_EQ(m.best_rms_ew(), m.rms_ew());
    EXPECT_EQ(m.d_true.sum2, 0.0);
    EXPECT_GT(m.ew_traj.sum2, 0.0);  // measured − trajectory's, without a truth
}
