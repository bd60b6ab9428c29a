// tests/simcan_odrive/odrive_settings.hpp — the ODrive settings of a CanBackendConfig.
#pragma once

#include "ddmr/odrive/descriptor.hpp"

namespace ddmr::simtest {

inline odrive::OdriveCanSettings& od(drivers::CanBackendConfig& c) {
    return drivers::settings_of<odrive::OdriveCanSettings>(c);
}
inline const odrive::OdriveCanSettings& od(const drivers::CanBackendConfig& c) {
    return drivers::settings_of<odrive::OdriveCanSettings>(c);
}

}  // namespace ddmr::simtest
