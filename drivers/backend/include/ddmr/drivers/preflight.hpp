// ddmr/drivers/preflight.hpp — what `ddmr check` (the preflight, docs/safety.md "Preflight:
// ddmr check") needs to know of a protocol: one PreflightProtocol per protocol, pointed to by
// its ProtocolDescriptor::preflight (nullptr: the protocol has no preflight).
//
// The preflight first only listens: it classifies every frame on the bus with `classify` (which
// node sent it, heartbeat / boot-up / emergency / feedback, the drive's state and error) and
// compares what it heard with `expect` (node ids, heartbeat rate). Then, with --enable, it brings
// each wheel's drive in turn to zero torque through the protocol's own driver (make_driver with
// CanBackendConfig::enable_mask 1, then 2: the other wheel held disabled, which `wheel_powered`
// confirms independently of the driver), goes silent and waits for the enabled drive's own
// reaction to the host's silence (ODrive watchdog, CANopen heartbeat consumer), which `classify`
// recognises as `host_lost`. Where the wheels cannot be enabled apart (`wheels_apart` false: one
// shared controlword) both are enabled together and the check says why.
//
// classify and node_of are pure and noexcept (tested against hand-written frames from
// docs/can-protocols.md); expect is start-up work (may throw CanBackendError).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "ddmr/can/bus.hpp"
#include "ddmr/can/frame.hpp"
#include "ddmr/hal/clock.hpp"

namespace ddmr::drivers {

struct CanBackendConfig;

enum class FrameKind : std::uint8_t {
    none,       // not a frame a drive sends (a host command, another protocol's, a foreign id)
    heartbeat,  // the drive's cyclic heartbeat: state (and error, where the protocol has it)
    boot_up,    // the drive announces itself after power-on / reset (CANopen 0x700+n [00])
    emergency,  // an error event (CANopen EMCY; error 0 = error reset)
    feedback,   // cyclic position / velocity (ProtocolDescriptor::is_feedback_frame)
    other,      // another frame of a drive (SDO reply, a further TPDO, ...)
};

struct FrameClass {
    FrameKind kind = FrameKind::none;
    int node = -1;             // the sending drive's node id (-1 with kind none)
    std::uint32_t state = 0;   // heartbeat: ODrive axis state / CANopen NMT state
    std::uint32_t error = 0;   // heartbeat: ODrive axis error; emergency: EMCY error code
    bool state_idle = false;   // heartbeat: the drive applies no torque (ODrive idle; CANopen: not operational)
    bool drive_error = false;  // an error other than host_lost
    bool host_lost = false;    // the error is the drive's reaction to the host's silence
                               // (ODrive WATCHDOG_TIMER_EXPIRED, CANopen EMCY 0x8130)
};

// What a configuration expects to hear.
struct PreflightExpect {
    int node[2] = {-1, -1};               // per wheel (0 right, 1 left); equal for one dual-channel node
    double heartbeat_hz = 0.0;            // [Hz] the drives' heartbeat rate; 0 = no heartbeat expected
    bool heartbeat_set_at_start = false;  // the driver writes the rate at start-up (CANopen 0x1017):
                                          // a drive may be silent before, the listen phase only
                                          // notes it and --enable measures it
    bool host_loss_configured = false;    // the drive is set to react to the host's silence
    double host_loss_timeout_s = 0.0;     // [s] ... within this (watchdog / consumer time)
    const char* host_loss_name = "";      // "ODrive watchdog", "heartbeat consumer (0x1016 / 0x6007)"
    const char* host_loss_hint = "";      // what to configure when it is off
    bool wheels_apart = true;             // each wheel can be enabled with the other held disabled
    std::string together_why;             // when not: why, for the check's output
    int host_node = -1;                   // the host's own heartbeat node (CANopen host_node_id): the
                                          // host-loss time counts from its last heartbeat; -1: from
                                          // the host's last frame (ODrive: every frame feeds the watchdog)
};

struct PreflightProtocol {
    PreflightExpect (*expect)(const CanBackendConfig& cfg);
    // One received frame. `cfg` gives what the bytes depend on (e.g. ODrive firmware 0.5 / 0.6).
    FrameClass (*classify)(const CanBackendConfig& cfg, const can::CanFrame& f) noexcept;
    // The node id a frame belongs to, either direction; -1 for none (broadcast, foreign). The
    // sim-node's --silent-node switch drops a node's frames with it.
    int (*node_of)(const can::CanFrame& f) noexcept;
    // The name of a heartbeat state ("idle", "pre_operational").
    const char* (*state_name)(std::uint32_t state) noexcept;
    // After the host-loss report: is `wheel`'s drive in the state the configured reaction leads
    // to? Asks the drive on `bus` (CiA 402: statusword 0x6041 over SDO against abort_connection);
    // a one-line answer in msg. Bounded by the protocol's own timeouts. nullptr: the host-loss
    // report itself says it (ODrive: the heartbeat's idle state).
    bool (*host_loss_reaction)(const CanBackendConfig& cfg, can::CanBus& bus, hal::Clock& clock, int wheel, char* msg,
                               std::size_t cap);
    // Does `f` say whether `wheel`'s drive can apply torque? 1 yes (ODrive: its axis' heartbeat
    // with a state other than idle; CiA 402: a TPDO with its statusword in Operation Enabled,
    // Quick Stop Active or Fault Reaction Active), 0 no, -1 the frame does not say. The check's
    // own witness, next to the driver's supervision, that the wheel held off stays off. Pure.
    int (*wheel_powered)(const CanBackendConfig& cfg, const can::CanFrame& f, int wheel) noexcept;
};

}  // namespace ddmr::drivers
