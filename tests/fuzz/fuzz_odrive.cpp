// libFuzzer: ODrive CAN Simple decoders, the firmware's driver and the simulated drives, fed
// arbitrary frames. Invariants: no crash / UB (sanitizers), a decoded float is finite, and the
// driver never sends a non-finite torque whatever it received.
#include <cmath>
#include <cstdlib>

#include "ddmr/can/fake_bus.hpp"
#include "ddmr/drivers/can_backend.hpp"
#include "ddmr/odrive/descriptor.hpp"
#include "ddmr/odrive/odrive_wheel_drives.hpp"
#include "ddmr/odrive/preflight.hpp"
#include "ddmr/odrive/protocol.hpp"
#include "ddmr/sim/can_emulators.hpp"
#include "fuzz_frames.hpp"

using namespace ddmr;

namespace {
class StepClock final : public hal::Clock {
public:
    std::int64_t now_ns() noexcept override { return t += 1000; }
    std::int64_t wait_until(std::int64_t d) noexcept override {
        if (d > t) t = d;
        return t;
    }
    std::int64_t t = 0;
};
void check(bool ok) {
    if (!ok) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static can::FakeBus bus;
    static StepClock clock;
    static odrive::OdriveWheelDrives drv(odrive::OdriveConfig{}, bus, clock);
    static drivers::CanBackendConfig cfg = odrive::odrive_can_config();
    static std::unique_ptr<sim::DriveEmulator> emu = sim::make_odrive_emulator(cfg);
    static sim::SimRobot robot(sim::PlantConfig{}, sim::SensorConfig{});
    const std::uint8_t* p = data;
    std::size_t n = size;
    can::CanFrame f;
    sim::FrameOut out;
    double t = 0.0;
    while (ddmr::fuzz::next_frame(p, n, f)) {
        if (auto d = odrive::decode_set_input_torque(f); d.ok()) check(std::isfinite(d.value));
        if (auto d = odrive::decode_encoder_estimates(f); d.ok())
            check(std::isfinite(d.value.pos_turns) && std::isfinite(d.value.vel_turns_s));
        (void)odrive::decode_heartbeat(f, odrive::Firmware::v0_5);
        (void)odrive::decode_heartbeat(f, odrive::Firmware::v0_6);
        (void)odrive::decode_get_error(f);
        (void)odrive::decode_iq(f);
        (void)odrive::decode_torques(f);
        (void)odrive::decode_set_controller_mode(f);
        (void)odrive::decode_set_axis_state(f);
        (void)odrive::decode_clear_errors(f);
        (void)odrive::decode_request(f);
        for (auto fw : {odrive::Firmware::v0_5, odrive::Firmware::v0_6}) {  // ddmr check's classifier
            const drivers::FrameClass c = odrive::classify_frame(f, fw);
            check(c.kind == drivers::FrameKind::none ? c.node == -1 : (c.node >= 0 && c.node <= 63));
            check(!(c.kind != drivers::FrameKind::heartbeat && (c.drive_error || c.host_lost)));
        }
        bus.inject(f);
        out.clear();
        t += 5e-4;
        emu->on_frame(f, t, out);
        emu->tick(t, robot, out);
    }
    hal::DriveFeedback fb;
    bus.clear_sent();
    drv.read(clock.now_ns(), fb);
    hal::TorqueCommand cmd;
    cmd.torque_nm[0] = 1.5;
    cmd.torque_nm[1] = -1.5;
    drv.write(clock.now_ns(), cmd);
    for (std::size_t i = 0; i < bus.sent_count(); ++i) {
        const auto d = odrive::decode_set_input_torque(bus.sent(i));
        if (d.error == odrive::DecodeError::ok) check(std::isfinite(d.value));
    }
    for (int w = 0; w < 2; ++w)
        check(!fb.wheel[w].valid ||
              (std::isfinite(fb.wheel[w].angle_rad) && std::isfinite(fb.wheel[w].velocity_rad_s)));
    return 0;
}
