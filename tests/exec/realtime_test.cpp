// Real-time settings (host/realtime.hpp): applied and reported, a refusal said once and the
// run goes on, `required: true` turns a refusal into a start-up error; through a fake RtSystem
// that refuses exactly what the test says (no privileges, nothing changes on the machine).
// Plus the `realtime:` / `supervisor.overrun_budget` configuration keys.
#include <gtest/gtest.h>

#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <thread>

#include <yaml-cpp/yaml.h>

#include "alloc_counter.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/host/realtime.hpp"
#include "ddmr/host/runner.hpp"
#include "ddmr/settings/yaml_reader.hpp"

using namespace ddmr;
using namespace ddmr::host;

namespace {

class FakeRtSystem final : public RtSystem {
public:
    int fifo_rc = 0, affinity_rc = 0, mlock_rc = 0;
    int fifo_calls = 0, other_calls = 0, affinity_calls = 0, lock_calls = 0, unlock_calls = 0;
    int fifo_priority = -1;
    std::vector<int> cpus;
    std::thread::id fifo_thread{};

    int set_fifo_priority(int p) override {
        ++fifo_calls;
        fifo_priority = p;
        fifo_thread = std::this_thread::get_id();
        return fifo_rc;
    }
    int set_other_policy() override {
        ++other_calls;
        return 0;
    }
    int set_affinity(const std::vector<int>& c) override {
        ++affinity_calls;
        cpus = c;
        return affinity_rc;
    }
    int lock_memory() override {
        ++lock_calls;
        return mlock_rc;
    }
    int unlock_memory() override {
        ++unlock_calls;
        return 0;
    }
    int max_fifo_priority() override { return 99; }
    long rtprio_limit() override { return 0; }
    long memlock_limit_kb() override { return 8192; }
    std::string online_cpus() override { return "0-1"; }
    bool preempt_rt() override { return false; }
    std::string kernel_release() override { return "6.1.0-test"; }
};

RealtimeConfig all_settings() {
    RealtimeConfig c;
    c.sched_fifo_priority = 80;
    c.cpu_affinity = {1};
    c.mlockall = true;
    c.prefault_stack_kb = 256;
    return c;
}

const RtSettingReport& setting(const RealtimeReport& r, const std::string& name) {
    for (const RtSettingReport& s : r.settings)
        if (s.name == name) return s;
    static RtSettingReport none;
    ADD_FAILURE() << "no report for " << name;
    return none;
}

AppConfig short_realtime_run() {
    AppConfig c;
    c.realtime = true;
    c.duration_s = 0.02;  // 20 cycles at 1 kHz of real time
    c.telemetry = false;
    c.rt = all_settings();
    return c;
}

}  // namespace

TEST(RealtimeSettings, AllGrantedAreAppliedOnTheCycleThreadAndReported) {
    FakeRtSystem sys;
    std::thread::id body_thread{};
    int reports = 0;
    const CycleThreadResult r = run_on_cycle_thread(
        all_settings(), sys, [&] { body_thread = std::this_thread::get_id(); },
        [&](const RealtimeReport&) { ++reports; });
    ASSERT_TRUE(r.ran) << r.error;
    EXPECT_EQ(reports, 1);
    EXPECT_NE(body_thread, std::this_thread::get_id()) << "the loop must run on its own thread";
    EXPECT_EQ(sys.fifo_thread, body_thread) << "SCHED_FIFO is for the cycle thread only";
    EXPECT_EQ(sys.fifo_priority, 80);
    EXPECT_EQ(sys.cpus, std::vector<int>{1});
    EXPECT_EQ(sys.lock_calls, 1);
    EXPECT_EQ(sys.unlock_calls, 1);  // undone after the loop
    EXPECT_EQ(sys.other_calls, 1);   // back to SCHED_OTHER before the thread ends
    EXPECT_FALSE(r.report.any_refused());
    for (const char* n : {"sched_fifo_priority", "cpu_affinity", "mlockall", "prefault_stack_kb"})
        EXPECT_EQ(setting(r.report, n).status, RtStatus::applied) << n;
    const std::string text = r.report.format();
    EXPECT_NE(text.find("SCHED_FIFO 80"), std::string::npos) << text;
    EXPECT_NE(text.find("256 KiB"), std::string::npos) << text;
    EXPECT_NE(text.find("not PREEMPT_RT"), std::string::npos) << text;
}

