// A scripted pair of ODrive axes for FakeBus::set_responder, and a lock-step clock.
// Answers are hand-written frames (bytes), not produced by the encoders under test.
#pragma once

#include <cstdint>

#include "ddmr/can/fake_bus.hpp"
#include "ddmr/hal/clock.hpp"
#include "frames.hpp"

namespace ddmr::test {

class FakeClock final : public hal::Clock {
public:
    std::int64_t now = 1'000'000'000;  // [ns]
    int waits = 0;
    std::int64_t now_ns() noexcept override { return now; }
    std::int64_t wait_until(std::int64_t deadline_ns) noexcept override {
        ++waits;
        if (deadline_ns > now) now = deadline_ns;
        return now;
    }
};

// What an axis does when asked for closed loop (Set_Axis_State 8).
enum class AxisBehaviour {
    good,        // heartbeat state 8, error 0, then one encoder estimate
    silent,      // nothing at all
    error,       // heartbeat state 1 (idle), axis error 0x00000040
    stays_idle,  // heartbeat state 1, error 0
    no_encoder,  // heartbeat state 8, no encoder estimate
};

struct ScriptedOdrive {
    std::uint8_t node[2] = {0, 1};
    AxisBehaviour behaviour[2] = {AxisBehaviour::good, AxisBehaviour::good};
    // Answer to Set_Axis_State idle: a heartbeat with state 1 (idle), or — an axis that never
    // goes idle — one with state 8 (closed loop).
    bool goes_idle[2] = {true, true};

    static void respond(can::FakeBus& bus, const can::CanFrame& sent, void* user) {
        auto* self = static_cast<ScriptedOdrive*>(user);
        for (int i = 0; i < 2; ++i) {
            const std::uint32_t base = static_cast<std::uint32_t>(self->node[i]) << 5;
            const bool closed_loop_request = sent.id == (base | 0x07) && sent.dlc == 4 && sent.data[0] == 0x08 &&
                                             sent.data[1] == 0 && sent.data[2] == 0 && sent.data[3] == 0;
            const bool idle_request = sent.id == (base | 0x07) && sent.dlc == 4 && sent.data[0] == 0x01 &&
                                      sent.data[1] == 0 && sent.data[2] == 0 && sent.data[3] == 0;
            if (idle_request)
                bus.inject(
                    raw(base | 0x01, {0x00, 0x00, 0x00, 0x00,
                                      static_cast<std::uint8_t>(self->goes_idle[i] ? 0x01 : 0x08), 0x00, 0x00, 0x00}));
            if (!closed_loop_request) continue;
            switch (self->behaviour[i]) {
                case AxisBehaviour::good:
                    bus.inject(raw(base | 0x01, {0x00, 0x00, 0x00, 0x00, 0x08, 0x00, 0x00, 0x00}));
                    bus.inject(raw(base | 0x09, {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}));
                    break;
                case AxisBehaviour::silent: break;
                case AxisBehaviour::error:
                    bus.inject(raw(base | 0x01, {0x40, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00}));
                    bus.inject(raw(base | 0x09, {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}));
                    break;
                case AxisBehaviour::stays_idle:
                    bus.inject(raw(base | 0x01, {0x00, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00}));
                    bus.inject(raw(base | 0x09, {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}));
                    break;
                case AxisBehaviour::no_encoder:
                    bus.inject(raw(base | 0x01, {0x00, 0x00, 0x00, 0x00, 0x08, 0x00, 0x00, 0x00}));
                    break;
            }
        }
    }
};

}  // namespace ddmr::test
