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

// Fault f latches as supervision cause bit 1 << (f - 1).
constexpr std::uint32_t cause(Fault f) noexcept { return 1u << (static_cast<unsigned>(f) - 1u); }
// The diagnosis of the first latched cause (hal::DriveFault).
constexpr drivers::FaultMapping kDiagnosis[] = {
    {cause(Fault::axis_error), hal::DriveFault::drive_error},
    {cause(Fault::not_closed_loop), hal::DriveFault::state_lost},
    {cause(Fault::heartbeat_timeout), hal::DriveFault::heartbeat_lost},
    {cause(Fault::feedback_timeout), hal::DriveFault::feedback_lost},
    {cause(Fault::estop), hal::DriveFault::estop},
    {cause(Fault::tx_lost), hal::DriveFault::tx_lost},
    {cause(Fault::off_not_idle), hal::DriveFault::state_lost},
};
}  // namespace

const char* fault_name(Fault f) noexcept {
    switch (f) {
        case Fault::none: return "none";
        case Fault::axis_error: return "axis error";
        case Fault::not_closed_loop: return "left closed-loop control";
        case Fault::heartbeat_timeout: return "heartbeat timeout";
        case Fault::feedback_timeout: return "encoder feedback timeout";
        case Fault::estop: return "e-stop";
        case Fault::tx_lost: return "torque frames refused by the bus";
        case Fault::off_not_idle: return "left idle while held off";
    }
    return "unknown";
}

OdriveWheelDrives::OdriveWheelDrives(const OdriveConfig& cfg, can::CanBus& bus, hal::Clock& clock)
    : cfg_(cfg), bus_(bus), clock_(clock) {
    char msg[200];
    if (!validate_odrive_config(cfg_, msg, sizeof msg)) throw std::invalid_argument(msg);
}

Fault OdriveWheelDrives::fault(int wheel) const noexcept {
    const std::uint32_t first = sup_[wheel].first_cause();
    for (Fault f : {Fault::axis_error, Fault::not_closed_loop, Fault::heartbeat_timeout, Fault::feedback_timeout,
                    Fault::estop, Fault::tx_lost, Fault::off_not_idle})
        if (first == cause(f)) return f;
    return Fault::none;
}

int OdriveWheelDrives::axis_of(std::uint8_t node) const noexcept {
    if (cfg_.axis[0].node_id == node) return 0;
    if (cfg_.axis[1].node_id == node) return 1;
    return -1;
}

void OdriveWheelDrives::reset_runtime() noexcept {
    for (Axis& a : axis_) a = Axis{};
    for (drivers::WheelSupervisor& w : sup_) w.reset();
    tx_streak_.reset();
    running_ = false;
}

