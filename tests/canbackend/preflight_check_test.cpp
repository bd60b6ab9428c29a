// The preflight's judging (ddmr/drivers/preflight_check.hpp, `ddmr check`) on scripted buses:
// ODrive CAN Simple heartbeats written by hand (docs/can-protocols.md §1: axis error u32 LE,
// axis state u8; 0x800 WATCHDOG_TIMER_EXPIRED on 0.5), a listener with a manual clock, and the
// rows each situation must produce: a missing node, a wrong rate, a stranger, a drive error, a
// lost frame, the witness of a wheel held off, the direction, a host-loss reaction on time, early,
// late or absent. The same listener and rows `ddmr check` prints over a real socket.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <deque>
#include <iterator>
#include <string>

#include "ddmr/can/listener.hpp"
#include "ddmr/drivers/preflight_check.hpp"
#include "ddmr/odrive/descriptor.hpp"

namespace {

using ddmr::can::CanFrame;
using ddmr::can::ListenResult;
namespace pf = ddmr::drivers::preflight;
using pf::CheckTable;
using pf::Heard;
using pf::Verdict;

constexpr std::int64_t kMs = 1'000'000;  // [ns]

// Frames in time order, each returned once the listener's clock reaches its stamp; waiting
// moves the clock to the deadline. Counters and drops are set by the test.
class ScriptedListener : public ddmr::can::CanListener {
public:
    // Kept in time order (stable: frames of one instant in the order given).
    void at(std::int64_t t_ns, CanFrame f) {
        f.timestamp_ns = t_ns;
        auto it = frames_.end();
        while (it != frames_.begin() && std::prev(it)->timestamp_ns > t_ns) --it;
        frames_.insert(it, f);
    }
    ListenResult next(std::int64_t deadline_ns, CanFrame& out) override {
        const std::int64_t until = std::max(deadline_ns, now_);
        if (!frames_.empty() && frames_.front().timestamp_ns <= until) {
            out = frames_.front();
            frames_.pop_front();
            now_ = std::max(now_, out.timestamp_ns);
            return ListenResult::frame;
        }
        now_ = until;
        return ListenResult::none;
    }
    std::int64_t now_ns() override { return now_; }
    ddmr::can::LinkState state() const override { return ddmr::can::LinkState::error_active; }
    const ddmr::can::BusCounters& counters() const override { return counters_; }
    int tec() const override { return -1; }
    int rec() const override { return -1; }
    std::uint32_t dropped() const override { return dropped_; }

