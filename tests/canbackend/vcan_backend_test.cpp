// make_can_wheel_drives end to end on a real CAN stack (vcan): a peer thread plays two ODrive
// axes (CAN Simple, via the protocol codecs) on its own socket; the backend starts them, runs
// 1 kHz cycles and stops them. Skipped without AF_CAN; run with
//   tests/hil/can-run -- build/tests/canbackend/canbackend_vcan_test
#include <gtest/gtest.h>
#include <linux/can.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <thread>

#include "alloc_counter.hpp"
#include "ddmr/drivers/can_backend.hpp"
#include "ddmr/linux/monotonic_clock.hpp"
#include "ddmr/odrive/descriptor.hpp"
#include "ddmr/odrive/odrive_wheel_drives.hpp"
#include "ddmr/odrive/protocol.hpp"
#include "ddmr/socketcan/socketcan_bus.hpp"

using namespace ddmr;

namespace {

std::string iface() {
    const char* e = std::getenv("CAN_RUN_IFACE");
    return e != nullptr && *e != '\0' ? e : "vcan0";
}
bool have_can_stack() {
    const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) return false;
    ::close(fd);
    return true;
}

// Two simulated axes: idle until asked for closed loop; then heartbeat every 10 ms, encoder
// estimates every 1 ms (position integrates the commanded torque, crudely).
struct PeerDrives {
    std::atomic<bool> quit{false};
    std::atomic<int> closed_loop_requests{0};
    std::atomic<int> idle_requests{0};
    std::atomic<int> torque_frames{0};
    std::atomic<int> ticks{0};         // loop passes (a starved peer shows few)
    std::atomic<int> send_refused{0};  // sends the socket refused (ENOBUFS / EAGAIN / error)
    std::atomic<float> last_torque_nm[2] = {0.0f, 0.0f};
    std::thread th;

    void run() {
        std::vector<std::uint32_t> ids;
        for (std::uint8_t n : {0, 1})
            for (odrive::Cmd c : {odrive::Cmd::set_axis_state, odrive::Cmd::set_controller_mode,
                                  odrive::Cmd::set_input_torque, odrive::Cmd::clear_errors, odrive::Cmd::estop})
                ids.push_back(odrive::make_id(n, c));
        // No kernel stamps (the peer does not need them), and received in batches of at most 32
        // per pass: like a real drive, the peer sends its periodic messages every tick however
        // many commands wait. (Seen in UML on a loaded host: a frame-at-a-time drain with a clock
        // read per frame cost more than the 1 ms the host takes to send the next one, and the
        // peer made 60 passes in 24 s.)
        socketcan::SocketCanBus bus(iface(), ids, socketcan::RxTimestamps::none);
        std::uint8_t state[2] = {1, 1};
        float pos[2] = {0.0f, 0.0f};
        int tick = 0;
        linux_clock::MonotonicClock clk;
        std::int64_t next = clk.now_ns();
        while (!quit.load()) {
            next += 1'000'000;  // 1 kHz, paced on the clock (a late wake-up catches up)
            clk.wait_until(next);
            can::CanFrame batch[can::kBatchFrames];
            can::RecvResult end = can::RecvResult::empty;
            const std::size_t got = bus.receive_batch(batch, can::kBatchFrames, end);
            for (std::size_t k = 0; k < got; ++k) {
                const can::CanFrame& f = batch[k];
                const int a = odrive::node_of(f.id);
                if (a > 1) continue;
                if (auto s = odrive::decode_set_axis_state(f); s.ok()) {
                    state[a] = static_cast<std::uint8_t>(s.value);
                    if (s.value == odrive::AxisState::closed_loop_control) ++closed_loop_requests;
                    if (s.value == odrive::AxisState::idle) ++idle_requests;
                } else if (auto t = odrive::decode_set_input_torque(f); t.ok()) {
                    last_torque_nm[a] = t.value;
                    ++torque_frames;
                    pos[a] += t.value * 0.001f;
                }
            }
            for (std::uint8_t a = 0; a < 2; ++a) {
                if (state[a] == 8 && bus.send(odrive::encode_encoder_estimates(a, pos[a], 0.0f)) != can::SendResult::ok)
                    ++send_refused;
                if (tick % 10 == 0) {
                    odrive::Heartbeat hb;
                    hb.axis_state = state[a];
                    if (bus.send(odrive::encode_heartbeat(a, hb, odrive::Firmware::v0_5)) != can::SendResult::ok)
                        ++send_refused;
                }
            }
            ++tick;
            ++ticks;
        }
    }
    void start() {
        th = std::thread([this] { run(); });
    }
    void join() {
        quit = true;
        if (th.joinable()) th.join();
    }
};

}  // namespace

