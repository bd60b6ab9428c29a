// The backends built into this executable besides the simulated robot.
#include "ddmr/tools/cli.hpp"

namespace ddmr::tools {

void install_backends(RunHooks& hooks) {
    (void)hooks;  // CAN backend wired here once drivers/backend exists.
}

}  // namespace ddmr::tools