TEST(RealtimeSettings, NothingRequestedTouchesNothing) {
    FakeRtSystem sys;
    bool ran = false;
    const CycleThreadResult r = run_on_cycle_thread({}, sys, [&] { ran = true; });
    EXPECT_TRUE(ran);
    EXPECT_EQ(sys.fifo_calls + sys.affinity_calls + sys.lock_calls + sys.unlock_calls + sys.other_calls, 0);
    for (const RtSettingReport& s : r.report.settings) EXPECT_EQ(s.status, RtStatus::not_requested) << s.name;
}

TEST(RealtimeSettings, RefusedSchedFifoIsSaidWithTheReasonAndTheRunGoesOn) {
    FakeRtSystem sys;
    sys.fifo_rc = EPERM;  // no CAP_SYS_NICE, RLIMIT_RTPRIO 0
    bool ran = false;
    int reports = 0;
    std::string said;
    const CycleThreadResult r = run_on_cycle_thread(
        all_settings(), sys, [&] { ran = true; },
        [&](const RealtimeReport& rep) {
            ++reports;
            said = rep.refusals();
        });
    EXPECT_TRUE(ran);
    EXPECT_TRUE(r.ran);
    EXPECT_EQ(reports, 1);
    const RtSettingReport& f = setting(r.report, "sched_fifo_priority");
    EXPECT_EQ(f.status, RtStatus::refused);
    EXPECT_NE(f.detail.find("EPERM"), std::string::npos) << f.detail;
    EXPECT_NE(f.detail.find("CAP_SYS_NICE"), std::string::npos) << f.detail;
    EXPECT_NE(f.detail.find("SCHED_OTHER"), std::string::npos) << f.detail;
    EXPECT_NE(said.find("sched_fifo_priority"), std::string::npos) << said;
    EXPECT_EQ(sys.other_calls, 0) << "nothing to restore when SCHED_FIFO was refused";
    // The others still applied.
    EXPECT_EQ(setting(r.report, "mlockall").status, RtStatus::applied);
    EXPECT_EQ(setting(r.report, "cpu_affinity").status, RtStatus::applied);
}

TEST(RealtimeSettings, RefusedMlockallAndAffinityNameTheirLimits) {
    FakeRtSystem sys;
    sys.mlock_rc = ENOMEM;
    sys.affinity_rc = EINVAL;
    const CycleThreadResult r = run_on_cycle_thread(all_settings(), sys, [] {});
    EXPECT_TRUE(r.ran);
    const RtSettingReport& m = setting(r.report, "mlockall");
    EXPECT_EQ(m.status, RtStatus::refused);
    EXPECT_NE(m.detail.find("RLIMIT_MEMLOCK"), std::string::npos) << m.detail;
    EXPECT_NE(m.detail.find("8192 KiB"), std::string::npos) << m.detail;
    EXPECT_EQ(sys.unlock_calls, 0);
    const RtSettingReport& a = setting(r.report, "cpu_affinity");
    EXPECT_EQ(a.status, RtStatus::refused);
    EXPECT_NE(a.detail.find("online CPUs are 0-1"), std::string::npos) << a.detail;
}

TEST(RealtimeSettings, RequiredTurnsARefusalIntoAnErrorAndNoCycleRuns) {
    FakeRtSystem sys;
    sys.fifo_rc = EPERM;
    RealtimeConfig c = all_settings();
    c.required = true;
    bool ran = false;
    const CycleThreadResult r = run_on_cycle_thread(c, sys, [&] { ran = true; });
    EXPECT_FALSE(ran);
    EXPECT_FALSE(r.ran);
    EXPECT_NE(r.error.find("required"), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("sched_fifo_priority"), std::string::npos) << r.error;
    EXPECT_EQ(sys.unlock_calls, 1) << "the memory lock is undone on the error path too";
}

