// tests/protocols/toy_protocol.hpp — a small but complete wheel-drive protocol that exists only
// in this test, to show that one descriptor (plus its emulator's line) is all the rest of the
// code needs: the `can:` parser, the bus budget, the backend's driver factory and the
// sim-node's emulator factory find it by name once it is registered.
//
// "toy" on the wire (standard ids, little-endian; n = the wheel's node 1..15):
//   host → drive  0x000 [cmd, n]            cmd 1 = enable torque, 0 = disable
//                 0x200+n [int16 mNm]       wheel torque command (motor = wheel · direction)
//   drive → host  0x300+n [int32 µrad, int16 mrad/s, u8 status, u8 error]   feedback
//                 0x700+n [u8 status]                                       heartbeat
//   status: bit 0 = torque enabled, bit 1 = fault (error = the drive's code)
// The driver keeps only codec and state machine; stamps, watchdogs, latching, the
// hal::DriveFault diagnosis, zero torque and the counters are drivers/supervision.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "ddmr/can/bus.hpp"
#include "ddmr/drivers/protocol.hpp"
#include "ddmr/drivers/supervision.hpp"
#include "ddmr/settings/yaml_reader.hpp"
#include "ddmr/sim/can_emulators.hpp"

namespace ddmr::toy {

// ---------------- codec (pure) ----------------
inline constexpr std::uint32_t kEnableId = 0x000;
constexpr std::uint32_t torque_id(int node) noexcept { return 0x200u + static_cast<std::uint32_t>(node); }
constexpr std::uint32_t feedback_id(int node) noexcept { return 0x300u + static_cast<std::uint32_t>(node); }
constexpr std::uint32_t heartbeat_id(int node) noexcept { return 0x700u + static_cast<std::uint32_t>(node); }
inline constexpr std::uint8_t kEnabled = 1u << 0;
inline constexpr std::uint8_t kFault = 1u << 1;

struct Feedback {
    std::int32_t angle_urad = 0;
    std::int16_t velocity_mrad_s = 0;
    std::uint8_t status = 0;
    std::uint8_t error = 0;
};

inline can::CanFrame frame(std::uint32_t id, std::uint8_t dlc) {
    can::CanFrame f{};
    f.id = id;
    f.dlc = dlc;
    return f;
}
inline can::CanFrame encode_enable(int node, bool on) {
    can::CanFrame f = frame(kEnableId, 2);
    f.data[0] = on ? 1 : 0;
    f.data[1] = static_cast<std::uint8_t>(node);
    return f;
}
inline can::CanFrame encode_torque(int node, std::int16_t mnm) {
    can::CanFrame f = frame(torque_id(node), 2);
    const auto u = static_cast<std::uint16_t>(mnm);
    f.data[0] = static_cast<std::uint8_t>(u & 0xFF);
    f.data[1] = static_cast<std::uint8_t>(u >> 8);
    return f;
}
inline can::CanFrame encode_feedback(int node, const Feedback& v) {
    can::CanFrame f = frame(feedback_id(node), 8);
    const auto a = static_cast<std::uint32_t>(v.angle_urad);
    for (int i = 0; i < 4; ++i) f.data[i] = static_cast<std::uint8_t>(a >> (8 * i));
    const auto w = static_cast<std::uint16_t>(v.velocity_mrad_s);
    f.data[4] = static_cast<std::uint8_t>(w & 0xFF);
    f.data[5] = static_cast<std::uint8_t>(w >> 8);
    f.data[6] = v.status;
    f.data[7] = v.error;
    return f;
}
inline can::CanFrame encode_heartbeat(int node, std::uint8_t status) {
    can::CanFrame f = frame(heartbeat_id(node), 1);
    f.data[0] = status;
    return f;
}
// false for a wrong DLC, an extended or remote frame
inline bool decode_feedback(const can::CanFrame& f, Feedback& v) noexcept {
    if (f.extended || f.rtr || f.dlc != 8) return false;
    std::uint32_t a = 0;
    for (int i = 0; i < 4; ++i) a |= static_cast<std::uint32_t>(f.data[i]) << (8 * i);
    v.angle_urad = static_cast<std::int32_t>(a);
    v.velocity_mrad_s = static_cast<std::int16_t>(static_cast<std::uint16_t>(f.data[4] | (f.data[5] << 8)));
    v.status = f.data[6];
    v.error = f.data[7];
    return true;
}
inline bool decode_torque(const can::CanFrame& f, std::int16_t& mnm) noexcept {
    if (f.extended || f.rtr || f.dlc != 2) return false;
    mnm = static_cast<std::int16_t>(static_cast<std::uint16_t>(f.data[0] | (f.data[1] << 8)));
    return true;
}
constexpr bool is_feedback_frame(const can::CanFrame& f) noexcept { return (f.id & 0x7F0) == 0x300; }

// ---------------- settings (`can.toy`) ----------------
struct Settings {
    int node[2] = {1, 2};
    int direction[2] = {+1, -1};
    double feedback_rate_hz = 1000.0;
    double heartbeat_rate_hz = 10.0;
    double heartbeat_timeout_s = 0.5;
    double feedback_timeout_s = 0.05;
    double start_timeout_s = 1.0;
};

// ---------------- driver ----------------
class ToyWheelDrives final : public hal::WheelDrives {
public:
    enum Cause : std::uint32_t { kDriveError = 1, kNotEnabled = 2, kHeartbeat = 4, kFeedbackLost = 8 };
    static constexpr drivers::FaultMapping kDiagnosis[] = {
        {kDriveError, hal::DriveFault::drive_error},
        {kHeartbeat, hal::DriveFault::heartbeat_lost},
        {kFeedbackLost, hal::DriveFault::feedback_lost},
        {kNotEnabled, hal::DriveFault::state_lost},
    };