bool OdriveWheelDrives::handle(const can::CanFrame& f, std::int64_t now_ns) noexcept {
    if (f.extended || f.rtr || f.id > 0x7FF) return false;
    const int ai = axis_of(node_of(f.id));
    if (ai < 0) return false;
    Axis& a = axis_[ai];
    const std::int64_t stamp = drivers::frame_stamp_ns(f, now_ns);
    switch (static_cast<Cmd>(cmd_of(f.id))) {
        case Cmd::heartbeat: {
            const auto d = decode_heartbeat(f, cfg_.firmware);
            if (!d.ok()) return false;
            a.hb_seen = true;
            a.axis_error = d.value.axis_error;
            a.axis_state = d.value.axis_state;
            ++a.heartbeats;
            a.heartbeat.feed(stamp);
            return true;
        }
        case Cmd::get_encoder_estimates: {
            const auto d = decode_encoder_estimates(f);
            if (!d.ok()) return false;
            a.enc_seen = true;
            a.pos_turns = d.value.pos_turns;
            a.vel_turns_s = d.value.vel_turns_s;
            a.encoder.feed(stamp);
            sup_[ai].on_sample(stamp);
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
        default: return false;  // a host → drive command or an unknown id: not ours to read
    }
}

std::uint32_t OdriveWheelDrives::drain(std::int64_t now_ns, int max_frames) noexcept {
    // Error frames are decoded into the bus counters by the transport.
    return counters_.drain(bus_, max_frames > 0 ? static_cast<std::size_t>(max_frames) : 0,
                           [&](const can::CanFrame& f) { return handle(f, now_ns); });
}

void OdriveWheelDrives::latch(int ai, Fault f) noexcept { sup_[ai].latch(cause(f)); }

void OdriveWheelDrives::supervise(std::int64_t now_ns) noexcept {
    const std::uint32_t wd = watchdog_bit(cfg_.firmware);
    for (int i = 0; i < 2; ++i) {
        const Axis& a = axis_[i];
        if (!enabled(i)) {
            // Held off: idle is what it must report; its watchdog, fed by nothing, may expire.
            if ((a.axis_error & ~wd) != 0) latch(i, Fault::axis_error);
            if (a.axis_state != static_cast<std::uint8_t>(AxisState::idle)) latch(i, Fault::off_not_idle);
        } else if (a.axis_error != 0) latch(i, Fault::axis_error);
        else if (a.axis_state != static_cast<std::uint8_t>(AxisState::closed_loop_control))
            latch(i, Fault::not_closed_loop);
        if (a.heartbeat.expired(now_ns, cfg_.heartbeat_timeout_ns)) latch(i, Fault::heartbeat_timeout);
        if (a.encoder.expired(now_ns, cfg_.feedback_timeout_ns)) latch(i, Fault::feedback_timeout);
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
            w.age_ns = sup_[i].age_ns(now_ns);
        }
        if (a.torque_seen) {
            w.torque_valid = true;
            w.torque_nm = static_cast<double>(a.torque_estimate_nm) * c.gear_ratio * c.direction;
        } else if (a.iq_seen && c.torque_constant_nm_per_a > 0.0) {
            w.torque_valid = true;
            w.torque_nm =
                static_cast<double>(a.iq_measured_a) * c.torque_constant_nm_per_a * c.gear_ratio * c.direction;
        }
        // The supervisor's diagnosis (hal::DriveFault) of the first latched cause; an axis error
        // reported while not running (not latched) is a drive error too.
        sup_[i].report(w, kDiagnosis, drivers::WheelSupervisor::Diagnosis::first_cause);
        const std::uint32_t expected = enabled(i) ? 0u : watchdog_bit(cfg_.firmware);  // a held-off axis' watchdog
        if (!w.fault && (a.axis_error & ~expected) != 0) {
            w.fault = true;
            w.fault_kind = hal::DriveFault::drive_error;
        }
        w.status = a.axis_state;
        w.error = a.axis_error;
        w.sequence = sup_[i].sequence();
    }

    hal::LinkStatus ls = counters_.link_status(bus_);
    ls.rx_frames = s.rx_frames;
    return ls;
}

void OdriveWheelDrives::send_counted(const can::CanFrame& f) noexcept { (void)counters_.send(bus_, f); }

void OdriveWheelDrives::write(std::int64_t /*now_ns*/, const hal::TorqueCommand& cmd) noexcept {
    if (!running_) return;
    float motor_nm[2] = {0.0f, 0.0f};
    bool zero = drivers::must_zero_torque(sup_, cmd);
    if (!zero) {
        for (int i = 0; i < 2; ++i) {
            const OdriveAxisConfig& c = cfg_.axis[i];
            float m = static_cast<float>(cmd.torque_nm[i] * c.direction / c.gear_ratio);
            if (!std::isfinite(m)) zero = true;
            if (m == 0.0f) m = 0.0f;  // -0 (a mirrored zero) goes out as +0: 00 00 00 00
            motor_nm[i] = m;
        }
    }
    // The enabled axes only: a held-off axis is sent nothing (enable_mask).
    can::CanFrame torque[2];
    std::size_t n = 0;
    for (int i = 0; i < 2; ++i)
        if (enabled(i)) torque[n++] = encode_set_input_torque(cfg_.axis[i].node_id, zero ? 0.0f : motor_nm[i]);
    const std::size_t sent = bus_.send_batch(torque, n);  // one sendmmsg for both axes
    counters_.sent(n, sent);
    if (tx_streak_.cycle(sent == n, cfg_.max_consecutive_tx_drops)) {
        latch(0, Fault::tx_lost);  // both: the wheels are no longer commanded
        latch(1, Fault::tx_lost);
    }

    if (any_fault() && cfg_.estop_on_fault) {
        for (int i = 0; i < 2; ++i) {
            if (axis_[i].estop_sent) continue;
            axis_[i].estop_sent = counters_.send(bus_, encode_estop(cfg_.axis[i].node_id));
        }
    }
}

void OdriveWheelDrives::send_zero_and_idle(drivers::StopSequence& seq, const bool (&which)[2]) noexcept {
    for (int i = 0; i < 2; ++i)  // a held-off axis (enable_mask) is only ever sent idle
        if (which[i] && enabled(i)) (void)seq.send(encode_set_input_torque(cfg_.axis[i].node_id, 0.0f));
    for (int i = 0; i < 2; ++i)
        if (which[i]) (void)seq.send(encode_set_axis_state(cfg_.axis[i].node_id, AxisState::idle));
}

