// The host's refuse(): the exception the simulation has always thrown, with the same message.
#include <stdexcept>
#include <string>

#include "ddmr/sim/refusal.hpp"

namespace ddmr::sim {

void refuse(Refusal why, double value, double bound) {
    switch (why) {
        case Refusal::substep_not_positive: throw std::invalid_argument("plant sub-step must be > 0");
        case Refusal::negative_counts: throw std::invalid_argument("encoder counts per revolution must be >= 0");
        case Refusal::negative_delay: throw std::invalid_argument("feedback delay must be >= 0");
        case Refusal::delay_beyond_line:
            throw std::invalid_argument("feedback delay " + std::to_string(value) +
                                        " s exceeds what the simulation keeps (" + std::to_string(bound) +
                                        " s at this sub-step)");
    }
    throw std::invalid_argument("invalid simulation configuration");
}

}  // namespace ddmr::sim