    ToyWheelDrives(const Settings& s, can::CanBus& bus, hal::Clock& clock) : s_(s), bus_(bus), clock_(clock) {}

    hal::StartResult start() override {
        hal::StartResult r;
        for (int w = 0; w < 2; ++w) {
            wheel_[w] = Wheel{};
            sup_[w].reset();
        }
        running_ = false;
        for (int w = 0; w < 2; ++w) (void)counters_.send(bus_, encode_enable(s_.node[w], true));
        const std::int64_t deadline = clock_.now_ns() + static_cast<std::int64_t>(s_.start_timeout_s * 1e9);
        for (std::int64_t now = clock_.now_ns();; now = clock_.wait_until(now + 1'000'000)) {
            counters_.drain(bus_, 64, [&](const can::CanFrame& f) { return handle(f, now); });
            if (wheel_[0].enabled && wheel_[1].enabled) break;
            if (now >= deadline) {
                std::snprintf(r.message, sizeof r.message, "toy: %s wheel (node %d) did not enable",
                              wheel_[0].enabled ? "left" : "right", s_.node[wheel_[0].enabled ? 1 : 0]);
                return r;
            }
        }
        running_ = true;
        r.ok = true;
        std::snprintf(r.message, sizeof r.message, "toy: nodes %d and %d enabled", s_.node[0], s_.node[1]);
        return r;
    }

