// LockStepClock (sim_drives.hpp): host only (it yields to the telemetry writer's thread).
#include <thread>

#include "ddmr/sim/sim_drives.hpp"

namespace ddmr::sim {

std::int64_t LockStepClock::wait_until(std::int64_t deadline_ns) noexcept {
    if (ring_ != nullptr) {
        // Virtual time waits for the telemetry writer (bounded by the writer's progress;
        // the writer thread always drains).
        while (ring_->free_slots() < min_free_) std::this_thread::yield();
    }
    if (deadline_ns > t_) t_ = deadline_ns;
    return t_;
}

}  // namespace ddmr::sim