TEST(RealtimeSettings, PrefaultTouchesTheStackWithoutAllocating) {
    ASSERT_TRUE(test::alloc_counter_active());
    RealtimeConfig c;
    c.prefault_stack_kb = 4096;  // 4 MiB: the cycle thread's stack is made big enough
    FakeRtSystem sys;
    const CycleThreadResult r = run_on_cycle_thread(c, sys, [] {
        const std::uint64_t a0 = test::allocations_this_thread();
        prefault_stack(64 * 1024);
        EXPECT_EQ(test::allocations_this_thread() - a0, 0u);
    });
    EXPECT_TRUE(r.ran);
    EXPECT_EQ(setting(r.report, "prefault_stack_kb").status, RtStatus::applied);
}

// Through `ddmr run`'s runner: real-time loop (20 cycles) with the refusal injected.
TEST(RealtimeRun, RefusalIsWarnedOnceInTheSummaryAndTheRunCompletes) {
    FakeRtSystem sys;
    sys.fifo_rc = EPERM;
    RunHooks hooks;
    hooks.rt_system = &sys;
    hooks.allocations_this_thread = &test::allocations_this_thread;
    std::vector<std::string> warnings;
    hooks.warn = [&](const std::string& w) { warnings.push_back(w); };
    const AppConfig cfg = short_realtime_run();
    const RunResult res = run(cfg, hooks);
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("sched_fifo_priority"), std::string::npos) << warnings[0];
    EXPECT_GT(res.exec.cycles, 0u);
    EXPECT_EQ(res.cycle_allocations, 0u) << "timing enabled, on the cycle thread";
    ASSERT_TRUE(res.timing);
    EXPECT_EQ(res.timing->wake_latency.count(), res.exec.cycles);
    EXPECT_EQ(res.timing->compute.count(), res.exec.cycles);
    EXPECT_EQ(res.timing->io.count(), res.exec.cycles);
    const std::string summary = format_summary(cfg, res);
    EXPECT_NE(summary.find("sched_fifo_priority"), std::string::npos) << summary;
    EXPECT_NE(summary.find("NOT PERMITTED"), std::string::npos) << summary;
    EXPECT_NE(summary.find("wake-up latency"), std::string::npos) << summary;
    EXPECT_NE(summary.find("I/O time"), std::string::npos) << summary;
    EXPECT_NE(summary.find("lateness                mean"), std::string::npos) << "the line hil-run parses";
}

TEST(RealtimeRun, RequiredRefusalIsAStartUpErrorBeforeAnyCycle) {
    FakeRtSystem sys;
    sys.mlock_rc = EPERM;
    RunHooks hooks;
    hooks.rt_system = &sys;
    int warnings = 0;
    hooks.warn = [&](const std::string&) { ++warnings; };
    AppConfig cfg = short_realtime_run();
    cfg.rt.required = true;
    try {
        (void)run(cfg, hooks);
        FAIL() << "expected a start-up error";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("mlockall"), std::string::npos) << e.what();
    }
    EXPECT_EQ(warnings, 0) << "said once: by the error, not also as a warning";
    EXPECT_EQ(sys.fifo_calls, 1);  // applied on the thread, then the loop was refused
}

TEST(RealtimeRun, LockStepRunsDoNotApplyTheSettings) {
    FakeRtSystem sys;
    RunHooks hooks;
    hooks.rt_system = &sys;
    AppConfig cfg = short_realtime_run();
    cfg.realtime = false;
    const RunResult res = run(cfg, hooks);
    EXPECT_EQ(sys.fifo_calls + sys.lock_calls + sys.affinity_calls, 0);
    EXPECT_FALSE(res.timing);
    EXPECT_NE(format_summary(cfg, res).find("not applied: lock-step run"), std::string::npos);
}