    hal::LinkStatus read(std::int64_t now_ns, hal::DriveFeedback& out) noexcept override {
        hal::LinkStatus ls = counters_.link_status(bus_);
        ls.rx_frames = counters_.drain(bus_, 64, [&](const can::CanFrame& f) { return handle(f, now_ns); });
        if (running_) {
            for (int w = 0; w < 2; ++w) {
                Wheel& k = wheel_[w];
                sup_[w].latch_if((k.status & kFault) != 0, kDriveError);
                sup_[w].latch_if((k.status & kEnabled) == 0, kNotEnabled);
                sup_[w].latch_if(k.heartbeat.expired(now_ns, static_cast<std::int64_t>(s_.heartbeat_timeout_s * 1e9)),
                                 kHeartbeat);
                sup_[w].latch_if(k.feedback.expired(now_ns, static_cast<std::int64_t>(s_.feedback_timeout_s * 1e9)),
                                 kFeedbackLost);
            }
        }
        for (int w = 0; w < 2; ++w) {
            const Wheel& k = wheel_[w];
            hal::WheelFeedback& fb = out.wheel[w];
            fb = hal::WheelFeedback{};
            fb.valid = k.seen;
            if (k.seen) {
                fb.angle_rad = s_.direction[w] * k.fb.angle_urad * 1e-6;
                fb.velocity_rad_s = s_.direction[w] * k.fb.velocity_mrad_s * 1e-3;
                fb.age_ns = sup_[w].age_ns(now_ns);
            }
            sup_[w].report(fb, kDiagnosis, drivers::WheelSupervisor::Diagnosis::every_cause);
            fb.status = k.status;
            fb.error = k.fb.error;
            fb.sequence = sup_[w].sequence();
        }
        counters_.report(ls);
        return ls;
    }

    void write(std::int64_t, const hal::TorqueCommand& cmd) noexcept override {
        if (!running_) return;
        const bool zero = drivers::must_zero_torque(sup_, cmd);
        can::CanFrame f[2];
        for (int w = 0; w < 2; ++w) {
            const double mnm =
                zero ? 0.0 : std::fmax(-32767.0, std::fmin(32767.0, cmd.torque_nm[w] * s_.direction[w] * 1e3));
            f[w] = encode_torque(s_.node[w], static_cast<std::int16_t>(std::lround(mnm)));
        }
        counters_.sent(2, bus_.send_batch(f, 2));
    }

    // Torque 0 and disable, retried while the bus refuses them; confirmed by feedback received
    // afterwards with the enabled bit clear (drivers::StopSequence, 0.5 s).
    hal::StopResult stop() noexcept override {
        hal::StopResult r;
        drivers::StopSequence seq(bus_, clock_, counters_, 500'000'000, 1'000'000);
        const std::uint32_t before[2] = {sup_[0].sequence(), sup_[1].sequence()};
        for (int w = 0; w < 2; ++w) (void)seq.send(encode_torque(s_.node[w], 0));
        for (int w = 0; w < 2; ++w) (void)seq.send(encode_enable(s_.node[w], false));
        running_ = false;
        auto off = [&](int w) { return sup_[w].sequence() != before[w] && !wheel_[w].enabled; };
        (void)seq.await(
            0,
            [&] {
                const std::int64_t now = clock_.now_ns();
                counters_.drain(bus_, 64, [&](const can::CanFrame& f) { return handle(f, now); });
                return off(0) && off(1);
            },
            [] {});
        for (int w = 0; w < 2; ++w) r.wheel_confirmed[w] = off(w);
        seq.report(r);
        std::snprintf(r.message, sizeof r.message, "right %s, left %s", off(0) ? "disabled" : "STILL ENABLED",
                      off(1) ? "disabled" : "STILL ENABLED");
        return r;
    }

private:
    struct Wheel {
        bool seen = false;
        bool enabled = false;
        std::uint8_t status = 0;
        Feedback fb{};
        drivers::Watchdog heartbeat, feedback;
    };
    bool handle(const can::CanFrame& f, std::int64_t now_ns) noexcept {
        for (int w = 0; w < 2; ++w) {
            Wheel& k = wheel_[w];
            const std::int64_t stamp = drivers::frame_stamp_ns(f, now_ns);
            if (f.id == feedback_id(s_.node[w])) {
                if (!decode_feedback(f, k.fb)) return false;
                k.seen = true;
                k.status = k.fb.status;
                k.enabled = (k.status & kEnabled) != 0;
                k.feedback.feed(stamp);
                sup_[w].on_sample(stamp);
                return true;
            }
            if (f.id == heartbeat_id(s_.node[w])) {
                if (f.dlc != 1 || f.extended || f.rtr) return false;
                k.heartbeat.feed(stamp);
                return true;
            }
        }
        return false;
    }

