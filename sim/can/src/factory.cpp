#include "ddmr/sim/can_emulators.hpp"

namespace ddmr::sim {

std::unique_ptr<DriveEmulator> make_drive_emulator(const drivers::CanBackendConfig& cfg) {
    switch (cfg.protocol) {
        case drivers::CanProtocol::odrive:
#if DDMR_HAVE_ODRIVE_EMULATOR
            return make_odrive_emulator(cfg);
#else
            throw std::invalid_argument("the simulated ODrive drives are not built into this executable");
#endif
        case drivers::CanProtocol::cia402:
#if DDMR_HAVE_CIA402_EMULATOR
            return make_cia402_emulator(cfg);
#else
            throw std::invalid_argument("the simulated CiA 402 drives are not built into this executable");
#endif
    }
    throw std::invalid_argument("unknown CAN protocol");
}

}  // namespace ddmr::sim
