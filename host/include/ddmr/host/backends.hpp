// ddmr/host/backends.hpp — the backends this executive has besides the simulated robot: CAN
// wheel drives (the protocol table of drivers/backend). Start-up only: allocates and throws.
#pragma once

#include "ddmr/host/app_config.hpp"
#include "ddmr/host/runner.hpp"

namespace ddmr::host {

// Validates the backend's own configuration section (CAN: every key, and the bus budget at the
// loop rate) before anything is opened. Throws settings::ConfigError.
void validate_backend_config(const AppConfig& cfg);
// Registers the backends this executive has (CAN drivers) in `hooks`.
void install_backends(RunHooks& hooks);

}  // namespace ddmr::host