void OdriveWheelDrives::send_zero_and_idle() noexcept {
    drivers::StopSequence seq(bus_, clock_, counters_, cfg_.stop_timeout_ns, cfg_.start_poll_ns);
    send_zero_and_idle(seq, {true, true});
}

hal::StopResult OdriveWheelDrives::stop() noexcept {
    hal::StopResult res;
    drivers::StopSequence seq(bus_, clock_, counters_, cfg_.stop_timeout_ns, cfg_.start_poll_ns);
    // A fault's Estop that the last cycle could not queue goes first (estop_on_fault).
    if (running_ && any_fault() && cfg_.estop_on_fault)
        for (int i = 0; i < 2; ++i)
            if (!axis_[i].estop_sent) axis_[i].estop_sent = seq.send(encode_estop(cfg_.axis[i].node_id));
    running_ = false;
    std::uint32_t hb_before[2];
    for (int i = 0; i < 2; ++i) hb_before[i] = axis_[i].heartbeats;
    send_zero_and_idle(seq, {true, true});

    // Confirmed: a heartbeat received after the request that reports axis state idle. An axis
    // still not idle after one heartbeat period gets torque 0 + idle again.
    auto idle_now = [&](int i) {
        return axis_[i].heartbeats != hb_before[i] && axis_[i].axis_state == static_cast<std::uint8_t>(AxisState::idle);
    };
    const std::int64_t resend_ns = static_cast<std::int64_t>(1e9 / cfg_.heartbeat_rate_hz);
    (void)seq.await(
        resend_ns,
        [&] {
            drain(clock_.now_ns(), cfg_.max_rx_frames_per_read);
            return idle_now(0) && idle_now(1);
        },
        [&] {
            const bool again[2] = {!idle_now(0), !idle_now(1)};
            send_zero_and_idle(seq, again);
        });
    for (int i = 0; i < 2; ++i) res.wheel_confirmed[i] = idle_now(i);
    seq.report(res);

    char part[2][110] = {};
    for (int i = 0; i < 2; ++i) {
        const Axis& a = axis_[i];
        const unsigned node = cfg_.axis[i].node_id;
        if (res.wheel_confirmed[i])
            std::snprintf(part[i], sizeof part[i], "%s idle%s", kWheelName[i],
                          a.axis_error != 0 ? " with an axis error" : "");
        else if (a.heartbeats == hb_before[i])
            std::snprintf(part[i], sizeof part[i], "%s wheel (node %u): no heartbeat since the stop request",
                          kWheelName[i], node);
        else
            std::snprintf(part[i], sizeof part[i], "%s wheel (node %u) still in state %u (%s)", kWheelName[i], node,
                          a.axis_state, axis_state_name(a.axis_state));
    }
    drivers::stop_message(res, part[0], part[1]);
    return res;
}

