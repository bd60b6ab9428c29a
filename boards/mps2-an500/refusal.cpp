// boards/mps2-an500/refusal.cpp — the simulated robot's refusal of a bad configuration
// (sim/include/ddmr/sim/refusal.hpp) on this board: no exceptions, so a message and exit 2
// (the host's exit code for bad input). The emitter checks the same values on the host first.
#include "ddmr/sim/refusal.hpp"
#include "board.hpp"

namespace ddmr::sim {

void refuse(Refusal why, double, double) {
    switch (why) {
        case Refusal::substep_not_positive: board::write("sim: plant sub-step must be > 0\n"); break;
        case Refusal::negative_counts: board::write("sim: encoder counts per revolution must be >= 0\n"); break;
        case Refusal::negative_delay: board::write("sim: feedback delay must be >= 0\n"); break;
        case Refusal::delay_beyond_line: board::write("sim: feedback delay exceeds what the simulation keeps\n"); break;
    }
    board::exit(2);
}

}  // namespace ddmr::sim
