// ddmr/firmware/estimator.hpp — how the inner loop learns q̇ and q̈ (the "estimate" step).
//
// The sliding-mode laws need the velocity error ė and, for 2TSM, the acceleration error ë
// (docs/paper-notes.md N5). Which estimator supplies q̇ and q̈ is a configuration choice
// (`estimator.inner`), so the study can compare them side by side.
//  - backward_difference: q̇ as the drives report it (their own velocity estimate, the odometry's),
//    q̈ a first-order low-pass of its backward difference (dynamic.hpp). The paper's assumption
//    of ideal sensors; the default.
#pragma once

#include <cstdint>

namespace ddmr::fw {

enum class InnerEstimator : std::uint8_t { backward_difference };

}  // namespace ddmr::fw
