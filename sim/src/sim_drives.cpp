#include "ddmr/sim/sim_drives.hpp"

#include <cmath>
#include <cstdio>

namespace ddmr::sim {

hal::StartResult SimWheelDrives::start() {
    hal::StartResult r;
    r.ok = true;
    std::snprintf(r.message, sizeof r.message, "simulated drives ready");
    return r;
}

hal::LinkStatus SimWheelDrives::read(std::int64_t now_ns, hal::DriveFeedback& out) noexcept {
    if (!have_origin_) {
        origin_ns_ = now_ns;
        have_origin_ = true;
    }
    const double t = static_cast<double>(now_ns - origin_ns_) * 1e-9;
    if (!robot_.advance_to(t)) ++truncated_;
    ++seq_;
    for (int w = 0; w < hal::kWheels; ++w) {
        const WheelSample s = robot_.sample(w);
        hal::WheelFeedback& f = out.wheel[w];
        f.angle_rad = s.angle_rad;
        f.velocity_rad_s = s.velocity_rad_s;
        f.torque_nm = s.torque_nm;
        f.torque_valid = true;
        f.valid = true;
        f.fault = false;
        f.status = 8;  // "closed loop"
        f.error = 0;
        f.age_ns = static_cast<std::int64_t>(std::llround((robot_.time_s() - s.t_s) * 1e9));
        f.sequence = seq_;
    }
    hal::LinkStatus l;
    l.rx_frames = 2;
    return l;
}

void SimWheelDrives::write(std::int64_t, const hal::TorqueCommand& cmd) noexcept {
    robot_.set_torque(cmd.torque_nm[hal::kRight], cmd.torque_nm[hal::kLeft]);
}

hal::TrueState SimWheelDrives::true_state() const noexcept {
    const PlantState& s = robot_.plant().state();
    hal::TrueState t;
    t.x_m = s.x;
    t.y_m = s.y;
    t.theta_rad = s.theta;
    t.v_m_s = s.v;
    t.omega_rad_s = s.w;
    return t;
}

hal::StopResult SimWheelDrives::stop() noexcept {
    // The simulated motors take the torque at once: zero torque is the whole stop.
    robot_.set_torque(0.0, 0.0);
    hal::StopResult r;
    r.confirmed = r.wheel_confirmed[hal::kRight] = r.wheel_confirmed[hal::kLeft] = true;
    std::snprintf(r.message, sizeof r.message, "right torque 0, left torque 0");
    return r;
}

}  // namespace ddmr::sim
