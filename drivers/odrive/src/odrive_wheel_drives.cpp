#include "ddmr/odrive/odrive_wheel_drives.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <stdexcept>

namespace ddmr::odrive {

namespace {
constexpr double kTwoPi = 2.0 * std::numbers::pi;
const char* const kWheelName[2] = {"right", "left"};
// Frames discarded at most when start() empties the queue of stale traffic.
constexpr int kStartDrainMax = 4096;
}  // namespace

const char* fault_name(Fault f) noexcept {
    switch (f) {
        case Fault::none: return "none";
        case Fault::axis_error: return "axis error";
        case Fault::not_closed_loop: return "left closed-loop control";
        case Fault::heartbeat_timeout: return "heartbeat timeout";
        case Fault::feedback_timeout: return "encoder feedback timeout";
        case Fault::estop: return "e-stop";
    }
    return "unknown";
}

OdriveWheelDrives::OdriveWheelDrives(const OdriveConfig& cfg, can::CanBus& bus, hal::Clock& clock)
    : cfg_(cfg), bus_(bus), clock_(clock) {
    char msg[200];
    if (!validate_odrive_config(cfg_, msg, sizeof msg)) throw std::invalid_argument(msg);
}

int OdriveWheelDrives::axis_of(std::uint8_t node) const noexcept {
    if (cfg_.axis[0].node_id == node) return 0;
    if (cfg_.axis[1].node_id == node) return 1;
    return -1;
}

void OdriveWheelDrives::reset_runtime() noexcept {
    for (Axis& a : axis_) a = Axis{};
    running_ = false;
}

bool OdriveWheelDrives::handle(const can::CanFrame& f, std::int64_t now_ns) noexcept {
    if (f.extended || f.rtr || f.id > 0x7FF) return false;
    const int ai = axis_of(node_of(f.id));
    if (ai < 0) return false;
    Axis& a = axis_[ai];
    const std::int64_t stamp = f.timestamp_ns != 0 ? f.timestamp_ns : now_ns;
    switch (static_cast<Cmd>(cmd_of(f.id))) {
        case Cmd::heartbeat: {
            const auto d = decode_heartbeat(f, cfg_.firmware);
            if (!d.ok()) return false;
            a.hb_seen = true;
            a.axis_error = d.value.axis_error;
            a.axis_state = d.value.axis_state;
            a.hb_stamp_ns = stamp;
            return true;
        }
        case Cmd::get_encoder_estimates: {
            const auto d = decode_encoder_estimates(f);
            if (!d.ok()) return false;
            a.enc_seen = true;
            a.pos_turns = d.value.pos_turns;
            a.vel_turns_s = d.value.vel_turns_s;
            a.enc_stamp_ns = stamp;
            ++a.sequence;
            return true;
        }
        case Cmd::get_torques: {
            const auto d = decode_torques(f);
            if (!d.ok()) return false;
            a.torque_seen = true;
            a.torque_estimate_nm = d.value.estimate_nm;
            return true;
        }
        case Cmd::get_iq: {
            const auto d = decode_iq(f);
            if (!d.ok()) return false;
            a.iq_seen = true;
            a.iq_measured_a = d.value.measured_a;
            return true;
        }
        case Cmd::get_error: {
            const auto d = decode_get_error(f);
            if (!d.ok()) return false;
            a.active_errors = d.value.active_errors;
            a.disarm_reason = d.value.disarm_reason;
            return true;
        }
        case Cmd::get_bus_voltage_current: {
            const auto d = decode_bus_voltage_current(f);
            if (!d.ok()) return false;
            a.bus_voltage_v = d.value.voltage_v;
            return true;
        }
        default:
            return false;  // a host → drive command or an unknown id: not ours to read
    }
}

std::uint32_t OdriveWheelDrives::drain(std::int64_t now_ns, int max_frames) noexcept {
    std::uint32_t accepted = 0;
    // Error frames are decoded into the bus counters by the transport.
    can::drain_frames(bus_, max_frames > 0 ? static_cast<std::size_t>(max_frames) : 0, [&](const can::CanFrame& f) {
        if (handle(f, now_ns))
            ++accepted;
        else
            ++rx_ignored_;
    });
    return accepted;
}

void OdriveWheelDrives::latch(int ai, Fault f) noexcept {
    if (axis_[ai].fault == Fault::none) axis_[ai].fault = f;
}

void OdriveWheelDrives::supervise(std::int64_t now_ns) noexcept {
    for (int i = 0; i < 2; ++i) {
        const Axis& a = axis_[i];
        if (a.axis_error != 0)
            latch(i, Fault::axis_error);
        else if (a.axis_state != static_cast<std::uint8_t>(AxisState::closed_loop_control))
            latch(i, Fault::not_closed_loop);
        if (now_ns - a.hb_stamp_ns > cfg_.heartbeat_timeout_ns) latch(i, Fault::heartbeat_timeout);
        if (now_ns - a.enc_stamp_ns > cfg_.feedback_timeout_ns) latch(i, Fault::feedback_timeout);
    }
}

hal::LinkStatus OdriveWheelDrives::read(std::int64_t now_ns, hal::DriveFeedback& out) noexcept {
    hal::LinkStatus s;
    s.rx_frames = drain(now_ns, cfg_.max_rx_frames_per_read);
    if (running_) supervise(now_ns);

    for (int i = 0; i < 2; ++i) {
        const Axis& a = axis_[i];
        const OdriveAxisConfig& c = cfg_.axis[i];
        hal::WheelFeedback& w = out.wheel[i];
        const double to_wheel_rad = c.direction * kTwoPi / c.gear_ratio;
        w = hal::WheelFeedback{};
        w.valid = a.enc_seen;
        if (a.enc_seen) {
            w.angle_rad = static_cast<double>(a.pos_turns) * to_wheel_rad;
            w.velocity_rad_s = static_cast<double>(a.vel_turns_s) * to_wheel_rad;
            // Negative when the estimate arrived during this read(), after now_ns: the sample is
            // newer than the instant the cycle predicts the pose to (hal::WheelFeedback::age_ns).
            w.age_ns = now_ns - a.enc_stamp_ns;
        }
        if (a.torque_seen) {
            w.torque_valid = true;
            w.torque_nm = static_cast<double>(a.torque_estimate_nm) * c.gear_ratio * c.direction;
        } else if (a.iq_seen && c.torque_constant_nm_per_a > 0.0) {
            w.torque_valid = true;
            w.torque_nm = static_cast<double>(a.iq_measured_a) * c.torque_constant_nm_per_a * c.gear_ratio * c.direction;
        }
        w.fault = a.fault != Fault::none || a.axis_error != 0;
        // The supervisor's diagnosis (hal::DriveFault).
        switch (a.fault) {
            case Fault::none: w.fault_kind = a.axis_error != 0 ? hal::DriveFault::drive_error : hal::DriveFault::none; break;
            case Fault::axis_error: w.fault_kind = hal::DriveFault::drive_error; break;
            case Fault::not_closed_loop: w.fault_kind = hal::DriveFault::state_lost; break;
            case Fault::heartbeat_timeout: w.fault_kind = hal::DriveFault::heartbeat_lost; break;
            case Fault::feedback_timeout: w.fault_kind = hal::DriveFault::feedback_lost; break;
            case Fault::estop: w.fault_kind = hal::DriveFault::estop; break;
        }
        w.status = a.axis_state;
        w.error = a.axis_error;
        w.sequence = a.sequence;
    }

    const can::LinkState ls = bus_.link_state();
    s.bus_off = ls == can::LinkState::bus_off;
    s.error_passive = ls == can::LinkState::error_passive;
    s.ok = ls != can::LinkState::bus_off && ls != can::LinkState::down;
    s.rx_ignored = rx_ignored_;
    s.tx_dropped = tx_dropped_;
    return s;
}

void OdriveWheelDrives::send_counted(const can::CanFrame& f) noexcept {
    if (bus_.send(f) != can::SendResult::ok) ++tx_dropped_;
}

void OdriveWheelDrives::write(std::int64_t /*now_ns*/, const hal::TorqueCommand& cmd) noexcept {
    if (!running_) return;
    float motor_nm[2] = {0.0f, 0.0f};
    bool zero = any_fault();
    if (!zero) {
        for (int i = 0; i < 2; ++i) {
            const OdriveAxisConfig& c = cfg_.axis[i];
            float m = static_cast<float>(cmd.torque_nm[i] * c.direction / c.gear_ratio);
            if (!std::isfinite(cmd.torque_nm[i]) || !std::isfinite(m)) zero = true;
            if (m == 0.0f) m = 0.0f;  // -0 (a mirrored zero) goes out as +0: 00 00 00 00
            motor_nm[i] = m;
        }
    }
    const can::CanFrame torque[2] = {encode_set_input_torque(cfg_.axis[0].node_id, zero ? 0.0f : motor_nm[0]),
                                     encode_set_input_torque(cfg_.axis[1].node_id, zero ? 0.0f : motor_nm[1])};
    tx_dropped_ += static_cast<std::uint32_t>(2 - bus_.send_batch(torque, 2));  // one sendmmsg for both axes

    if (any_fault() && cfg_.estop_on_fault) {
        for (int i = 0; i < 2; ++i) {
            if (axis_[i].estop_sent) continue;
            if (bus_.send(encode_estop(cfg_.axis[i].node_id)) == can::SendResult::ok)
                axis_[i].estop_sent = true;
            else
                ++tx_dropped_;
        }
    }
}

void OdriveWheelDrives::send_zero_and_idle() noexcept {
    for (int i = 0; i < 2; ++i) send_counted(encode_set_input_torque(cfg_.axis[i].node_id, 0.0f));
    for (int i = 0; i < 2; ++i) send_counted(encode_set_axis_state(cfg_.axis[i].node_id, AxisState::idle));
}

void OdriveWheelDrives::stop() noexcept {
    send_zero_and_idle();
    running_ = false;
}

void OdriveWheelDrives::estop() noexcept {
    for (int i = 0; i < 2; ++i) {
        latch(i, Fault::estop);
        if (bus_.send(encode_estop(cfg_.axis[i].node_id)) == can::SendResult::ok)
            axis_[i].estop_sent = true;
        else
            ++tx_dropped_;
    }
}

bool OdriveWheelDrives::send_startup(const can::CanFrame& f, std::int64_t deadline_ns) noexcept {
    for (;;) {
        const can::SendResult r = bus_.send(f);
        if (r == can::SendResult::ok) return true;
        if (r == can::SendResult::error) return false;
        const std::int64_t now = clock_.now_ns();  // queue full: wait a poll period and retry
        if (now >= deadline_ns) return false;
        clock_.wait_until(now + cfg_.start_poll_ns);
    }
}

hal::StartResult OdriveWheelDrives::start() {
    hal::StartResult res;
    reset_runtime();

    // 1. Stale traffic (heartbeats from before this start) must not count as an answer.
    can::CanFrame f;
    for (int i = 0; i < kStartDrainMax; ++i) {
        const can::RecvResult r = bus_.receive(f);
        if (r == can::RecvResult::empty || r == can::RecvResult::error) break;
    }

    const std::int64_t t0 = clock_.now_ns();
    const std::int64_t deadline = t0 + cfg_.start_timeout_ns;

    // 2. Requests, axis by axis.
    for (int i = 0; i < 2; ++i) {
        const std::uint8_t n = cfg_.axis[i].node_id;
        bool sent = true;
        if (cfg_.clear_errors_on_start) sent = sent && send_startup(encode_clear_errors(n, cfg_.firmware), deadline);
        sent = sent && send_startup(encode_set_controller_mode(n, ControlMode::torque, InputMode::passthrough), deadline);
        sent = sent && send_startup(encode_set_input_torque(n, 0.0f), deadline);
        sent = sent && send_startup(encode_set_axis_state(n, AxisState::closed_loop_control), deadline);
        if (!sent) {
            std::snprintf(res.message, sizeof res.message,
                          "odrive: %s wheel (node %u): could not send the start-up commands (CAN send failed: %s)",
                          kWheelName[i], n, bus_.link_state() == can::LinkState::bus_off ? "bus-off" : "queue full or link error");
            send_zero_and_idle();
            return res;
        }
    }

    // 3. Wait for closed loop + first encoder estimate on every axis.
    auto axis_ready = [&](int i) {
        const Axis& a = axis_[i];
        return a.hb_seen && a.axis_error == 0 && a.axis_state == static_cast<std::uint8_t>(AxisState::closed_loop_control) &&
               a.enc_seen;
    };
    std::int64_t now = t0;
    for (;;) {
        drain(now, cfg_.max_rx_frames_per_read * 8);
        if (axis_ready(0) && axis_ready(1)) break;
        if (now >= deadline) {
            char part[2][108] = {};
            for (int i = 0; i < 2; ++i) {
                const Axis& a = axis_[i];
                const unsigned node = cfg_.axis[i].node_id;
                if (axis_ready(i)) continue;
                if (!a.hb_seen)
                    std::snprintf(part[i], sizeof part[i], "%s wheel (node %u): no heartbeat within %.3f s", kWheelName[i], node,
                                  static_cast<double>(cfg_.start_timeout_ns) * 1e-9);
                else if (a.axis_error != 0)
                    std::snprintf(part[i], sizeof part[i], "%s wheel (node %u): axis error 0x%08X in state %u (%s)",
                                  kWheelName[i], node, a.axis_error, a.axis_state, axis_state_name(a.axis_state));
                else if (a.axis_state != static_cast<std::uint8_t>(AxisState::closed_loop_control))
                    std::snprintf(part[i], sizeof part[i], "%s wheel (node %u): stayed in state %u (%s), error 0",
                                  kWheelName[i], node, a.axis_state, axis_state_name(a.axis_state));
                else
                    std::snprintf(part[i], sizeof part[i], "%s wheel (node %u): no encoder estimates (cyclic message off?)",
                                  kWheelName[i], node);
            }
            std::snprintf(res.message, sizeof res.message, "odrive: closed loop not reached: %s%s%s", part[0],
                          part[0][0] != '\0' && part[1][0] != '\0' ? "; " : "", part[1]);
            send_zero_and_idle();
            reset_runtime();
            return res;
        }
        now = clock_.wait_until(now + cfg_.start_poll_ns);
        if (now > deadline) now = deadline;
    }

    running_ = true;
    res.ok = true;
    std::snprintf(res.message, sizeof res.message,
                  "odrive: right (node %u) and left (node %u) in closed-loop torque control", cfg_.axis[0].node_id,
                  cfg_.axis[1].node_id);
    return res;
}

}  // namespace ddmr::odrive