    ddmr::can::BusCounters counters_{};
    std::uint32_t dropped_ = 0;
    std::size_t left() const { return frames_.size(); }

private:
    std::deque<CanFrame> frames_;
    std::int64_t now_ = 0;
};

// ODrive 0.5 heartbeat of `node`: axis error (LE), axis state, three flag bytes 0.
CanFrame heartbeat(int node, std::uint32_t axis_error, std::uint8_t state) {
    CanFrame f;
    f.id = (static_cast<std::uint32_t>(node) << 5) | 0x001u;
    f.dlc = 8;
    f.data[0] = static_cast<std::uint8_t>(axis_error);
    f.data[1] = static_cast<std::uint8_t>(axis_error >> 8);
    f.data[2] = static_cast<std::uint8_t>(axis_error >> 16);
    f.data[3] = static_cast<std::uint8_t>(axis_error >> 24);
    f.data[4] = state;
    return f;
}
constexpr std::uint8_t kIdle = 1, kClosedLoop = 8;
constexpr std::uint32_t kWatchdog = 0x800, kMotorFailed = 0x40;

struct Rig {
    ddmr::drivers::CanBackendConfig cfg;
    const ddmr::drivers::PreflightProtocol* p = nullptr;
    ddmr::drivers::PreflightExpect e;
    ScriptedListener bus;
    explicit Rig(bool watchdog = true) {
        ddmr::odrive::OdriveCanSettings s;  // nodes 0 (right) and 1 (left), heartbeats at 10 Hz
        s.odrive.watchdog_enabled = watchdog;
        s.odrive.watchdog_timeout_s = 0.25;
        cfg = ddmr::odrive::odrive_can_config(s);
        cfg.interface = "vcan0";
        p = ddmr::odrive::kProtocol.preflight;
        e = p->expect(cfg);
    }
    // Heartbeats of `node` every `period_ms` from t0 to t1 (ms), in state `state`.
    void beats(int node, int period_ms, int t0_ms, int t1_ms, std::uint8_t state = kIdle, std::uint32_t err = 0) {
        for (int t = t0_ms; t < t1_ms; t += period_ms) bus.at(t * kMs, heartbeat(node, err, state));
    }
    CheckTable listen(double window_s = 2.0, bool enable = true) {
        Heard h;
        h.witness = false;
        pf::drain(bus, static_cast<std::int64_t>(window_s * 1e9), h, *p, cfg);
        pf::ListenFacts facts;
        facts.window_s = window_s;
        facts.link_virtual = true;
        facts.budget.bitrate_bit_s = 1e6;
        facts.budget.limit = 0.7;
        facts.enable_follows = enable;
        CheckTable t;
        pf::judge_listen(h, e, *p, cfg, bus, facts, t);
        return t;
    }
};

// Both drives' heartbeats, node 1 a nanosecond after node 0.
void two_drives(Rig& r, int period_ms0, int period_ms1, int t1_ms) {
    for (int t = 0; t < t1_ms; ++t) {
        if (t % period_ms0 == 0) r.bus.at(t * kMs, heartbeat(0, 0, kIdle));
        if (t % period_ms1 == 0) r.bus.at(t * kMs + 1, heartbeat(1, 0, kIdle));
    }
}

Verdict verdict(const CheckTable& t, const std::string& item) {
    const CheckTable::Row* r = t.find(item);
    EXPECT_NE(r, nullptr) << "no row '" << item << "'";
    return r != nullptr ? r->verdict : Verdict::note;
}
std::string found(const CheckTable& t, const std::string& item) {
    const CheckTable::Row* r = t.find(item);
    return r != nullptr ? r->found : std::string("<no row " + item + ">");
}

TEST(PreflightListen, TwoIdleDrivesAtTheirRateMatchTheConfiguration) {
    Rig r;
    two_drives(r, 100, 100, 2000);
    const CheckTable t = r.listen();
    EXPECT_EQ(t.failures(), 0);
    EXPECT_EQ(verdict(t, "node 0 (right)"), Verdict::ok);
    EXPECT_EQ(found(t, "node 0 (right) heartbeat"), "10.0 Hz");
    EXPECT_EQ(found(t, "node 1 (left) state"), "idle");
    EXPECT_EQ(verdict(t, "ODrive watchdog"), Verdict::ok);
    EXPECT_EQ(found(t, "listener (this check's socket)"), "none lost");
    // Listen only: the watchdog is configured but not tested, a note.
    Rig q;
    two_drives(q, 100, 100, 2000);
    EXPECT_EQ(verdict(q.listen(2.0, false), "ODrive watchdog"), Verdict::note);
}

TEST(PreflightListen, AMissingNodeAWrongRateAndAStrangerAreEachAFailRow) {
    Rig r;
    r.beats(0, 200, 0, 2000);  // 5 Hz where 10 are configured; node 1 silent
    CheckTable t = r.listen();
    EXPECT_EQ(verdict(t, "node 0 (right) heartbeat"), Verdict::fail);
    EXPECT_EQ(found(t, "node 0 (right) heartbeat"), "5.0 Hz");
    EXPECT_EQ(verdict(t, "node 1 (left)"), Verdict::fail);
    EXPECT_NE(found(t, "node 1 (left)").find("not heard in 2.0 s"), std::string::npos);
    EXPECT_EQ(t.failures(), 2);

    Rig s;
    two_drives(s, 100, 100, 2000);
    s.bus.at(2500 * kMs, heartbeat(5, 0, kIdle));  // after the window: not this phase's
    s.beats(7, 100, 50, 1050);
    const CheckTable u = s.listen();
    EXPECT_EQ(verdict(u, "node 7"), Verdict::fail);
    EXPECT_EQ(u.find("node 5"), nullptr);
    EXPECT_EQ(s.bus.left(), 1u);  // drain stopped at its deadline
}

TEST(PreflightListen, ADriveErrorALostFrameAndAnUnconfiguredWatchdogFail) {
    Rig r(/*watchdog=*/false);
    r.beats(0, 100, 0, 2000, kIdle, kMotorFailed);
    r.beats(1, 100, 1, 2000);
    r.bus.dropped_ = 3;
    const CheckTable t = r.listen();
    EXPECT_EQ(verdict(t, "node 0 (right) error"), Verdict::fail);
    EXPECT_EQ(found(t, "node 0 (right) error"), "drive error 0x40");
    EXPECT_EQ(verdict(t, "node 1 (left) error"), Verdict::ok);
    EXPECT_EQ(verdict(t, "listener (this check's socket)"), Verdict::fail);
    EXPECT_EQ(verdict(t, "ODrive watchdog"), Verdict::fail);
    EXPECT_EQ(t.failures(), 3);
}

TEST(PreflightListen, ADriveNotIdleWhileNothingIsSentFails) {
    Rig r;
    r.beats(0, 100, 0, 2000, kClosedLoop);
    r.beats(1, 100, 1, 2000);
    const CheckTable t = r.listen();
    EXPECT_EQ(verdict(t, "node 0 (right) state"), Verdict::fail);
    EXPECT_EQ(found(t, "node 0 (right) state"), "closed_loop_control");
    EXPECT_EQ(t.failures(), 1);
}

TEST(PreflightEnable, TheWitnessSeesAWheelHeldOffThatReportsTorqueControl) {
    Rig r;
    Heard during;  // right enabled, left held off
    const bool on[2] = {true, false};
    during.take(*r.p, r.cfg, heartbeat(0, 0, kClosedLoop));
    during.take(*r.p, r.cfg, heartbeat(1, 0, kIdle));
    CheckTable ok;
    pf::judge_witness(during, on, "[right] ", ok);
    EXPECT_EQ(ok.failures(), 0);
    during.take(*r.p, r.cfg, heartbeat(1, 0, kClosedLoop));
    CheckTable bad;
    pf::judge_witness(during, on, "[right] ", bad);
    EXPECT_EQ(verdict(bad, "[right] left (held disabled)"), Verdict::fail);
    EXPECT_NE(found(bad, "[right] left (held disabled)").find("ENABLED while the other wheel was"), std::string::npos);
    Heard nothing;
    CheckTable none;
    pf::judge_witness(nothing, on, "", none);
    EXPECT_EQ(verdict(none, "right (enabled)"), Verdict::fail);
    EXPECT_NE(found(none, "left (held disabled)").find("no report of its state"), std::string::npos);
}

TEST(PreflightEnable, DirectionForwardBackwardAndTooLittle) {
    const bool right[2] = {true, false};
    CheckTable t;
    const double fwd[2] = {0.62, -9.0};  // the left is not judged (held off)
    pf::judge_direction(fwd, right, 0.5, "", t);
    ASSERT_EQ(t.rows.size(), 1u);
    EXPECT_EQ(verdict(t, "direction right"), Verdict::ok);
    const bool both[2] = {true, true};
    CheckTable u;
    const double mixed[2] = {-0.7, 0.2};
    pf::judge_direction(mixed, both, 0.5, "[both] ", u);
    EXPECT_NE(found(u, "[both] direction right").find("NEGATIVE"), std::string::npos);
    EXPECT_NE(found(u, "[both] direction left").find("not turned far enough"), std::string::npos);
    EXPECT_EQ(u.failures(), 2);
}

// The host goes silent at t = 1 s; the right drive's watchdog (0.25 s) reports on its heartbeat.
CheckTable host_loss_after(int report_ms, bool idle = true, bool report = true) {
    Rig r;
    const bool on[2] = {true, false};
    const auto tested = pf::tested_nodes(r.e, on);
    EXPECT_EQ(tested.size(), 1u);
    const std::int64_t last_write = 1000 * kMs;
    if (report) r.bus.at(last_write + report_ms * kMs, heartbeat(0, kWatchdog, idle ? kIdle : kClosedLoop));
    const std::int64_t deadline =
        last_write + static_cast<std::int64_t>((0.25 + pf::host_loss_slack_s(r.e) + 0.5) * 1e9);
    std::atomic<bool> stop{false};
    const Heard silent = pf::listen_for_host_loss(r.bus, deadline, tested, *r.p, r.cfg, stop);
    CheckTable t;
    pf::judge_host_loss(Heard{}, silent, last_write, r.e, tested, "", t);
    return t;
}

TEST(PreflightEnable, HostLossOnTimeEarlyLateNotIdleOrAbsent) {
    EXPECT_EQ(found(host_loss_after(260), "node 0 (right) host loss"), "after 0.260 s (torque off)");
    EXPECT_EQ(host_loss_after(260).failures(), 0);
    EXPECT_NE(found(host_loss_after(100), "node 0 (right) host loss").find("earlier than configured"),
              std::string::npos);
    EXPECT_NE(found(host_loss_after(600), "node 0 (right) host loss").find("later than configured"), std::string::npos);
    EXPECT_NE(found(host_loss_after(260, /*idle=*/false), "node 0 (right) host loss").find("still not idle"),
              std::string::npos);
    EXPECT_NE(found(host_loss_after(0, true, /*report=*/false), "node 0 (right) host loss").find("no reaction"),
              std::string::npos);
    for (const CheckTable& t :
         {host_loss_after(100), host_loss_after(600), host_loss_after(260, false), host_loss_after(0, true, false)})
        EXPECT_EQ(t.failures(), 1);
}

TEST(PreflightEnable, DrainQueuedTakesWhatIsAlreadyThereAndNoMore) {
    Rig r;
    r.bus.at(0, heartbeat(0, 0, kIdle));
    r.bus.at(0, heartbeat(1, 0, kIdle));
    r.bus.at(5 * kMs, heartbeat(0, 0, kIdle));
    Heard h;
    pf::drain_queued(r.bus, h, *r.p, r.cfg);
    EXPECT_EQ(h.frames, 2u);
    EXPECT_EQ(r.bus.left(), 1u);
}

}  // namespace
