// ddmr/sim/refusal.hpp — how the simulated robot refuses a bad configuration at construction.
//
// The portable part of sim/ (plant.cpp, sim_robot.cpp, sim_drives.cpp) is also built for a
// microcontroller (boards/mps2-an500/: the plant as the board's "drives", -fno-exceptions), so it
// does not throw itself: it calls refuse(), which the platform defines. On Linux
// (src/refusal_throw.cpp) that throws std::invalid_argument with the message; a board stops with
// its fatal-error path. A link-time seam, not an #ifdef: each build links exactly one definition.
#pragma once

namespace ddmr::sim {

enum class Refusal {
    substep_not_positive,  // PlantConfig::substep_s <= 0 (value: the sub-step)
    negative_counts,       // SensorConfig::counts_per_rev < 0
    negative_delay,        // SensorConfig::feedback_delay_s < 0
    delay_beyond_line,     // feedback_delay_s (value) beyond what the delay line keeps (bound) [s]
};

[[noreturn]] void refuse(Refusal why, double value = 0.0, double bound = 0.0);

}  // namespace ddmr::sim