// ---- configuration ----
namespace {
AppConfig parse(const std::string& yaml) { return parse_app_config(YAML::Load(yaml), "test.yaml"); }
std::string error_of(const std::string& yaml) {
    try {
        parse(yaml);
    } catch (const ddmr::settings::ConfigError& e) {
        return e.what();
    }
    return "";
}
}  // namespace

TEST(RealtimeConfigKeys, DefaultsRequestNothingAndNoBudget) {
    const AppConfig c = parse("{}");
    EXPECT_FALSE(c.rt.any());
    EXPECT_FALSE(c.rt.required);
    EXPECT_EQ(c.overrun_budget, -1);
}

TEST(RealtimeConfigKeys, EveryKeyIsRead) {
    const AppConfig c = parse(
        "realtime: {sched_fifo_priority: 80, cpu_affinity: [1, 0], mlockall: true, prefault_stack_kb: 512, required: "
        "true}\n"
        "supervisor: {overrun_budget: 5}\n");
    EXPECT_EQ(c.rt.sched_fifo_priority, 80);
    EXPECT_EQ(c.rt.cpu_affinity, (std::vector<int>{1, 0}));
    EXPECT_TRUE(c.rt.mlockall);
    EXPECT_EQ(c.rt.prefault_stack_kb, 512);
    EXPECT_TRUE(c.rt.required);
    EXPECT_EQ(c.overrun_budget, 5);
    EXPECT_EQ(parse("realtime: {cpu_affinity: 1}").rt.cpu_affinity, std::vector<int>{1});
    EXPECT_TRUE(parse("realtime: {cpu_affinity: []}").rt.cpu_affinity.empty());
}

TEST(RealtimeConfigKeys, BadValuesNameTheKeyAndTheRange) {
    EXPECT_NE(error_of("realtime: {sched_fifo_priority: 100}").find("realtime.sched_fifo_priority"), std::string::npos);
    EXPECT_NE(error_of("realtime: {sched_fifo_priority: 100}").find("[0, 99]"), std::string::npos);
    EXPECT_NE(error_of("realtime: {cpu_affinity: [0, 1.5]}").find("realtime.cpu_affinity"), std::string::npos);
    EXPECT_NE(error_of("realtime: {cpu_affinity: [2000]}").find("realtime.cpu_affinity"), std::string::npos);
    EXPECT_NE(error_of("realtime: {cpu_affinity: {a: 1}}").find("realtime.cpu_affinity"), std::string::npos);
    EXPECT_NE(error_of("realtime: {prefault_stack_kb: -1}").find("realtime.prefault_stack_kb"), std::string::npos);
    EXPECT_NE(error_of("realtime: {priority: 80}").find("realtime.priority"), std::string::npos);  // unknown key
    EXPECT_NE(error_of("supervisor: {overrun_budget: -2}").find("supervisor.overrun_budget"), std::string::npos);
}

namespace {
class RefusingDrives final : public hal::WheelDrives {
public:
    int* stops;
    explicit RefusingDrives(int* s) : stops(s) {}
    hal::StartResult start() override {
        hal::StartResult r;
        std::snprintf(r.message, sizeof r.message, "right drive: no heartbeat");
        return r;
    }
    hal::LinkStatus read(std::int64_t, hal::DriveFeedback&) noexcept override { return {}; }
    void write(std::int64_t, const hal::TorqueCommand&) noexcept override {}
    hal::StopResult stop() noexcept override {
        ++*stops;
        return {};
    }
};
}  // namespace