TEST(VcanBackend, OdrivePairStartsRunsAndStops) {
    if (!have_can_stack()) GTEST_SKIP() << "no AF_CAN on this kernel (run via can-run)";
    odrive::OdriveCanSettings o;
    o.wheel[0] = {0, +1, 2.0, 0};
    o.wheel[1] = {1, -1, 2.0, 0};
    o.odrive.heartbeat_rate_hz = 100.0;
    // Function, not timing: inside UML on a busy host the whole guest stalls for hundreds of ms
    // at times (then a 20 ms feedback timeout fires, correctly). Timeouts here are generous.
    o.odrive.heartbeat_timeout_s = 3.0;
    o.feedback_timeout_s = 2.0;
    o.start_timeout_s = 2.0;
    drivers::CanBackendConfig c = odrive::odrive_can_config(o);
    c.interface = iface();
    c.is_virtual = true;

    PeerDrives peer;
    peer.start();
    ::usleep(50'000);  // let the peer open its socket

    auto drives = drivers::make_can_wheel_drives(c, 1000.0);
    auto* cw = dynamic_cast<drivers::CanWheelDrives*>(drives.get());
    ASSERT_NE(cw, nullptr);
    EXPECT_DOUBLE_EQ(cw->budget().bits_per_s, 190'000.0 + 2 * 135.0 * (1000.0 + 100.0));

    const hal::StartResult res = drives->start();
    ASSERT_TRUE(res.ok) << res.message;
    EXPECT_EQ(peer.closed_loop_requests.load(), 2);

    linux_clock::MonotonicClock clk;
    std::int64_t next = clk.now_ns();
    hal::DriveFeedback fb;
    hal::LinkStatus ls;
    hal::TorqueCommand cmd;
    cmd.torque_nm[hal::kRight] = 1.0;  // motor +0.5 Nm
    cmd.torque_nm[hal::kLeft] = 1.0;   // mirrored motor -0.5 Nm
    std::uint32_t accepted = 0;
    ASSERT_TRUE(test::alloc_counter_active());
    const std::uint64_t allocs_before = test::allocations_this_thread();
    // 300 cycles of 1 ms, longer (up to 15 s) until more than 100 frames have come: inside UML on
    // a loaded host the peer thread (normal priority, 2 system calls per frame) falls behind, and
    // this test is about the path, not the rate (seen: 10 and 50 frames in the first 300 ms; once
    // in CI, 6 frames in 5 s while the peer still took >100 torque frames: hence the peer's tick
    // and refused-send counts in the failure message).
    for (int i = 0; i < 300 || ((accepted <= 100 || peer.torque_frames.load() <= 100) && i < 15000); ++i) {
        next += 1'000'000;
        const std::int64_t now = clk.wait_until(next);
        ls = drives->read(now, fb);
        accepted += ls.rx_frames;
        drives->write(now, cmd);
    }
    // the real socket path (recvmsg with its control buffer, send) allocates nothing either
    EXPECT_EQ(test::allocations_this_thread() - allocs_before, 0u);
    EXPECT_TRUE(ls.ok);
    EXPECT_EQ(ls.rx_ignored, 0u);  // the kernel filters let only the drives' messages through
    EXPECT_GT(accepted, 100u) << "peer: " << peer.ticks.load() << " loop passes, " << peer.send_refused.load()
                              << " sends refused, " << peer.torque_frames.load() << " torque frames taken";
    auto* od = dynamic_cast<odrive::OdriveWheelDrives*>(&cw->protocol_driver());
    ASSERT_NE(od, nullptr);
    EXPECT_FALSE(od->any_fault()) << "right: " << odrive::fault_name(od->fault(0))
                                  << ", left: " << odrive::fault_name(od->fault(1));
    for (int w = 0; w < 2; ++w) {
        EXPECT_TRUE(fb.wheel[w].valid) << w;
        EXPECT_FALSE(fb.wheel[w].fault) << w << " status " << fb.wheel[w].status;
        EXPECT_EQ(fb.wheel[w].status, 8u);
        EXPECT_LT(fb.wheel[w].age_ns, 2'000'000'000) << w;
    }
    EXPECT_GT(peer.torque_frames.load(), 100);
    EXPECT_FLOAT_EQ(peer.last_torque_nm[0].load(), 0.5f);
    EXPECT_FLOAT_EQ(peer.last_torque_nm[1].load(), -0.5f);
    // both wheels drive forward: the mirrored motor turns backwards
    EXPECT_GT(fb.wheel[hal::kRight].angle_rad, 0.0);
    EXPECT_GT(fb.wheel[hal::kLeft].angle_rad, 0.0);

    const hal::StopResult stopped = drives->stop();
    EXPECT_TRUE(stopped.confirmed) << stopped.message;  // both heartbeats idle after the request
    ::usleep(20'000);
    peer.join();
    // At least one idle request per axis: the stop resends it until a heartbeat says idle, so a
    // peer that falls behind inside UML (normal priority) gets more (seen: 4).
    EXPECT_GE(peer.idle_requests.load(), 2);
    EXPECT_FLOAT_EQ(peer.last_torque_nm[0].load(), 0.0f);
}
