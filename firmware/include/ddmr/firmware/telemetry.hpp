// ddmr/firmware/telemetry.hpp — the fixed-size record the cycle emits every period.
//
// One Record per cycle leaves the cycle through a TelemetryRing (lock-free SPSC) to a writer
// thread that formats CSV (tools/). The column list below is the single source of the CSV
// header and of the order of fields (TELEMETRY_FIELDS is an X-macro).
// x_true … omega_true: the robot's true state where the backend knows it (hal/ground_truth.hpp,
// the simulated robot; flags bit3 set), NaN otherwise ("nan" in the CSV: there is no truth).
#pragma once

#include <cstdint>

#include "ddmr/firmware/spsc_ring.hpp"

namespace ddmr::fw {

// X(name, unit)
#define DDMR_TELEMETRY_FIELDS(X) \
    X(t, "s")                    \
    X(x_ref, "m")                \
    X(y_ref, "m")                \
    X(theta_ref, "rad")          \
    X(x, "m")                    \
    X(y, "m")                    \
    X(theta, "rad")              \
    X(v, "m/s")                  \
    X(omega, "rad/s")            \
    X(v_traj, "m/s")             \
    X(omega_traj, "rad/s")       \
    X(v_ref, "m/s")              \
    X(omega_ref, "rad/s")        \
    X(dv_ref, "m/s2")            \
    X(domega_ref, "rad/s2")      \
    X(distance, "m")             \
    X(theta_e, "rad")            \
    X(e_v, "m")                  \
    X(e_omega, "rad")            \
    X(ed_v, "m/s")               \
    X(ed_omega, "rad/s")         \
    X(edd_v, "m/s2")             \
    X(edd_omega, "rad/s2")       \
    X(s_v, "-")                  \
    X(s_omega, "-")              \
    X(u_eq_r, "Nm")              \
    X(u_eq_l, "Nm")              \
    X(u_n_r, "Nm")               \
    X(u_n_l, "Nm")               \
    X(tau_demand_r, "Nm")        \
    X(tau_demand_l, "Nm")        \
    X(tau_r, "Nm")               \
    X(tau_l, "Nm")               \
    X(wheel_angle_r, "rad")      \
    X(wheel_angle_l, "rad")      \
    X(wheel_vel_r, "rad/s")      \
    X(wheel_vel_l, "rad/s")      \
    X(feedback_age_r, "s")       \
    X(feedback_age_l, "s")       \
    X(lateness, "s")             \
    X(compute_time, "s")         \
    X(io_time, "s")              \
    X(x_true, "m")               \
    X(y_true, "m")               \
    X(theta_true, "rad")         \
    X(v_true, "m/s")             \
    X(omega_true, "rad/s")

struct Record {
    std::uint64_t cycle = 0;
    std::uint32_t state = 0;  // SupervisorState
    std::uint32_t fault = 0;  // FaultReason
    std::uint32_t flags = 0;  // bit0 TSM guard, bit1 right clamped, bit2 left clamped, bit3 true state known,
                              // bit4 / bit5 the fault's wheel is the right / left one
    // Not CSV columns (telemetry.csv keeps its columns): counters the live diagnostics report.
    std::uint32_t overruns = 0;        // the executive's overrun count up to this cycle (run_fixed_rate)
    std::uint32_t bus_rx_ignored = 0;  // the backend's LinkStatus of this cycle's read: frames ignored (total)
    std::uint32_t bus_tx_dropped = 0;  // frames the backend could not send (total)
    std::uint32_t bus_state = 0;       // bit0 link not ok, bit1 error passive, bit2 bus off
#define DDMR_DECLARE_FIELD(name, unit) double name = 0.0;
    DDMR_TELEMETRY_FIELDS(DDMR_DECLARE_FIELD)
#undef DDMR_DECLARE_FIELD
};

// 32768 records (33 s of buffering at 1 kHz, 12 MB) on Linux, where a writer thread drains the
// ring to a file. A microcontroller build sets its own (a power of two, e.g. 64 records, 24 KB:
// cross/CMakeLists.txt) for the whole build, as a compile definition of ddmr_firmware.
#ifndef DDMR_TELEMETRY_RING_CAPACITY
#define DDMR_TELEMETRY_RING_CAPACITY (1u << 15)
#endif
inline constexpr std::size_t kTelemetryRingCapacity = DDMR_TELEMETRY_RING_CAPACITY;
using TelemetryRing = SpscRing<Record, kTelemetryRingCapacity>;

}  // namespace ddmr::fw