void OdriveWheelDrives::estop() noexcept {
    for (int i = 0; i < 2; ++i) {
        latch(i, Fault::estop);
        if (counters_.send(bus_, encode_estop(cfg_.axis[i].node_id))) axis_[i].estop_sent = true;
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

    // A held-off axis is ready when a heartbeat after the idle request (the queue was emptied
    // above) says idle, with no error but its watchdog's; an enabled one in closed loop with an
    // encoder estimate.
    const std::uint32_t wd = watchdog_bit(cfg_.firmware);
    auto axis_ready = [&](int i) {
        const Axis& a = axis_[i];
        if (!enabled(i))
            return a.hb_seen && (a.axis_error & ~wd) == 0 && a.axis_state == static_cast<std::uint8_t>(AxisState::idle);
        return a.hb_seen && a.axis_error == 0 &&
               a.axis_state == static_cast<std::uint8_t>(AxisState::closed_loop_control) && a.enc_seen;
    };
    auto send_failed = [&](int i) {
        std::snprintf(res.message, sizeof res.message,
                      "odrive: %s wheel (node %u): could not send the start-up commands (CAN send failed: %s)",
                      kWheelName[i], cfg_.axis[i].node_id,
                      bus_.link_state() == can::LinkState::bus_off ? "bus-off" : "queue full or link error");
        send_zero_and_idle();
        return res;
    };

    // 2. An axis held off (enable_mask) is asked to be idle, and confirmed idle by its heartbeat,
    //    BEFORE the other is asked for closed loop: the two are never both in closed loop, even when
    //    the held-off one was left enabled (a previous phase whose stop went unconfirmed).
    std::int64_t now = t0;
    bool off_confirmed = true;
    if (cfg_.enable_mask != 3) {
        for (int i = 0; i < 2; ++i)
            if (!enabled(i) && !send_startup(encode_set_axis_state(cfg_.axis[i].node_id, AxisState::idle), deadline))
                return send_failed(i);
        for (;;) {
            drain(now, cfg_.max_rx_frames_per_read * 8);
            if ((enabled(0) || axis_ready(0)) && (enabled(1) || axis_ready(1))) break;
            if (now >= deadline) {
                off_confirmed = false;  // step 3 reports it; the enabled axis is not asked
                break;
            }
            now = clock_.wait_until(now + cfg_.start_poll_ns);
            if (now > deadline) now = deadline;
        }
    }
    // 2b. The enabled axes' requests.
    for (int i = 0; i < 2 && off_confirmed; ++i) {
        if (!enabled(i)) continue;
        const std::uint8_t n = cfg_.axis[i].node_id;
        bool sent = true;
        if (cfg_.clear_errors_on_start) sent = sent && send_startup(encode_clear_errors(n, cfg_.firmware), deadline);
        sent =
            sent && send_startup(encode_set_controller_mode(n, ControlMode::torque, InputMode::passthrough), deadline);
        sent = sent && send_startup(encode_set_input_torque(n, 0.0f), deadline);
        sent = sent && send_startup(encode_set_axis_state(n, AxisState::closed_loop_control), deadline);
        if (!sent) return send_failed(i);
    }

    // 3. Wait for closed loop + first encoder estimate on every enabled axis.
    for (;;) {
        drain(now, cfg_.max_rx_frames_per_read * 8);
        if (axis_ready(0) && axis_ready(1)) break;
        if (now >= deadline) {
            char part[2][108] = {};
            for (int i = 0; i < 2; ++i) {
                const Axis& a = axis_[i];
                const unsigned node = cfg_.axis[i].node_id;
                if (axis_ready(i)) continue;
                if (enabled(i) && !off_confirmed)
                    std::snprintf(part[i], sizeof part[i],
                                  "%s wheel (node %u): not asked for closed loop (the held-off wheel first)",
                                  kWheelName[i], node);
                else if (!a.hb_seen)
                    std::snprintf(part[i], sizeof part[i], "%s wheel (node %u): no heartbeat within %.3f s",
                                  kWheelName[i], node, static_cast<double>(cfg_.start_timeout_ns) * 1e-9);
                else if (!enabled(i))
                    std::snprintf(part[i], sizeof part[i],
                                  "%s wheel (node %u, held off): not confirmed idle: state %u (%s), error 0x%08X",
                                  kWheelName[i], node, a.axis_state, axis_state_name(a.axis_state), a.axis_error);
                else if (a.axis_error != 0)
                    std::snprintf(part[i], sizeof part[i], "%s wheel (node %u): axis error 0x%08X in state %u (%s)",
                                  kWheelName[i], node, a.axis_error, a.axis_state, axis_state_name(a.axis_state));
                else if (a.axis_state != static_cast<std::uint8_t>(AxisState::closed_loop_control))
                    std::snprintf(part[i], sizeof part[i], "%s wheel (node %u): stayed in state %u (%s), error 0",
                                  kWheelName[i], node, a.axis_state, axis_state_name(a.axis_state));
                else
                    std::snprintf(part[i], sizeof part[i],
                                  "%s wheel (node %u): no encoder estimates (cyclic message off?)", kWheelName[i],
                                  node);
            }
            std::snprintf(res.message, sizeof res.message, "odrive: %s: %s%s%s",
                          cfg_.enable_mask == 3 ? "closed loop not reached" : "start not reached", part[0],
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
    if (cfg_.enable_mask == 3) {
        std::snprintf(res.message, sizeof res.message,
                      "odrive: right (node %u) and left (node %u) in closed-loop torque control", cfg_.axis[0].node_id,
                      cfg_.axis[1].node_id);
    } else {
        const int on = enabled(0) ? 0 : 1;
        std::snprintf(res.message, sizeof res.message,
                      "odrive: %s (node %u) in closed-loop torque control, %s (node %u) held idle (confirmed)",
                      kWheelName[on], cfg_.axis[on].node_id, kWheelName[1 - on], cfg_.axis[1 - on].node_id);
    }
    return res;
}

}  // namespace ddmr::odrive