    Settings s_;
    can::CanBus& bus_;
    hal::Clock& clock_;
    Wheel wheel_[2];
    drivers::WheelSupervisor sup_[2];
    drivers::DriveCounters counters_;
    bool running_ = false;
};

// ---------------- emulator (the drives' side) ----------------
class ToyEmulator final : public sim::DriveEmulator {
public:
    explicit ToyEmulator(const Settings& s) : s_(s) {}
    void on_frame(const can::CanFrame& f, double, sim::FrameOut&) noexcept override {
        for (int w = 0; w < 2; ++w) {
            if (f.id == kEnableId && f.dlc == 2 && f.data[1] == s_.node[w]) {
                st_.torque_enabled[w] = f.data[0] == 1 && st_.error[w] == 0;
                ++st_.rx_frames;
                return;
            }
            std::int16_t mnm = 0;
            if (f.id == torque_id(s_.node[w]) && decode_torque(f, mnm)) {
                ++st_.rx_frames;
                if (!st_.torque_enabled[w]) ++st_.refused_torque;
                else torque_nm_[w] = mnm * 1e-3 * s_.direction[w];
                return;
            }
        }
        ++st_.rx_ignored;
    }
    void tick(double t_s, sim::SimRobot& robot, sim::FrameOut& out) noexcept override {
        for (int w = 0; w < 2; ++w) st_.commanded_torque_nm[w] = st_.torque_enabled[w] ? torque_nm_[w] : 0.0;
        robot.set_torque(st_.commanded_torque_nm[0], st_.commanded_torque_nm[1]);
        if (t_s >= next_fb_s_) {
            next_fb_s_ = t_s + 1.0 / s_.feedback_rate_hz;
            for (int w = 0; w < 2; ++w) {
                const sim::WheelSample smp = robot.sample(w);
                Feedback v;
                v.angle_urad = static_cast<std::int32_t>(std::lround(smp.angle_rad * s_.direction[w] * 1e6));
                v.velocity_mrad_s = static_cast<std::int16_t>(std::lround(smp.velocity_rad_s * s_.direction[w] * 1e3));
                v.status = status(w);
                v.error = static_cast<std::uint8_t>(st_.error[w]);
                out.push(encode_feedback(s_.node[w], v));
            }
        }
        if (t_s >= next_hb_s_) {
            next_hb_s_ = t_s + 1.0 / s_.heartbeat_rate_hz;
            for (int w = 0; w < 2; ++w) out.push(encode_heartbeat(s_.node[w], status(w)));
        }
    }
    void inject_drive_error(int wheel, double, sim::FrameOut&) noexcept override {
        st_.error[wheel] = 0x42;
        st_.torque_enabled[wheel] = false;
    }
    const sim::EmulatorStatus& status() const noexcept override { return st_; }
    const char* protocol() const noexcept override { return "toy"; }
    bool is_feedback_frame(const can::CanFrame& f) const noexcept override { return toy::is_feedback_frame(f); }
    std::vector<std::uint32_t> rx_ids() const override {
        return {kEnableId, torque_id(s_.node[0]), torque_id(s_.node[1])};
    }

private:
    std::uint8_t status(int w) const noexcept {
        return static_cast<std::uint8_t>((st_.torque_enabled[w] ? kEnabled : 0) | (st_.error[w] != 0 ? kFault : 0));
    }
    Settings s_;
    sim::EmulatorStatus st_{};
    double torque_nm_[2] = {0.0, 0.0};
    double next_fb_s_ = 0.0;
    double next_hb_s_ = 0.0;
};

// ---------------- the descriptor: the only thing the rest of the code sees ----------------
inline void parse(settings::YamlMap& m, drivers::CanBackendConfig& c) {
    Settings& s = c.settings.emplace<Settings>();
    settings::YamlMap t = m.map("toy");
    if (!m.has("toy")) m.fail("toy", ": missing (wheels and rates are required)");
    settings::YamlMap wheels = t.map("wheels");
    const char* names[2] = {"right", "left"};
    for (int w = 0; w < 2; ++w) {
        settings::YamlMap wm = wheels.map(names[w]);
        s.node[w] = static_cast<int>(wm.integer("node", s.node[w], 1, 15));
        const long long d = wm.integer("direction", s.direction[w], -1, 1);
        if (d == 0) wm.fail("direction", " = 0: must be 1 or -1");
        s.direction[w] = static_cast<int>(d);
        wm.finish();
    }
    wheels.finish();
    if (s.node[0] == s.node[1]) wheels.fail("left.node", ": must differ from wheels.right.node");
    s.feedback_rate_hz = t.number("feedback_rate_hz", s.feedback_rate_hz, settings::Range{0.0, 10000.0, true, false});
    s.heartbeat_rate_hz = t.number("heartbeat_rate_hz", s.heartbeat_rate_hz, settings::Range{0.0, 1000.0, true, false});
    s.heartbeat_timeout_s = t.number("heartbeat_timeout_s", s.heartbeat_timeout_s, settings::Range::positive());
    s.feedback_timeout_s = t.number("feedback_timeout_s", s.feedback_timeout_s, settings::Range::positive());
    t.finish();
}
inline void validate(const drivers::CanBackendConfig& c) {
    const Settings& s = drivers::settings_of<Settings>(c);
    if (s.feedback_timeout_s * s.feedback_rate_hz <= 1.0)
        throw drivers::CanBackendError(c.interface + ": toy: feedback timeout must be longer than one feedback period");
}
inline std::vector<std::uint32_t> rx_ids(const drivers::CanBackendConfig& c) {
    const Settings& s = drivers::settings_of<Settings>(c);
    return {feedback_id(s.node[0]), heartbeat_id(s.node[0]), feedback_id(s.node[1]), heartbeat_id(s.node[1])};
}
inline drivers::BusLoadBits bus_load(const drivers::CanBackendConfig& c, double loop_rate_hz) {
    const Settings& s = drivers::settings_of<Settings>(c);
    const double tx = 2.0 * can::worst_case_frame_bits(2) * loop_rate_hz;
    const double rx = 2.0 * (can::worst_case_frame_bits(8) * s.feedback_rate_hz +
                             can::worst_case_frame_bits(1) * s.heartbeat_rate_hz);
    return {tx + rx, tx, rx};
}
inline std::unique_ptr<hal::WheelDrives> make_driver(const drivers::CanBackendConfig& c, can::CanBus& bus,
                                                     hal::Clock& clock) {
    return std::make_unique<ToyWheelDrives>(drivers::settings_of<Settings>(c), bus, clock);
}
inline std::string bench_overrides(double) {
    return "can: {toy: {heartbeat_timeout_s: 1.0, feedback_timeout_s: 1.0}}\n";
}
inline drivers::DriveTorqueLimit drive_torque_limit(const drivers::CanBackendConfig&) { return {}; }  // not stated
inline std::unique_ptr<sim::DriveEmulator> make_emulator(const drivers::CanBackendConfig& c) {
    return std::make_unique<ToyEmulator>(drivers::settings_of<Settings>(c));
}

inline constexpr const char* kKeys[] = {"toy"};
inline const drivers::ProtocolDescriptor kProtocol{
    "toy",           kKeys,
    parse,           validate,
    rx_ids,          bus_load,
    make_driver,     is_feedback_frame,
    bench_overrides, drive_torque_limit,
    nullptr,
};
inline const sim::EmulatorDescriptor kEmulator{"toy", make_emulator};

}  // namespace ddmr::toy