namespace {
// Drives of a robot that stands still (valid, fresh feedback, zero speed), counting what the run
// did with them into the test's own variables (the run destroys its backend before it returns):
// the stop() calls, the last torque written. `confirm`: stop() confirmed by both, or not (the
// left one "stayed in closed loop", 3 sends refused, 0.5 s spent).
struct StandingDrives final : hal::WheelDrives {
    int* stops;
    hal::TorqueCommand* last;
    bool confirm;
    std::uint32_t seq = 0;
    StandingDrives(int* s, hal::TorqueCommand* l, bool c) : stops(s), last(l), confirm(c) {}
    hal::StartResult start() override {
        hal::StartResult r;
        r.ok = true;
        return r;
    }
    hal::LinkStatus read(std::int64_t, hal::DriveFeedback& fb) noexcept override {
        ++seq;
        for (auto& w : fb.wheel) {
            w = hal::WheelFeedback{};
            w.valid = true;
            w.sequence = seq;
        }
        return {};
    }
    void write(std::int64_t, const hal::TorqueCommand& c) noexcept override {
        if (last != nullptr) *last = c;
    }
    hal::StopResult stop() noexcept override {
        ++*stops;
        hal::StopResult r;
        if (confirm) {
            r.confirmed = r.wheel_confirmed[0] = r.wheel_confirmed[1] = true;
            return r;
        }
        r.wheel_confirmed[0] = true;
        r.frames_refused = 3;
        r.elapsed_ns = 500'000'000;
        std::snprintf(r.message, sizeof r.message, "left wheel (node 1) still in state 8 (closed_loop_control)");
        return r;
    }
};
}  // namespace

// Drives that do not confirm the stop (a left axis that stays in closed loop): the runner keeps
// the StopResult, the summary says NOT CONFIRMED with the drive's words, and the supervisor is
// not marked safe.
TEST(RealtimeRun, AStopTheDrivesDidNotConfirmIsInTheSummaryAndLeavesTheSupervisorUnsafe) {
    FakeRtSystem sys;
    int stops = 0;
    RunHooks hooks;
    hooks.rt_system = &sys;
    hooks.make_can_backend = [&](const AppConfig&) -> std::unique_ptr<hal::WheelDrives> {
        return std::make_unique<StandingDrives>(&stops, nullptr, false);
    };
    AppConfig cfg = short_realtime_run();
    cfg.backend = "can";
    const RunResult res = run(cfg, hooks);
    EXPECT_EQ(stops, 1);
    ASSERT_TRUE(res.stop_ran);
    EXPECT_FALSE(res.stop.confirmed);
    EXPECT_NE(res.supervisor.state(), fw::SupervisorState::safe);
    const std::string summary = format_summary(cfg, res);
    EXPECT_NE(
        summary.find("  drives stop: NOT CONFIRMED: left wheel (node 1) still in state 8 (closed_loop_control) after "
                     "500 ms; 3 frame sends refused by the bus (TX queue full), retried\n"),
        std::string::npos)
        << summary;
}

// The drives are started on the cycle thread, right before the first cycle: a failure there is
// still the start-up error it always was (exit code 1), and nothing is stopped that never started.
TEST(RealtimeRun, BackendStartFailureOnTheCycleThreadIsAStartUpError) {
    FakeRtSystem sys;
    int stops = 0;
    RunHooks hooks;
    hooks.rt_system = &sys;
    hooks.make_can_backend = [&](const AppConfig&) -> std::unique_ptr<hal::WheelDrives> {
        return std::make_unique<RefusingDrives>(&stops);
    };
    AppConfig cfg = short_realtime_run();
    cfg.backend = "can";
    try {
        (void)run(cfg, hooks);
        FAIL() << "expected a start-up error";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("backend start-up failed: right drive: no heartbeat"), std::string::npos)
            << e.what();
    }
    EXPECT_EQ(sys.fifo_calls, 1) << "the cycle thread was set up before the drives started";
    EXPECT_EQ(stops, 0);
}

// Real drives stamp their samples on CLOCK_MONOTONIC: on the lock-step clock the ages would be
// minus the uptime and no feedback timeout could fire. A configuration error, before the
// backend is made or any output written.
TEST(RealtimeRun, ACanBackendOnTheLockStepClockIsAConfigError) {
    int made = 0;
    RunHooks hooks;
    hooks.make_can_backend = [&](const AppConfig&) -> std::unique_ptr<hal::WheelDrives> {
        ++made;
        return nullptr;
    };
    AppConfig cfg;
    cfg.source = "lockstep-can.yaml";
    cfg.backend = "can";
    cfg.realtime = false;
    cfg.duration_s = 0.01;
    cfg.out_dir = (std::filesystem::path(::testing::TempDir()) / "ddmr_lockstep_can").string();
    std::filesystem::remove_all(cfg.out_dir);
    try {
        (void)run(cfg, hooks);
        FAIL() << "a lock-step run with backend can was accepted";
    } catch (const ddmr::settings::ConfigError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("lockstep-can.yaml: loop.realtime is false but backend is can"), std::string::npos) << m;
    }
    EXPECT_EQ(made, 0) << "the backend was made";
    EXPECT_FALSE(std::filesystem::exists(cfg.out_dir)) << "output written";
}

// A parsed `backend: can` configuration runs its reference through the time scaling: started
// from rest relative to the robot's pose, the duration's end a decelerating stop held, then safe
// and the drives' stop; a robot off the reference's start is refused before the backend is made.
TEST(RealtimeRun, ARealBackendStartsFromRestAndStopsAlongThePathAtTheDurationsEnd) {
    FakeRtSystem sys;
    int stops = 0;
    hal::TorqueCommand last{};
    last.torque_nm[0] = last.torque_nm[1] = 1.0;  // not what the run writes last
    StandingDrives* made = nullptr;
    RunHooks hooks;
    hooks.rt_system = &sys;
    hooks.make_can_backend = [&](const AppConfig&) -> std::unique_ptr<hal::WheelDrives> {
        auto d = std::make_unique<StandingDrives>(&stops, &last, true);
        made = d.get();  // compared with nullptr only: the run destroys it
        return d;
    };
    AppConfig cfg = parse(
        "backend: can\nloop: {realtime: true, duration_s: 0.2}\noutput: {telemetry: false}\n"
        "initial_pose: {x_m: 1, y_m: 2, theta_rad: 0.5}\ntrajectory: {type: line}\n"
        "reference: {relative_to_start: true}\nsupervisor: {stop_hold_s: 0.05}\n");
    const RunResult res = run(cfg, hooks);
    ASSERT_NE(made, nullptr);
    EXPECT_TRUE(res.exec.stopped_at_duration_end);
    EXPECT_EQ(res.state, fw::SupervisorState::safe);
    EXPECT_EQ(res.fault, fw::FaultReason::duration_end);
    EXPECT_GT(res.exec.cycles, 200u + 50u);  // the stop and the 50 ms hold ran after the duration
    EXPECT_EQ(last.torque_nm[0], 0.0);       // the cycle that went safe wrote zero torque
    EXPECT_EQ(last.torque_nm[1], 0.0);
    EXPECT_EQ(stops, 1);
    EXPECT_NE(res.reference_note.find("starts from rest"), std::string::npos) << res.reference_note;
    EXPECT_NE(format_summary(cfg, res).find("reason duration_end"), std::string::npos);

    // The same robot 5 m from the paper circle's start (at the origin, stated: left out, the start
    // pose would be the reference's own with the arming check on): refused, nothing made.
    made = nullptr;
    cfg = parse(
        "backend: can\nloop: {realtime: true, duration_s: 0.2}\noutput: {telemetry: false}\n"
        "initial_pose: {x_m: 0, y_m: 0, theta_rad: 0}\n");
    try {
        (void)run(cfg, hooks);
        FAIL() << "armed 5 m off the reference's start";
    } catch (const ddmr::settings::ConfigError& e) {
        EXPECT_NE(std::string(e.what()).find("refusing to arm"), std::string::npos) << e.what();
    }
    EXPECT_EQ(made, nullptr);
    EXPECT_EQ(stops, 1);
}
